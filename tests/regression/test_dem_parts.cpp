// Runs across ranks (mpirun, 1 to 3 ranks on this machine's cores, --oversubscribe) of dry
// scenes: the solids' state of every frame is that of the run as one process, bit for bit;
// removed particles are counted once; a checkpoint written on N ranks continues on M.
#include <gtest/gtest.h>

#include <algorithm>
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

fs::path work_dir() {
  return rank_runs_dir("dem_parts");
}

// Runs `args` of wetsep on `ranks` ranks (0: without mpirun); returns the exit status.
int run_cli(int ranks, const std::string& args) {
  return run_on_ranks(kMpiexec, kCli, work_dir(), ranks, args);
}

std::string log_text() {
  return read_text(work_dir() / "log.txt");
}

// A frame's solids by id: position, velocity and spin, as the frame holds them (Float64).
Frame read_solids(const fs::path& run, int frame) {
  return read_frame(run, "solids", frame, {"velocity", "angular_velocity"});
}

int last_frame(const fs::path& run) {
  return wetsep::test::last_frame(run, "solids");
}

const std::string kDryDrop = std::string(WETSEP_SOURCE_DIR) + "/cases/dry_drop.toml";
const std::string kRemoval = std::string(WETSEP_TEST_DATA_DIR) + "/dry_drop_removal.toml";
const std::string kColumn = std::string(WETSEP_TEST_DATA_DIR) + "/column_collapse.toml";

// The one-process runs, once for all tests.
const fs::path& serial_run(const std::string& name, const std::string& case_file, double end) {
  static std::map<std::string, fs::path> done;
  if (!done.count(name)) {
    const fs::path out = work_dir() / name;
    std::ostringstream a;
    a << "run " << case_file << " -t 1 -q --end-time " << end << " -o " << out;
    EXPECT_EQ(run_cli(0, a.str()), 0) << log_text();
    done[name] = out;
  }
  return done[name];
}

}  // namespace

TEST(DemParts, DryDropOnOneToThreeRanksIsTheOneProcessRunBitForBit) {
  const fs::path& one = serial_run("dry_drop", kDryDrop, 0.3);
  const int frames = last_frame(one);
  ASSERT_EQ(frames, 30);
  for (const int ranks : {1, 2, 3}) {
    const fs::path out = work_dir() / ("dry_drop_np" + std::to_string(ranks));
    std::ostringstream a;
    a << "run " << kDryDrop << " -t 1 -q --end-time 0.3 -o " << out;
    ASSERT_EQ(run_cli(ranks, a.str()), 0) << log_text();
    ASSERT_EQ(last_frame(out), frames);
    // Every frame: the particles falling, piling up and at rest.
    std::size_t differ = 0;
    for (int f = 0; f <= frames; ++f) {
      const Difference d = compare(read_solids(one, f), read_solids(out, f));
      EXPECT_EQ(d.missing, 0u) << ranks << " ranks, frame " << f;
      differ += d.differ;
      if (d.differ) {
        ADD_FAILURE() << ranks << " ranks, frame " << f << ": " << d.differ
                      << " particles differ, positions by up to " << d.max_dx << " m";
      }
    }
    std::printf(
        "dry drop on %d rank(s): %d frames of 1000 particles, %zu particle states differ "
        "from the one-process run\n",
        ranks, frames + 1, differ);
    // Each frame is one entry per part: a .pvtp naming one piece per rank.
    const std::string pvd = read_text(out / "dry_drop.pvd");
    EXPECT_NE(pvd.find("solids/solids_000030.pvtp"), std::string::npos);
    const std::string pvtp = read_text(out / "solids" / "solids_000030.pvtp");
    for (int k = 0; k < ranks; ++k)
      EXPECT_NE(pvtp.find("solids_000030_p" + std::to_string(k) + ".vtp"), std::string::npos);
    EXPECT_EQ(pvtp.find("_p" + std::to_string(ranks) + ".vtp"), std::string::npos);
    // run.json: the ranks' parts, every particle owned once.
    const std::string json = read_text(out / "run.json");
    EXPECT_NE(json.find("\"ranks\": " + std::to_string(ranks)), std::string::npos);
    EXPECT_NE(json.find("\"particles\": 1000"), std::string::npos);
    // Particles went from rank to rank (the spheres fall through the borders of the boxes).
    long long migrated = 0;
    for (const double m : json_numbers(json, "migrated")) migrated += static_cast<long long>(m);
    if (ranks > 1) {
      EXPECT_GT(migrated, 0);
    }
    std::printf("  %lld particles handed to another rank\n", migrated);
  }
}

TEST(DemParts, RemovedParticlesAreCountedOnceWhicheverRankOwnedThem) {
  const fs::path& one = serial_run("removal", kRemoval, 0.3);
  const std::string removed_one = read_text(one / "removed.csv");
  ASSERT_GT(std::count(removed_one.begin(), removed_one.end(), '\n'), 2) << removed_one;
  for (const int ranks : {2, 3}) {
    const fs::path out = work_dir() / ("removal_np" + std::to_string(ranks));
    std::ostringstream a;
    a << "run " << kRemoval << " -t 1 -q --end-time 0.3 -o " << out;
    ASSERT_EQ(run_cli(ranks, a.str()), 0) << log_text();
    // The same rows, zone by zone and class by class, at the same times.
    EXPECT_EQ(read_text(out / "removed.csv"), removed_one) << ranks << " ranks";
    const int f = last_frame(one);
    const Difference d = compare(read_solids(one, f), read_solids(out, f));
    EXPECT_EQ(d.missing + d.differ, 0u) << ranks << " ranks";
    std::printf(
        "removal on %d ranks: removed.csv as the one-process run's (%zu bytes), last "
        "frame: %zu particles missing or different\n",
        ranks, removed_one.size(), d.missing + d.differ);
  }
}

TEST(DemParts, CheckpointsContinueOnAnotherNumberOfRanks) {
  const fs::path& one = serial_run("dry_drop", kDryDrop, 0.3);
  // 2 ranks to 0.2 s (the final checkpoint: pieces named by a file written last), then 1 rank
  // (no mpirun) on to 0.3 s; and one process to 0.2 s, then 3 ranks on.
  struct Leg {
    int first, second;
  };
  for (const Leg leg : {Leg{2, 0}, Leg{0, 3}}) {
    const fs::path out =
        work_dir() / ("restart_" + std::to_string(leg.first) + "_" + std::to_string(leg.second));
    std::ostringstream a;
    a << "run " << kDryDrop << " -t 1 -q --end-time 0.2 -o " << out;
    ASSERT_EQ(run_cli(leg.first, a.str()), 0) << log_text();
    const std::string ckpt = latest_checkpoint(out);
    ASSERT_FALSE(ckpt.empty());
    EXPECT_EQ(fs::exists(ckpt + ".pieces"), leg.first > 0);
    std::ostringstream b;
    b << "run " << kDryDrop << " -t 1 -q --end-time 0.3 -o " << out << " --restart " << ckpt;
    ASSERT_EQ(run_cli(leg.second, b.str()), 0) << log_text();
    const int f = last_frame(one);
    const Difference d = compare(read_solids(one, f), read_solids(out, f));
    EXPECT_EQ(d.missing + d.differ, 0u)
        << leg.first << " -> " << leg.second << " ranks: positions by up to " << d.max_dx;
    std::printf("restart %d -> %d ranks at 0.2 s: at 0.3 s %zu particles missing or different\n",
                std::max(leg.first, 1), std::max(leg.second, 1), d.missing + d.differ);
  }
}

TEST(DemParts, TheBoxesFollowTheLoadAndTheResultStaysTheSame) {
  // The column stands at the left end, one box above the other; it is thrown along the tank
  // and spreads along the floor, into the lower box: the boxes are made anew (cut across the
  // length) and the ranks own about as many particles again.
  const fs::path& one = serial_run("column", kColumn, 0.5);
  const fs::path out = work_dir() / "column_np2";
  std::ostringstream a;
  a << "run " << kColumn << " -t 1 -q --end-time 0.5 -o " << out;
  ASSERT_EQ(run_cli(2, a.str()), 0) << log_text();
  const std::string json = read_text(out / "run.json");
  const std::vector<double> rebalances = json_numbers(json, "rebalances");
  const std::vector<double> owned = json_numbers(json, "owned");
  ASSERT_EQ(rebalances.size(), 1u);
  ASSERT_EQ(owned.size(), 2u);
  EXPECT_GE(rebalances[0], 1.0);
  const double imbalance = std::max(owned[0], owned[1]) / (0.5 * (owned[0] + owned[1]));
  // (The boxes are made anew where the counts exceed the mean by 5 %, looked at every 1000
  // steps: 1.15 leaves the spreading of one such interval after the last look.)
  EXPECT_LT(imbalance, 1.15);
  const int f = last_frame(one);
  const Difference d = compare(read_solids(one, f), read_solids(out, f));
  EXPECT_EQ(d.missing + d.differ, 0u) << "positions by up to " << d.max_dx;
  std::printf(
      "column collapse on 2 ranks: %g rebalances, owned %g + %g at the end (largest over "
      "the mean %.3f); at the last frame (%d) %zu particles missing or different\n",
      rebalances[0], owned[0], owned[1], imbalance, f, d.missing + d.differ);
}
