// The fluid in a run's output and checkpoints: the hydrostatic case writes a `fluid` part with
// velocity, pressure, density and fluid_fraction (and its `boundary` part) in the one .pvd
// collection, fluid.csv and run.json report it, and a restart from a checkpoint continues the
// fluid bit for bit; water leaving the domain is removed and counted.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "support/checkpoints.hpp"
#include "support/files.hpp"
#include "support/fluid_cases.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;
namespace fs = std::filesystem;

namespace {

using test::temp_dir;

// The hydrostatic tank at dx = 5 mm: 20 x 8 x 20 = 3200 fluid particles.
Scene short_case(double end_time) {
  return test::load_validation_case(
      "hydrostatic",
      {{"end_time", std::to_string(end_time)}, {"interval", "0.01"}, {"spacing", "0.005"}});
}

}  // namespace

TEST(FluidOutput, PartsArraysAndTablesReadBack) {
  const fs::path dir = temp_dir("fluid_out");
  Logger log;
  Simulation sim(short_case(0.02), log);
  RunOptions opt;
  opt.output_directory = dir.string();
  ASSERT_EQ(sim.run(opt), RunStatus::finished);
  const auto entries = io::read_pvd((dir / "hydrostatic.pvd").string());
  std::set<std::string> parts;
  std::string last_fluid;
  double last_t = -1.0;
  int fluid_frames = 0;
  for (const auto& e : entries) {
    parts.insert(e.part);
    if (e.part == "fluid") {
      ++fluid_frames;
      if (e.time > last_t) last_t = e.time, last_fluid = e.file;
    }
  }
  EXPECT_EQ(parts, (std::set<std::string>{"fluid", "boundary", "wall_tank"}));
  EXPECT_EQ(fluid_frames, 3);  // t = 0, 0.01, 0.02
  const io::ReadBack back = io::read_vtp((dir / last_fluid).string());
  const auto& f = sim.fluid().particles();
  ASSERT_EQ(back.points.size(), 3 * f.size());
  for (std::size_t i = 0; i < f.size(); ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(back.points[3 * i + c], f.x[i][c]);
  std::set<std::string> arrays;
  for (const auto& a : back.arrays) {
    arrays.insert(a.name);
    if (a.name == "fluid_fraction") {
      for (double v : a.values) ASSERT_EQ(v, 1.0);
    }
    if (a.name == "pressure") {
      double pmax = 0.0;
      for (double v : a.values) pmax = std::max(pmax, v);
      EXPECT_NEAR(pmax, 1000.0 * 9.81 * 0.0975, 60.0) << "the bottom layer's pressure";
    }
  }
  for (const char* name : {"velocity", "pressure", "density", "fluid_fraction", "id"})
    EXPECT_TRUE(arrays.count(name)) << name;
  std::ifstream table(dir / "fluid.csv");
  std::string header, line;
  std::getline(table, header);
  EXPECT_EQ(header.rfind("time,step,fluid_particles,fluid_removed", 0), 0u) << header;
  int rows = 0;
  while (std::getline(table, line)) ++rows;
  EXPECT_EQ(rows, 3);
  std::ifstream json(dir / "run.json");
  std::stringstream js;
  js << json.rdbuf();
  EXPECT_NE(js.str().find("\"fluid\": {\"particles\": 3200"), std::string::npos) << js.str();
  EXPECT_NE(js.str().find("steps_bound_by"), std::string::npos);
  fs::remove_all(dir);
}

TEST(FluidOutput, RestartContinuesTheFluidBitIdentically) {
  const fs::path dir_a = temp_dir("fluid_restart_a"), dir_b = temp_dir("fluid_restart_b");
  Logger log;
  RunOptions opt;
  opt.threads = 1;
  opt.output_directory = dir_a.string();
  Scene scene = short_case(0.02);
  scene.checkpoint.interval = 0.01;
  const test::RestartedRuns runs = test::run_and_restart(scene, log, opt, dir_a, dir_b);
  const Simulation &a = *runs.a, &b = *runs.b;
  EXPECT_EQ(a.steps(), b.steps());
  EXPECT_EQ(a.time(), b.time());
  const auto &fa = a.fluid().particles(), &fb = b.fluid().particles();
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    ASSERT_EQ(fa.id[i], fb.id[i]);
    ASSERT_EQ(fa.x[i], fb.x[i]) << "particle " << i;
    ASSERT_EQ(fa.v[i], fb.v[i]);
    ASSERT_EQ(fa.rho[i], fb.rho[i]);
  }
  fs::remove_all(dir_a);
  fs::remove_all(dir_b);
}

// Water that leaves the domain (here the dam-break surge crossing x = 0.12 m, inside the
// channel) is removed and counted, and the run goes on to its end.
TEST(FluidOutput, WaterLeavingTheDomainIsRemovedAndCounted) {
  const double dx = 0.05715 / 10;
  auto num = [](double v) { return std::to_string(v); };
  const Scene scene = test::load_validation_case(
      "dam_break",
      {{"end_time", "0.12"},
       {"spacing", num(dx)},
       {"domain", "{ min = [-0.03, 0.0, -0.03], max = [0.12, " + num(8 * dx) + ", 0.26] }"},
       {"box", "{ min = [0.0, 0.0, 0.0], max = [0.05715, " + num(8 * dx) + ", 0.1143] }"}});
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  const std::size_t n0 = sim.fluid().particles().size();
  while (sim.time() < scene.run.end_time) sim.advance();
  const std::size_t n1 = sim.fluid().particles().size();
  std::printf("dam break cut at x = 0.12 m: %zu of %zu particles removed by t = %.3f s\n", n0 - n1,
              n0, sim.time());
  EXPECT_GT(sim.fluid().removed(), 0);
  EXPECT_EQ(static_cast<long long>(n0 - n1), sim.fluid().removed());
  for (const Vec3& x : sim.fluid().particles().x) EXPECT_LE(x.x(), 0.12);
}
