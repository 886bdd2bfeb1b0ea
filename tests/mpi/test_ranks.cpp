// The ranks of a run (parallel/ranks.hpp), run by ctest under mpirun on 3 ranks and without it:
// the reductions and the gather give every rank the same, right values, and without a launcher
// the process is one rank that starts no MPI. With --abort-on-rank R, rank R stops every rank
// (the others wait in a barrier that never completes): tests/mpi/abort_check.sh checks that
// mpirun comes back at once with the status given.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "wetsep/parallel/ranks.hpp"

namespace {
wetsep::parallel::Ranks* ranks = nullptr;
}

TEST(Ranks, OneRankWithoutALauncher) {
  if (wetsep::parallel::Ranks::launched()) GTEST_SKIP() << "started by mpirun";
  EXPECT_EQ(ranks->size(), 1);
  EXPECT_EQ(ranks->rank(), 0);
  EXPECT_FALSE(ranks->mpi());
  EXPECT_EQ(ranks->sum(2.5), 2.5);
  EXPECT_EQ(ranks->gather("a"), std::vector<std::string>{"a"});
}

TEST(Ranks, ReductionsAndGatherAgreeOnEveryRank) {
  const int n = ranks->size(), r = ranks->rank();
  if (wetsep::parallel::Ranks::launched()) {
    EXPECT_TRUE(ranks->mpi());
    EXPECT_GT(n, 1);
  }
  EXPECT_EQ(ranks->sum(static_cast<long long>(r)), static_cast<long long>(n) * (n - 1) / 2);
  EXPECT_EQ(ranks->sum(0.5 * r), 0.25 * n * (n - 1));
  EXPECT_EQ(ranks->max(static_cast<double>(r)), n - 1.0);
  const std::vector<double> v = ranks->sum(std::vector<double>{1.0, static_cast<double>(r)});
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0], n);
  EXPECT_EQ(v[1], 0.5 * n * (n - 1));
  const auto all = ranks->gather(std::string(r + 1, 'x'));  // (sizes differ per rank)
  ASSERT_EQ(static_cast<int>(all.size()), n);
  for (int k = 0; k < n; ++k) EXPECT_EQ(all[k], std::string(k + 1, 'x'));
  if (r == 0) std::printf("%d ranks agree\n", n);
}

int main(int argc, char** argv) {
  wetsep::parallel::Ranks world(argc, argv);
  ranks = &world;
  for (int a = 1; a + 1 < argc; ++a)
    if (std::strcmp(argv[a], "--abort-on-rank") == 0) {
      if (world.rank() == std::stoi(argv[a + 1])) world.abort(3);
      world.barrier();  // (never completes: one rank is gone)
      return 0;
    }
  ::testing::InitGoogleTest(&argc, argv);
  const int failed = RUN_ALL_TESTS();
  // Every rank's result: a failure on any rank fails the run.
  return world.sum(static_cast<long long>(failed != 0)) ? 1 : 0;
}
