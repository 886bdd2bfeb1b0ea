// A barrier for the threads of one OpenMP team that spins on a shared counter. Between the two
// cores of the development machine it cost 0.06-0.09 us, or 0.3-0.5 us when the host placed them
// far apart, where `#pragma omp barrier` (libgomp) cost 1.1-1.6 us: that matters for the
// barriers of a DEM step, which takes 30-60 us for a thousand spheres. After a short spin a
// waiting thread yields its core, so that a machine with more threads than cores still makes
// progress.
#pragma once

#include <atomic>
#include <thread>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace wetsep {

class SpinBarrier {
 public:
  // Each of the team's `team` threads calls wait(); each returns once all have called it. What a
  // thread wrote before its call is visible to every thread after its return.
  void wait(int team) {
    if (team <= 1) return;
    const unsigned g = generation_.load(std::memory_order_relaxed);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == team - 1) {
      arrived_.store(0, std::memory_order_relaxed);  // (seen before the new generation)
      generation_.store(g + 1, std::memory_order_release);
      return;
    }
    for (int spins = 0; generation_.load(std::memory_order_acquire) == g; ++spins) {
      if (spins < kSpins)
        pause();
      else
        std::this_thread::yield();
    }
  }

 private:
  static constexpr int kSpins = 1 << 14;  // a fraction of a millisecond
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#endif
  }
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<unsigned> generation_{0};
};

}  // namespace wetsep
