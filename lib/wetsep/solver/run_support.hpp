// Small helpers shared by the solver's files (not part of the library's interface).
#pragma once

#include <time.h>

#include <chrono>

#include "wetsep/scene/scene.hpp"

namespace wetsep {

inline double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
inline double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

inline double max_diameter(const SizeDistribution& s) {
  return s.kind == SizeDistribution::Kind::fixed ? s.diameter : s.max;
}
inline double min_diameter(const SizeDistribution& s) {
  return s.kind == SizeDistribution::Kind::fixed ? s.diameter : s.min;
}

}  // namespace wetsep
