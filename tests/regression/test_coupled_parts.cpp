// Runs across ranks (mpirun, 1 to 3 ranks on this machine's cores, --oversubscribe) of a fluid
// coupled to solids: S1 at the CI resolution (cases/s1_separation.toml, `--profile coarse`),
// 1000 spheres dropped into the water, over 0.3 s (1118 fluid steps, the spheres through the
// free surface and into the water across the border of the boxes). Every sphere's and every
// fluid particle's state in every frame, the coupling's forces on the spheres and the tables
// (stats.csv, fluid.csv) are those of the run as one process, bit for bit; the checkpoint
// written on N ranks continues on M the same run. The drum at the CI resolution
// (cases/drum_separation.toml, `--profile coarse`), fed with spheres during the run while it
// turns, with a zone that takes the spheres off the water under one half of the feed: the same,
// and every removed sphere counted once, in the products.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "support/rank_runs.hpp"

namespace fs = std::filesystem;
using namespace wetsep::test;

namespace {

const std::string kCli = WETSEP_CLI;
const std::string kMpiexec = WETSEP_MPIEXEC;
const std::string kS1 = std::string(WETSEP_SOURCE_DIR) + "/cases/s1_separation.toml";
constexpr double kEnd = 0.3;
const std::vector<std::string> kSolidArrays = {
    "velocity",   "angular_velocity",        "force",
    "drag_force", "pressure_gradient_force", "fluid_fraction"};
const std::vector<std::string> kFluidArrays = {"velocity", "density", "fluid_fraction"};

const std::string kDrum = std::string(WETSEP_SOURCE_DIR) + "/cases/drum_separation.toml";
const std::string kBed = std::string(WETSEP_SOURCE_DIR) + "/cases/hard/bed_flow.toml";
constexpr double kDrumEnd = 0.5;

const fs::path& dir() {
  return rank_runs_dir("coupled_parts");
}

int run_cli(int ranks, const std::string& args) {
  return run_on_ranks(kMpiexec, kCli, dir(), ranks, args);
}

std::string log_text() {
  return read_text(dir() / "log.txt");
}

std::string args(const fs::path& out, double end, const std::string& c = kS1) {
  std::ostringstream a;
  a << "run " << c << " --profile coarse -t 1 -q --end-time " << end << " -o " << out;
  return a.str();
}

// The drum with a zone under the half x < 0 of the feed, at the water's surface: the spheres
// fed there leave within about 0.1 s of their insertion, to the sink product.
const std::string& drum_with_catch() {
  static const std::string c =
      case_copy_with_run_keys(kDrum, dir(), "",
                              "\n[[removal]]\nname = \"catch\"\nproduct = \"sink\"\n"
                              "box = { min = [-0.03, -0.03, -0.1], max = [0.0, 0.03, 0.01] }\n");
  return c;
}

// S1 whose boxes are made anew wherever the particle counts are out of balance
// (run.rebalance_above = 1), as the clocks of a machine busy with other tests would not say it
// reliably: on 3 ranks, at the first look (1000 steps, 0.27 s), as the spheres fall into the
// water. The solids and the fluid are handed over to the new boxes at once.
const std::string& s1_case() {
  static const std::string c = case_copy_with_run_keys(kS1, dir(), "rebalance_above = 1.0");
  return c;
}

const fs::path& serial_run() {
  static const fs::path out = [] {
    const fs::path o = dir() / "one";
    EXPECT_EQ(run_cli(0, args(o, kEnd, s1_case())), 0) << log_text();
    return o;
  }();
  return out;
}

// The rows of a table from time t0 on (a restarted run's table starts at its restart).
std::vector<std::string> rows_from(const fs::path& csv, double t0) {
  std::vector<std::string> rows;
  std::istringstream in(read_text(csv));
  std::string line;
  std::getline(in, line);  // (the header)
  while (std::getline(in, line))
    if (!line.empty() && std::atof(line.c_str()) >= t0 - 1e-9) rows.push_back(line);
  return rows;
}

}  // namespace

TEST(CoupledParts, S1OnOneToThreeRanksIsTheOneProcessRunBitForBit) {
  const fs::path& one = serial_run();
  const int frames = last_frame(one, "solids");
  ASSERT_EQ(frames, 30);
  ASSERT_EQ(read_frame(one, "solids", 0, kSolidArrays).size(), 1000u);
  const std::size_t fluid = read_frame(one, "fluid", 0, kFluidArrays).size();
  ASSERT_GT(fluid, 1000u);
  for (const int ranks : {1, 2, 3}) {
    const fs::path out = dir() / ("np" + std::to_string(ranks));
    ASSERT_EQ(run_cli(ranks, args(out, kEnd, s1_case())), 0) << log_text();
    ASSERT_EQ(last_frame(out, "solids"), frames);
    std::size_t differ = 0;
    double max_dx = 0.0;
    for (int f = 0; f <= frames; ++f)
      for (const auto& [part, arrays] : {std::pair{std::string("solids"), kSolidArrays},
                                         std::pair{std::string("fluid"), kFluidArrays}}) {
        const Difference d =
            compare(read_frame(one, part, f, arrays), read_frame(out, part, f, arrays));
        EXPECT_EQ(d.missing, 0u) << ranks << " ranks, " << part << " frame " << f;
        EXPECT_EQ(d.differ, 0u) << ranks << " ranks, " << part << " frame " << f
                                << ": positions by up to " << d.max_dx << " m";
        differ += d.differ;
        max_dx = std::max(max_dx, d.max_dx);
      }
    for (const char* table : {"stats.csv", "fluid.csv"})
      EXPECT_EQ(read_text(out / table), read_text(one / table)) << ranks << " ranks: " << table;
    // run.json: every sphere and fluid particle owned once; with more than one rank, each
    // rank held ghosts of both phases.
    const std::string json = read_text(out / "run.json");
    const std::vector<double> owned = json_numbers(json, "owned");
    const std::vector<double> ghosts = json_numbers(json, "ghosts");
    ASSERT_EQ(owned.size(), static_cast<std::size_t>(2 * ranks)) << json;
    double solids = 0.0, fluid_owned = 0.0, ghost_sum = 0.0;
    // (rank_parts: the solids' parts first, then the fluid's)
    for (int k = 0; k < ranks; ++k) solids += owned[k], fluid_owned += owned[ranks + k];
    for (const double g : ghosts) ghost_sum += g;
    EXPECT_EQ(solids, 1000.0);
    EXPECT_EQ(fluid_owned, static_cast<double>(fluid));
    const std::vector<double> rebalances = json_numbers(json, "rebalances");
    ASSERT_EQ(rebalances.size(), 1u);
    if (ranks > 1) {
      EXPECT_GT(ghost_sum, 0.0);
    }
    if (ranks == 3) {
      EXPECT_GE(rebalances[0], 1.0);
    }
    std::printf(
        "S1 coarse on %d rank(s) to %.2f s: %d frames of 1000 spheres and %zu fluid particles, "
        "%zu particle states differ from the one-process run (positions by up to %g m); boxes "
        "made anew %g time(s); tables %s\n",
        ranks, kEnd, frames + 1, fluid, differ, max_dx, rebalances[0],
        read_text(out / "stats.csv") == read_text(one / "stats.csv") ? "identical" : "differ");
  }
}

TEST(CoupledParts, CheckpointsContinueOnAnotherNumberOfRanks) {
  const fs::path& one = serial_run();
  struct Leg {
    int first, second;
  };
  for (const Leg leg : {Leg{2, 0}, Leg{0, 3}}) {
    const fs::path out =
        dir() / ("restart_" + std::to_string(leg.first) + "_" + std::to_string(leg.second));
    ASSERT_EQ(run_cli(leg.first, args(out, 0.15, s1_case())), 0) << log_text();
    const std::string ckpt = latest_checkpoint(out);
    ASSERT_FALSE(ckpt.empty());
    EXPECT_EQ(fs::exists(ckpt + ".pieces"), leg.first > 0);
    ASSERT_EQ(run_cli(leg.second, args(out, kEnd, s1_case()) + " --restart " + ckpt), 0)
        << log_text();
    const int f = last_frame(one, "solids");
    std::size_t wrong = 0;
    for (const auto& [part, arrays] : {std::pair{std::string("solids"), kSolidArrays},
                                       std::pair{std::string("fluid"), kFluidArrays}}) {
      const Difference d =
          compare(read_frame(one, part, f, arrays), read_frame(out, part, f, arrays));
      EXPECT_EQ(d.missing + d.differ, 0u) << leg.first << " -> " << leg.second << " ranks, " << part
                                          << ": positions by up to " << d.max_dx;
      wrong += d.missing + d.differ;
    }
    const std::vector<std::string> a = rows_from(one / "stats.csv", 0.2),
                                   b = rows_from(out / "stats.csv", 0.2);
    EXPECT_FALSE(a.empty());
    EXPECT_EQ(a, b) << leg.first << " -> " << leg.second << " ranks: stats.csv from 0.2 s";
    std::printf("restart %d -> %d ranks at 0.15 s: at %.2f s %zu particles missing or different\n",
                std::max(leg.first, 1), std::max(leg.second, 1), kEnd, wrong);
  }
}

TEST(CoupledParts, TheDrumFedDuringTheRunOnOneToThreeRanksIsTheOneProcessRun) {
  const fs::path one = dir() / "drum_one";
  ASSERT_EQ(run_cli(0, args(one, kDrumEnd, drum_with_catch())), 0) << log_text();
  const int frames = last_frame(one, "solids");
  ASSERT_EQ(frames, 10);
  const CsvTable removed_one = read_csv(one / "removed.csv");
  long long caught = 0;
  for (const auto& r : removed_one.rows)
    if (r.at(1) == "catch") caught += std::atoll(r.at(3).c_str());
  EXPECT_GT(caught, 0);
  for (const int ranks : {1, 2, 3}) {
    const fs::path out = dir() / ("drum_np" + std::to_string(ranks));
    ASSERT_EQ(run_cli(ranks, args(out, kDrumEnd, drum_with_catch())), 0) << log_text();
    ASSERT_EQ(last_frame(out, "solids"), frames);
    std::size_t differ = 0;
    for (int f = 0; f <= frames; ++f)
      for (const auto& [part, arrays] : {std::pair{std::string("solids"), kSolidArrays},
                                         std::pair{std::string("fluid"), kFluidArrays}}) {
        const Difference d =
            compare(read_frame(one, part, f, arrays), read_frame(out, part, f, arrays));
        EXPECT_EQ(d.missing + d.differ, 0u)
            << ranks << " ranks, " << part << " frame " << f << ": positions by up to " << d.max_dx;
        differ += d.missing + d.differ;
      }
    // The spheres fed, the ones removed (each once, in removed.csv) and the products' masses.
    for (const char* table : {"stats.csv", "fluid.csv", "removed.csv"})
      EXPECT_EQ(read_text(out / table), read_text(one / table)) << ranks << " ranks: " << table;
    std::printf(
        "drum coarse fed and turning, on %d rank(s) to %.1f s: %d frames, %zu particle states "
        "differ from the one-process run; %lld spheres removed in the zone (%zu rows of "
        "removed.csv), removed.csv %s\n",
        ranks, kDrumEnd, frames + 1, differ, caught, removed_one.rows.size(),
        read_text(out / "removed.csv") == read_text(one / "removed.csv") ? "identical" : "differs");
  }
}

TEST(CoupledParts, ThePeriodicSedimentBedOnTwoAndThreeRanksIsTheOneProcessRun) {
  // cases/hard/bed_flow.toml: 543 spheres packed on a lattice under water flowing down a 2 %
  // slope, periodic in x and y (the boxes span them and cut the height), 0.2 s, 1065 steps.
  const fs::path one = dir() / "bed_one";
  std::ostringstream a;
  a << "run " << kBed << " -t 1 -q -o ";
  ASSERT_EQ(run_cli(0, a.str() + one.string()), 0) << log_text();
  const int frames = last_frame(one, "solids");
  ASSERT_GT(frames, 0);
  for (const int ranks : {2, 3}) {
    const fs::path out = dir() / ("bed_np" + std::to_string(ranks));
    ASSERT_EQ(run_cli(ranks, a.str() + out.string()), 0) << log_text();
    const Difference s = compare(read_frame(one, "solids", frames, kSolidArrays),
                                 read_frame(out, "solids", frames, kSolidArrays));
    const Difference f = compare(read_frame(one, "fluid", frames, kFluidArrays),
                                 read_frame(out, "fluid", frames, kFluidArrays));
    EXPECT_EQ(s.missing + s.differ, 0u) << ranks << " ranks: spheres by up to " << s.max_dx;
    EXPECT_EQ(f.missing + f.differ, 0u) << ranks << " ranks: fluid by up to " << f.max_dx;
    for (const char* table : {"stats.csv", "fluid.csv"})
      EXPECT_EQ(read_text(out / table), read_text(one / table)) << ranks << " ranks: " << table;
    const std::vector<double> owned = json_numbers(read_text(out / "run.json"), "owned");
    ASSERT_EQ(owned.size(), static_cast<std::size_t>(2 * ranks));
    std::printf(
        "periodic bed on %d ranks: at the last frame (%d) %zu spheres and %zu fluid particles "
        "missing or different; spheres + fluid particles owned:",
        ranks, frames, s.missing + s.differ, f.missing + f.differ);
    for (int k = 0; k < ranks; ++k) std::printf(" rank %d %g + %g;", k, owned[k], owned[ranks + k]);
    std::printf("\n");
  }
}

TEST(CoupledParts, AFluidAndSolidsThatDoNotInteractOnThreeRanksIsTheOneProcessRun) {
  // S1 with coupling.enabled = false: the spheres fall through the water as through air; the
  // two phases share the boxes and nothing else.
  fs::create_directories(dir() / "uncoupled");
  const fs::path copy = case_copy_with_run_keys(kS1, dir() / "uncoupled", "rebalance_above = 1.0");
  std::string text = read_text(copy);
  const std::size_t at = text.find("[coupling]\n");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 11, "enabled = false\n");
  std::ofstream(copy) << text;
  const fs::path one = dir() / "uncoupled_one", three = dir() / "uncoupled_np3";
  ASSERT_EQ(run_cli(0, args(one, 0.15, copy.string())), 0) << log_text();
  ASSERT_EQ(run_cli(3, args(three, 0.15, copy.string())), 0) << log_text();
  EXPECT_NE(read_text(one / "run.json").find("\"coupling\": \"off\""), std::string::npos);
  const int f = last_frame(one, "solids");
  const std::vector<std::string> arrays = {"velocity", "angular_velocity", "force"};
  const Difference d =
      compare(read_frame(one, "solids", f, arrays), read_frame(three, "solids", f, arrays));
  EXPECT_EQ(d.missing + d.differ, 0u) << "spheres by up to " << d.max_dx;
  for (const char* table : {"stats.csv", "fluid.csv"})
    EXPECT_EQ(read_text(three / table), read_text(one / table)) << table;
  std::printf("S1 uncoupled on 3 ranks to 0.15 s: %zu spheres missing or different at frame %d\n",
              d.missing + d.differ, f);
}

TEST(CoupledParts, ARigidBlockOfSpheresOnTwoAndThreeRanksIsTheOneProcessRun) {
  // cases/validation/hindered_settling.toml: 729 spheres on a lattice moving as one rigid block
  // through the water; its velocity is the block's momentum over its mass, summed over the
  // spheres each rank owns. Periodic in x and z only (a periodic axis is not cut, and the case's
  // "xyz" would leave one rank all of it; the mixture's weight needs z), 0.06 s, three frames.
  fs::create_directories(dir() / "rigid");
  const fs::path copy = dir() / "rigid" / "hindered_settling.toml";
  std::string text =
      read_text(std::string(WETSEP_SOURCE_DIR) + "/cases/validation/hindered_settling.toml");
  const std::size_t at = text.find("periodic = \"xyz\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 16, "periodic = \"xz\"");
  std::ofstream(copy) << text;
  const std::string a = "run " + copy.string() + " -t 1 -q --end-time 0.06 -o ";
  const fs::path one = dir() / "rigid_one";
  ASSERT_EQ(run_cli(0, a + one.string()), 0) << log_text();
  const int f = last_frame(one, "solids");
  ASSERT_GE(f, 2);
  for (const int ranks : {2, 3}) {
    const fs::path out = dir() / ("rigid_np" + std::to_string(ranks));
    ASSERT_EQ(run_cli(ranks, a + out.string()), 0) << log_text();
    const Difference d = compare(read_frame(one, "solids", f, kSolidArrays),
                                 read_frame(out, "solids", f, kSolidArrays));
    EXPECT_EQ(d.missing + d.differ, 0u) << ranks << " ranks: spheres by up to " << d.max_dx;
    for (const char* table : {"stats.csv", "fluid.csv"})
      EXPECT_EQ(read_text(out / table), read_text(one / table)) << ranks << " ranks: " << table;
    const std::vector<double> owned = json_numbers(read_text(out / "run.json"), "owned");
    ASSERT_EQ(owned.size(), static_cast<std::size_t>(2 * ranks));
    int holding = 0;  // ranks that own spheres of the block
    for (int k = 0; k < ranks; ++k) holding += owned[k] > 0 ? 1 : 0;
    EXPECT_GE(holding, 2) << "the block is not split over the ranks";
    std::printf(
        "rigid block on %d ranks: %zu spheres missing or different at frame %d; spheres "
        "owned by %d ranks\n",
        ranks, d.missing + d.differ, f, holding);
  }
  // The block moved as one, and moved: every sphere of the 3-rank run has the same velocity
  // (the values after the position), downward.
  const Frame frame = read_frame(dir() / "rigid_np3", "solids", f, {"velocity"});
  ASSERT_EQ(frame.size(), 729u);
  const std::vector<double>& first = frame.begin()->second;
  std::size_t unlike = 0;
  for (const auto& [id, q] : frame)
    unlike += (q[3] != first[3] || q[4] != first[4] || q[5] != first[5]) ? 1 : 0;
  EXPECT_EQ(unlike, 0u);
  EXPECT_LT(first[5], -1e-3) << "the block does not settle";
  std::printf("rigid block: all 729 velocities (%.6g, %.6g, %.6g) m/s, %zu unlike\n", first[3],
              first[4], first[5], unlike);
}
