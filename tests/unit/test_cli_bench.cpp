// `wetsep bench -t 1 2`: a row per thread count, and after the two-thread row the round trip of
// a cache line between its two cores (the host may place them near or far apart, and the
// two-thread speed-up depends on it); nothing to measure where there is one core.
#include <gtest/gtest.h>
#include <sched.h>

#include <cstdio>
#include <sstream>
#include <string>

#include "support/command.hpp"

TEST(CliBench, RowsPerThreadCountAndTheTwoCoresRoundTrip) {
  const auto r = wetsep::test::run_command(
      "", WETSEP_CLI,
      "bench " + std::string(WETSEP_SOURCE_DIR) + "/cases/dry_drop.toml -t 1 2 --end-time 0.01");
  std::printf("%s", r.out.c_str());
  ASSERT_EQ(r.code, 0) << r.out;
  // The comment lines after each row.
  std::istringstream lines(r.out);
  std::string line, after_one, after_two, *after = nullptr;
  int rows = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("1 ", 0) == 0) after = &after_one, ++rows;
    if (line.rfind("2 ", 0) == 0) after = &after_two, ++rows;
    if (after && line.rfind("# ", 0) == 0) *after += line + "\n";
  }
  EXPECT_EQ(rows, 2) << r.out;
  EXPECT_EQ(after_one.find("round trip"), std::string::npos) << "one thread has no second core";
  const std::string key = "round trip between the first two cores ";
  const std::size_t at = after_two.find(key);
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  ASSERT_EQ(sched_getaffinity(0, sizeof cpus, &cpus), 0);
  if (CPU_COUNT(&cpus) < 2) {
    EXPECT_EQ(at, std::string::npos) << "one core: nothing to measure";
    return;
  }
  ASSERT_NE(at, std::string::npos) << r.out;
  const double us = std::stod(after_two.substr(at + key.size()));
  std::printf("[bench] the two threads' cores: a round trip of %.3f us\n", us);
  EXPECT_GT(us, 0.0);
  EXPECT_LT(us, 100.0) << "a cache line's round trip, not a scheduler's time slice";
}
