// Thread counts are passed to each system as an argument (set_threads()), never set for the
// whole process: two simulations in one process may run with different counts.
#pragma once

#include <omp.h>

namespace wetsep {

// The count a system uses when none is given: OpenMP's default (OMP_NUM_THREADS, else the
// cores), read when the system is made.
inline int default_threads() {
  return omp_get_max_threads();
}

// n where n > 0, else the default.
inline int threads_or_default(int n) {
  return n > 0 ? n : default_threads();
}

}  // namespace wetsep
