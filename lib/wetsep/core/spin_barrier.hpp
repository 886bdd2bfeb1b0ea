// A barrier for the threads of one OpenMP team that spins on a shared counter. Between the two
// cores of the development machine it cost 0.06-0.09 us, or 0.3-0.5 us when the host placed them
// far apart, where `#pragma omp barrier` (libgomp) cost 1.1-1.6 us: that matters for the
// barriers of a DEM step, which takes 30-60 us for a thousand spheres. After a short spin a
// waiting thread yields its core, so that a machine with more threads than cores still makes
// progress.
#pragma once

#include <atomic>
#include <thread>
#include <vector>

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

// A barrier for a team of fixed size in which each thread announces its arrival on a cache line
// of its own and waits for the others' lines, so that no line is written by every thread. Where
// the host placed two cores far apart, a shared counter's release waits for three transfers of
// a line between them (the last arrival's increment, its store of the new generation, the
// waiter's load of it); here the waiter's load of the last arrival's line is the one. Thread
// tid (0 ... team - 1) calls wait(tid); the same guarantee as SpinBarrier's.
class FlagBarrier {
 public:
  explicit FlagBarrier(int team) : flags_(team) {}
  void wait(int tid) {
    const unsigned e = flags_[tid].epoch.load(std::memory_order_relaxed) + 1;
    flags_[tid].epoch.store(e, std::memory_order_release);
    for (std::size_t t = 0; t < flags_.size(); ++t) {
      if (static_cast<int>(t) == tid) continue;
      // (another thread may be an epoch ahead already; the difference survives wrapping)
      for (int spins = 0; static_cast<int>(flags_[t].epoch.load(std::memory_order_acquire) - e) < 0;
           ++spins) {
        if (spins < kSpins)
          pause();
        else
          std::this_thread::yield();
      }
    }
  }

 private:
  static constexpr int kSpins = 1 << 14;
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#endif
  }
  struct alignas(64) Flag {
    std::atomic<unsigned> epoch{0};
  };
  std::vector<Flag> flags_;
};

}  // namespace wetsep
