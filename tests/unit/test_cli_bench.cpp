// `wetsep bench -t 1 2`: a row per thread count, and after the two-thread row the round trip of
// a cache line between its two cores (the host may place them near or far apart, and the
// two-thread speed-up depends on it); nothing to measure where there is one core. `--passes`:
// the fluid step pass by pass.
#include <gtest/gtest.h>
#include <sched.h>

#include <cstdio>
#include <cstdlib>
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

// `wetsep bench --passes N`: after the first run, the fluid step pass by pass, each row with
// its time per particle and per pair; the pair loop's levels add up to the whole loop, and the
// passes to the step. A dry case has no fluid step to take apart.
TEST(CliBench, PassesTakeTheFluidStepApart) {
  const std::string hydro = std::string(WETSEP_SOURCE_DIR) + "/cases/validation/hydrostatic.toml";
  const auto r = wetsep::test::run_command("", WETSEP_CLI,
                                           "bench " + hydro + " -t 1 --end-time 0.002 --passes 3");
  std::printf("%s", r.out.c_str());
  ASSERT_EQ(r.code, 0) << r.out;
  // The rows: "# NAME   ns/particle ns/pair cycles/pair share%".
  const auto value = [&](const std::string& name) {
    const std::size_t at = r.out.find("# " + name + " ");
    if (at == std::string::npos) return -1e300;
    return std::strtod(r.out.c_str() + at + 2 + name.size(), nullptr);
  };
  const double walk = value("pair loop: walk, r, kernel gradient");
  double levels = walk;
  for (const char* term : {"  + continuity", "  + pressure", "  + Morris viscosity",
                           "  + artificial viscosity", "  + density diffusion (= the step's)"})
    levels += value(term);
  const double loop = value("pair loop, all terms");
  const double step = value("the step");
  const double rest = value("neighbour build (cell grids)") + value("equation of state") +
                      value("wall extrapolation") + value("update (integration, the run's mean)");
  EXPECT_GT(walk, 0.0) << r.out;
  EXPECT_NEAR(levels, loop, 0.002 * loop + 0.2) << "the levels are the loop's parts";
  EXPECT_NEAR(rest + loop, step, 0.002 * step + 0.5) << "the passes are the step's parts";
  EXPECT_NE(r.out.find("partners within the support"), std::string::npos);
  const auto dry = wetsep::test::run_command("", WETSEP_CLI,
                                             "bench " + std::string(WETSEP_SOURCE_DIR) +
                                                 "/cases/dry_drop.toml -t 1 --end-time 0.002 "
                                                 "--passes 3");
  EXPECT_EQ(dry.code, 0) << dry.out;
  EXPECT_EQ(dry.out.find("fluid step by pass"), std::string::npos) << dry.out;
  const auto bad = wetsep::test::run_command("", WETSEP_CLI, "bench " + hydro + " --passes 0");
  EXPECT_NE(bad.code, 0) << bad.out;
}
