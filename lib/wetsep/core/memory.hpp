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

}  // namespace wetsep
