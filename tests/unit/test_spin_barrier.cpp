// The spin barriers of the DEM step: every thread sees every other thread's writes from before
// the barrier, over many rounds (the generation counter is reused), and with more threads than
// cores; the same for the barrier of flags, one per thread.
#include <gtest/gtest.h>
#include <omp.h>

#include <vector>

#include "wetsep/core/spin_barrier.hpp"

namespace {

// Each round every thread writes its slot, waits, and checks all slots of that round; a second
// wait keeps the next round's writes out of the checks. Returns the number of wrong reads.
// flags: the FlagBarrier instead of the SpinBarrier.
long rounds_with_errors(int threads, int rounds, bool flags = false) {
  wetsep::SpinBarrier barrier;
  wetsep::FlagBarrier flag_barrier(threads);
  std::vector<long> slot(static_cast<std::size_t>(threads) * 16, -1);  // a cache line apart
  long errors = 0;
#pragma omp parallel num_threads(threads) reduction(+ : errors)
  {
    const int team = omp_get_num_threads(), tid = omp_get_thread_num();
    auto wait = [&]() { flags ? flag_barrier.wait(tid) : barrier.wait(team); };
    if (team == threads)  // (the flag barrier's team is fixed)
      for (int r = 0; r < rounds; ++r) {
        slot[tid * 16] = static_cast<long>(r) * team + tid;
        wait();
        for (int t = 0; t < team; ++t) errors += slot[t * 16] != static_cast<long>(r) * team + t;
        wait();
      }
    else
      errors = 1;
  }
  return errors;
}

TEST(SpinBarrier, EveryThreadSeesTheWritesBeforeIt) {
  const long errors = rounds_with_errors(2, 20000);
  std::printf("2 threads, 20000 rounds: %ld wrong reads\n", errors);
  EXPECT_EQ(errors, 0);
}

TEST(SpinBarrier, MoreThreadsThanCores) {
  // Waiting threads must give their cores up, so that the threads they wait for can arrive.
  const int threads = 2 * omp_get_num_procs() + 1;
  const long errors = rounds_with_errors(threads, 300);
  std::printf("%d threads, 300 rounds: %ld wrong reads\n", threads, errors);
  EXPECT_EQ(errors, 0);
}

TEST(FlagBarrier, EveryThreadSeesTheWritesBeforeIt) {
  const long errors = rounds_with_errors(2, 20000, true);
  std::printf("flag barrier, 2 threads, 20000 rounds: %ld wrong reads\n", errors);
  EXPECT_EQ(errors, 0);
}

TEST(FlagBarrier, MoreThreadsThanCores) {
  const int threads = 2 * omp_get_num_procs() + 1;
  const long errors = rounds_with_errors(threads, 300, true);
  std::printf("flag barrier, %d threads, 300 rounds: %ld wrong reads\n", threads, errors);
  EXPECT_EQ(errors, 0);
}

TEST(SpinBarrier, ATeamOfOneDoesNotWait) {
  wetsep::SpinBarrier barrier;
  for (int r = 0; r < 1000; ++r) barrier.wait(1);
  EXPECT_EQ(rounds_with_errors(1, 100), 0);
}

}  // namespace
