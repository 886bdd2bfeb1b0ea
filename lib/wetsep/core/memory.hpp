// Memory figures: the bytes a system's arrays hold (their capacities, so that growth shows) and
// the process's resident set, now and at its peak.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <cstddef>
#include <fstream>
#include <vector>

namespace wetsep {

// Bytes reserved by the vectors (capacity, not size).
template <class... V>
std::size_t vector_bytes(const V&... v) {
  return ((v.capacity() * sizeof(typename V::value_type)) + ... + std::size_t{0});
}

// Resident set size of this process now (bytes; 0 where /proc is not there).
inline std::size_t resident_bytes() {
  std::ifstream f("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  if (!(f >> pages >> resident)) return 0;
  return resident * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

// The largest resident set this process has had (bytes).
inline std::size_t peak_resident_bytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::size_t>(u.ru_maxrss) * 1024;  // Linux: kilobytes
}

// What the run holds in memory: the systems' arrays (capacities) and the process's resident set.
struct MemoryReport {
  std::size_t solids_bytes = 0, fluid_bytes = 0, coupling_bytes = 0;
  std::size_t solid_particles = 0, fluid_particles = 0, wall_particles = 0;
  std::size_t resident_at_start = 0, resident_now = 0, peak_resident = 0;  // bytes
  // Per particle: the solids' bytes over the solids; the fluid's (wall particles included) over
  // the fluid particles. 0 without such particles.
  double bytes_per_solid() const {
    return solid_particles ? double(solids_bytes) / solid_particles : 0.0;
  }
  double bytes_per_fluid() const {
    return fluid_particles ? double(fluid_bytes) / fluid_particles : 0.0;
  }
};

}  // namespace wetsep
