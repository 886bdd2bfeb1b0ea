// Runs across ranks (mpirun, 1 to 3 ranks on this machine's cores, --oversubscribe) of a fluid
// without solids, the dam break of cases/validation: every fluid particle's state in every frame
// is that of the run as one process, bit for bit, and so are its probes (probes.csv); the
// checkpoint written on N ranks continues on M the same run, its probes.csv too.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/rank_runs.hpp"

namespace fs = std::filesystem;
using namespace wetsep::test;

namespace {

const std::string kCli = WETSEP_CLI;
const std::string kMpiexec = WETSEP_MPIEXEC;
const std::string kDamBreakCase =
    std::string(WETSEP_SOURCE_DIR) + "/cases/validation/dam_break.toml";
// The surge front runs 2.2 column widths along the floor by 0.1 s (T = 1.85): the column falls
// through the border of the boxes cut across its height and spreads into the lower box.
constexpr double kEnd = 0.1;
const std::vector<std::string> kArrays = {"velocity", "density"};

const fs::path& dir() {
  return rank_runs_dir("fluid_parts");
}

// The dam break whose boxes are made anew wherever the particle counts are out of balance, as the
// clocks of a machine busy with other tests would not say it reliably (run.rebalance_above = 1).
const std::string& dam_break() {
  static const std::string c =
      case_copy_with_run_keys(kDamBreakCase, dir(), "rebalance_above = 1.0");
  return c;
}

int run_cli(int ranks, const std::string& args) {
  return run_on_ranks(kMpiexec, kCli, dir(), ranks, args);
}

std::string log_text() {
  return read_text(dir() / "log.txt");
}

const fs::path& serial_run() {
  static const fs::path out = [] {
    const fs::path o = dir() / "one";
    std::ostringstream a;
    a << "run " << dam_break() << " -t 1 -q --end-time " << kEnd << " -o " << o;
    EXPECT_EQ(run_cli(0, a.str()), 0) << log_text();
    return o;
  }();
  return out;
}

}  // namespace

TEST(FluidParts, DamBreakOnOneToThreeRanksIsTheOneProcessRunBitForBit) {
  const fs::path& one = serial_run();
  const int frames = last_frame(one, "fluid");
  ASSERT_EQ(frames, 20);
  const std::size_t particles = read_frame(one, "fluid", 0, kArrays).size();
  ASSERT_EQ(particles, 6400u);
  for (const int ranks : {1, 2, 3}) {
    const fs::path out = dir() / ("np" + std::to_string(ranks));
    std::ostringstream a;
    a << "run " << dam_break() << " -t 1 -q --end-time " << kEnd << " -o " << out;
    ASSERT_EQ(run_cli(ranks, a.str()), 0) << log_text();
    ASSERT_EQ(last_frame(out, "fluid"), frames);
    std::size_t differ = 0;
    for (int f = 0; f <= frames; ++f) {
      const Difference d =
          compare(read_frame(one, "fluid", f, kArrays), read_frame(out, "fluid", f, kArrays));
      EXPECT_EQ(d.missing, 0u) << ranks << " ranks, frame " << f;
      differ += d.differ;
      if (d.differ)
        ADD_FAILURE() << ranks << " ranks, frame " << f << ": " << d.differ
                      << " particles differ, positions by up to " << d.max_dx << " m";
    }
    // The probes (sums in fixed point over the ranks' own particles): the same digits.
    EXPECT_EQ(read_text(out / "probes.csv"), read_text(one / "probes.csv")) << ranks << " ranks";
    // run.json: every particle owned once; the ranks held ghosts and handed particles over.
    const std::string json = read_text(out / "run.json");
    EXPECT_NE(json.find("\"ranks\": " + std::to_string(ranks)), std::string::npos);
    const std::vector<double> owned = json_numbers(json, "owned");
    const std::vector<double> ghosts = json_numbers(json, "ghosts");
    const std::vector<double> migrated = json_numbers(json, "migrated");
    ASSERT_EQ(owned.size(), static_cast<std::size_t>(ranks));
    double sum_owned = 0.0, sum_ghosts = 0.0, sum_migrated = 0.0;
    for (int k = 0; k < ranks; ++k) {
      sum_owned += owned[k];
      sum_ghosts += ghosts[k];
      sum_migrated += migrated[k];
    }
    EXPECT_EQ(sum_owned, 6400.0);
    // The boxes cut the column across its height; it falls into the lower ones, and at the
    // first look (after 1000 steps) the boxes are made anew.
    const std::vector<double> rebalances = json_numbers(json, "rebalances");
    ASSERT_EQ(rebalances.size(), 1u);
    if (ranks > 1) {
      EXPECT_GT(sum_ghosts, 0.0);
      EXPECT_GT(sum_migrated, 0.0);
      EXPECT_GE(rebalances[0], 1.0);
    }
    // Each frame is one entry per part: a .pvtp naming one piece per rank.
    const std::string pvd = read_text(out / "dam_break.pvd");
    EXPECT_NE(pvd.find("fluid/fluid_000020.pvtp"), std::string::npos);
    std::printf(
        "dam break on %d rank(s): %d frames of %zu particles, %zu particle states differ from "
        "the one-process run; ghosts %.0f, handed to another rank %.0f, %.0f rebalances\n",
        ranks, frames + 1, particles, differ, sum_ghosts, sum_migrated, rebalances[0]);
  }
}

TEST(FluidParts, CheckpointsContinueOnAnotherNumberOfRanks) {
  const fs::path& one = serial_run();
  struct Leg {
    int first, second;
  };
  for (const Leg leg : {Leg{2, 0}, Leg{0, 3}, Leg{3, 3}}) {
    const fs::path out =
        dir() / ("restart_" + std::to_string(leg.first) + "_" + std::to_string(leg.second));
    std::ostringstream a;
    a << "run " << dam_break() << " -t 1 -q --end-time 0.05 -o " << out;
    ASSERT_EQ(run_cli(leg.first, a.str()), 0) << log_text();
    const std::string ckpt = latest_checkpoint(out);
    ASSERT_FALSE(ckpt.empty());
    EXPECT_EQ(fs::exists(ckpt + ".pieces"), leg.first > 0);
    std::ostringstream b;
    b << "run " << dam_break() << " -t 1 -q --end-time " << kEnd << " -o " << out << " --restart "
      << ckpt;
    ASSERT_EQ(run_cli(leg.second, b.str()), 0) << log_text();
    const int f = last_frame(one, "fluid");
    const Difference d =
        compare(read_frame(one, "fluid", f, kArrays), read_frame(out, "fluid", f, kArrays));
    EXPECT_EQ(d.missing + d.differ, 0u)
        << leg.first << " -> " << leg.second << " ranks: positions by up to " << d.max_dx;
    EXPECT_EQ(read_text(out / "probes.csv"), read_text(one / "probes.csv"))
        << leg.first << " -> " << leg.second << " ranks";
    std::printf("restart %d -> %d ranks at 0.05 s: at %.2f s %zu particles missing or different\n",
                std::max(leg.first, 1), std::max(leg.second, 1), kEnd, d.missing + d.differ);
  }
}
