// Regression runs of the shipped dry case: it settles physically, a restart continues a run
// bit for bit, the thread count does not change the result, and what is written reads back.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "support/checkpoints.hpp"
#include "support/files.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"

using namespace wetsep;
namespace fs = std::filesystem;

namespace {

const std::string kCase = std::string(WETSEP_SOURCE_DIR) + "/cases/dry_drop.toml";

using test::read_text;
using test::temp_dir;

void replace(std::string& s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  ASSERT_NE(pos, std::string::npos) << from;
  s.replace(pos, from.size(), to);
}

// The shipped case with fewer particles and a shorter end time (same file location, so the
// mesh path resolves the same way).
Scene small_case(int per_class, double end_time, double checkpoint_interval,
                 const std::string& file = kCase) {
  std::string text = read_text(file);
  for (int k = 0; k < 2; ++k) replace(text, "count = 500", "count = " + std::to_string(per_class));
  replace(text, "end_time = 1.0", "end_time = " + std::to_string(end_time));
  replace(text, "interval = 0.25", "interval = " + std::to_string(checkpoint_interval));
  return load_case_from_string(text, file);
}

void expect_identical(const SolidParticles& a, const SolidParticles& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(a.x[i][c], b.x[i][c]) << "particle " << i;
      ASSERT_EQ(a.v[i][c], b.v[i][c]) << "particle " << i;
      ASSERT_EQ(a.omega[i][c], b.omega[i][c]) << "particle " << i;
    }
  }
}

}  // namespace

// Every shipped dry case: a restart from the interval checkpoint continues bit for bit.
class ShippedCase : public ::testing::TestWithParam<std::string> {};

TEST_P(ShippedCase, RestartContinuesBitIdentically) {
  const std::string file = std::string(WETSEP_SOURCE_DIR) + "/cases/" + GetParam() + ".toml";
  Logger log;
  const fs::path dir_a = temp_dir("regression_restart_a_" + GetParam()),
                 dir_b = temp_dir("regression_restart_b_" + GetParam());
  RunOptions opt;
  opt.threads = 1;
  opt.output_directory = dir_a.string();
  Simulation a(small_case(100, 0.2, 0.1, file), log);
  ASSERT_EQ(a.run(opt), RunStatus::finished);
  // The interval checkpoint at t = 0.1 s.
  const std::string ckpt = test::earliest_checkpoint(dir_a);
  ASSERT_FALSE(ckpt.empty());
  RunOptions ropt = opt;
  ropt.output_directory = dir_b.string();
  ropt.restart_from = ckpt;
  Simulation b(small_case(100, 0.2, 0.1, file), log);
  ASSERT_EQ(b.run(ropt), RunStatus::finished);
  EXPECT_EQ(a.steps(), b.steps());
  EXPECT_GT(a.solids().particles().size(), 0u);
  expect_identical(a.solids().particles(), b.solids().particles());
  fs::remove_all(dir_a);
  fs::remove_all(dir_b);
}

INSTANTIATE_TEST_SUITE_P(Cases, ShippedCase, ::testing::Values("dry_drop", "bench_box"));

TEST(DryDrop, OneAndTwoThreadsGiveTheSameResult) {
  Logger log;
  RunOptions opt;
  opt.write_output = false;
  opt.threads = 1;
  Simulation one(small_case(150, 0.15, 0.0), log);
  one.run(opt);
  opt.threads = 2;
  Simulation two(small_case(150, 0.15, 0.0), log);
  two.run(opt);
  expect_identical(one.solids().particles(), two.solids().particles());
}

// The shipped case, 1000 spheres piling up on the tank floor: on two threads the runs of steps go
// by shards, whose boundary the pile crosses with touching pairs of an owned particle and a
// ghost (each must be evaluated once per step). The result is one thread's, bit for bit.
TEST(DryDrop, TheShippedPileOnTwoThreadsEndsWhereOneThreadDoes) {
  Logger log;
  RunOptions opt;
  opt.write_output = false;
  opt.end_time_override = 0.3;
  opt.threads = 1;
  Simulation one(load_case(kCase), log);
  ASSERT_EQ(one.run(opt), RunStatus::finished);
  opt.threads = 2;
  Simulation two(load_case(kCase), log);
  ASSERT_EQ(two.run(opt), RunStatus::finished);
  ASSERT_EQ(one.solids().particles().size(), 1000u);
  int touching = 0;
  for (int c : one.solids().particles().contacts) touching += c > 0;
  EXPECT_GT(touching, 500) << "the spheres must have reached the floor and each other";
  expect_identical(one.solids().particles(), two.solids().particles());
  std::printf(
      "[dry drop] 1000 spheres to 0.3 s (%d touching): two threads equal one, bit for bit\n",
      touching);
}

// run() takes the steps between the driver's tasks in runs of up to 500 (one parallel region
// each): the same as advance() step by step.
TEST(DryDrop, RunsOfStepsGiveTheStepByStepResult) {
  Logger log;
  RunOptions opt;
  opt.write_output = false;
  opt.threads = 2;
  Simulation runs(small_case(150, 0.15, 0.0), log);
  runs.run(opt);
  Simulation single(small_case(150, 0.15, 0.0), log);
  single.initialize(opt);
  while (single.time() < 0.15 - 0.5 * single.time_step()) single.advance();
  EXPECT_EQ(runs.steps(), single.steps());
  EXPECT_GT(runs.steps(), 5000);
  expect_identical(runs.solids().particles(), single.solids().particles());
}

TEST(DryDrop, ShippedCaseSettlesInTheTankAndOutputReadsBack) {
  Logger log;
  const fs::path dir = temp_dir("regression_settle");
  Scene scene = load_case(kCase);
  Simulation sim(std::move(scene), log);
  RunOptions opt;
  opt.output_directory = dir.string();
  opt.end_time_override = 0.6;
  ASSERT_EQ(sim.run(opt), RunStatus::finished);
  const SolidParticles& p = sim.solids().particles();
  ASSERT_EQ(p.size(), 1000u) << "no particle may leave the tank";
  double zmax = 0.0, ke = 0.0, mass = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_GT(p.x[i].x(), 0.0);
    EXPECT_LT(p.x[i].x(), 0.1);
    EXPECT_GT(p.x[i].y(), 0.0);
    EXPECT_LT(p.x[i].y(), 0.04);
    EXPECT_GT(p.x[i].z(), p.radius[i] * 0.9) << "particle " << i << " sank into the floor";
    zmax = std::max(zmax, p.x[i].z());
    ke += 0.5 * p.mass[i] * p.v[i].squaredNorm();
    mass += p.mass[i];
  }
  // 1000 spheres of 4 mm (3.35e-5 m^3) on a 0.1 x 0.04 m floor at a packing fraction of 0.55 to
  // 0.64 form a bed 1.3 to 1.5 cm deep.
  std::printf("[dry drop] bed top %.4f m, kinetic energy per kg %.3e J/kg\n", zmax, ke / mass);
  EXPECT_GT(zmax, 0.011);
  EXPECT_LT(zmax, 0.02);
  EXPECT_LT(ke / mass, 1e-3) << "the bed must be (nearly) at rest after 0.6 s";
  // Output: 61 frames (t = 0, 0.01, ..., 0.6), the last one equal to the state in memory.
  const auto entries = io::read_pvd((dir / "dry_drop.pvd").string());
  int solids_frames = 0;
  std::string last;
  double last_t = -1;
  for (const auto& e : entries)
    if (e.part == "solids") {
      ++solids_frames;
      if (e.time > last_t) last_t = e.time, last = e.file;
    }
  EXPECT_EQ(solids_frames, 61);
  EXPECT_NEAR(last_t, 0.6, 0.5 * sim.time_step())
      << "frames are written at the step nearest each output time";
  const io::ReadBack back = io::read_vtp((dir / last).string());
  ASSERT_EQ(back.points.size(), 3 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(back.points[3 * i + c], p.x[i][c]);
  // stats.csv: a header and one row per frame.
  std::ifstream stats(dir / "stats.csv");
  int lines = 0;
  for (std::string line; std::getline(stats, line);) ++lines;
  EXPECT_EQ(lines, 62);
  EXPECT_TRUE(fs::exists(dir / "run.json"));
  fs::remove_all(dir);
}
