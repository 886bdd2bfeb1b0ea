// Probes of the water (probes.csv, sph/probes.hpp): in the hydrostatic tank at rest a height
// probe reads the depth, in the middle and beside a wall, a pressure probe rho0 g (H - z) in the
// water and on the floor and 0 in the air; the table has a row per probe interval, and a restart
// from a checkpoint continues it as the run without a stop wrote it; a probe outside the domain,
// or a case without water, is an input error naming the file, line and key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "support/checkpoints.hpp"
#include "support/files.hpp"
#include "support/fluid_cases.hpp"
#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"

using namespace wetsep;
namespace fs = std::filesystem;

namespace {

constexpr double kDepth = 0.1, kRho = 1000.0, kG = 9.81;

// The hydrostatic tank (0.1 x 0.04 m, water 0.1 m deep) at dx = 5 mm with probes.
Scene tank_with_probes(double end_time) {
  Scene s = test::load_validation_case(
      "hydrostatic",
      {{"end_time", std::to_string(end_time)}, {"interval", "0.01"}, {"spacing", "0.005"}});
  auto add = [&](const std::string& name, Probe::Kind kind, Vec3 x) {
    Probe p;
    p.name = name;
    p.kind = kind;
    p.position = x;
    s.probes.push_back(p);
  };
  add("middle", Probe::Kind::height, {0.05, 0.02, 0.0});
  add("wall", Probe::Kind::height, {0.001, 0.02, 0.0});  // 1 mm from the wall x = 0
  add("mid_depth", Probe::Kind::pressure, {0.05, 0.02, 0.05});
  add("floor", Probe::Kind::pressure, {0.05, 0.02, 0.0});
  add("air", Probe::Kind::pressure, {0.05, 0.02, 0.13});
  s.output.probe_interval = 0.002;
  return s;
}

InputError case_error(const std::string& text) {
  try {
    const Scene s = load_case_from_string(text, test::validation_case_path("hydrostatic"), "");
    Logger log;
    Simulation sim(s, log);
    sim.initialize(RunOptions{});
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("", 0, 0, "", "");
}

std::string hydrostatic_text() {
  return test::read_text(test::validation_case_path("hydrostatic"));
}

}  // namespace

TEST(Probes, ReadTheDepthAndThePressureOfWaterAtRest) {
  const fs::path dir = test::temp_dir("probes_rest");
  Logger log;
  Simulation sim(tank_with_probes(0.05), log);
  RunOptions opt;
  opt.threads = 1;
  opt.output_directory = dir.string();
  ASSERT_EQ(sim.run(opt), RunStatus::finished);
  const analysis::ReferenceTable t = analysis::read_reference_table((dir / "probes.csv").string());
  ASSERT_EQ(t.columns, (std::vector<std::string>{"time", "middle_m", "wall_m", "mid_depth_Pa",
                                                 "floor_Pa", "air_Pa"}));
  ASSERT_EQ(t.rows.size(), 26u);                  // t = 0, 0.002, ..., 0.05
  EXPECT_NEAR(t.number(25, "time"), 0.05, 2e-4);  // (the step at or after each row time)
  for (const std::size_t r : {std::size_t{0}, t.rows.size() - 1}) {
    const double middle = t.number(r, "middle_m"), wall = t.number(r, "wall_m");
    const double p_mid = t.number(r, "mid_depth_Pa"), p_floor = t.number(r, "floor_Pa");
    std::printf(
        "probes at t = %.3f s: depth %.5f m in the middle (%+.2f%%), %.5f m beside the wall "
        "(%+.2f%%); pressure %.1f Pa at mid-depth (%+.2f%% of rho0 g H/2), %.1f Pa on the floor "
        "(%+.2f%% of rho0 g H), %.1f Pa in the air\n",
        t.number(r, "time"), middle, 100 * (middle / kDepth - 1), wall, 100 * (wall / kDepth - 1),
        p_mid, 100 * (p_mid / (0.5 * kRho * kG * kDepth) - 1), p_floor,
        100 * (p_floor / (kRho * kG * kDepth) - 1), t.number(r, "air_Pa"));
    // The lattice fills the tank to the level exactly; the water compresses by rho g H / (rho0
    // c0^2) ~ 1e-3 of the depth and the wall takes part of a gauge's kernel beside it.
    EXPECT_NEAR(middle, kDepth, 0.005 * kDepth);
    EXPECT_NEAR(wall, kDepth, 0.01 * kDepth);
    // The hydrostatic validation holds the pressure to 2 % of rho0 g H in the bulk; on the floor
    // the Shepard sum reaches half a kernel (the fluid's side) and reads half a spacing higher.
    EXPECT_NEAR(p_mid, 0.5 * kRho * kG * kDepth, 0.02 * kRho * kG * kDepth);
    EXPECT_NEAR(p_floor, kRho * kG * kDepth, 0.05 * kRho * kG * kDepth);
    EXPECT_EQ(t.number(r, "air_Pa"), 0.0);
  }
  fs::remove_all(dir);
}

TEST(Probes, RestartContinuesTheTableAsTheRunWithoutAStop) {
  const fs::path dir_a = test::temp_dir("probes_restart_a"),
                 dir_b = test::temp_dir("probes_restart_b");
  Logger log;
  Scene scene = tank_with_probes(0.02);
  scene.checkpoint.interval = 0.01;
  RunOptions opt;
  opt.threads = 1;
  // The run again into b, stopped by its checkpoint at 0.01 s and continued from it.
  test::run_and_restart(scene, log, opt, dir_a, dir_b, true);
  const std::string ta = test::read_text(dir_a / "probes.csv");
  const std::string tb = test::read_text(dir_b / "probes.csv");
  EXPECT_EQ(std::count(ta.begin(), ta.end(), '\n'), 12);  // header and t = 0 .. 0.02
  EXPECT_EQ(ta, tb);
  fs::remove_all(dir_a);
  fs::remove_all(dir_b);
}

TEST(Probes, OutsideTheDomainOrWithoutWaterIsAnInputError) {
  const std::string base = hydrostatic_text();
  const InputError e = case_error(base +
                                  "\n[[probes]]\nname = \"deep\"\nkind = \"height\"\n"
                                  "position = [0.05, 0.02, -1.0]\n");
  EXPECT_EQ(e.key(), "probes[0].position");
  EXPECT_GT(e.line(), 0);
  EXPECT_NE(std::string(e.what()).find("outside the run's domain"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("hydrostatic.toml"), std::string::npos) << e.what();
  // The same case without its [fluid] (and so without its fill).
  std::string dry = base;
  dry.erase(dry.find("[fluid]"), dry.find("[[walls]]") - dry.find("[fluid]"));
  const InputError d =
      case_error(dry + "\n[[probes]]\nname = \"p\"\nkind = \"pressure\"\nposition = [0, 0, 0]\n");
  EXPECT_NE(std::string(d.what()).find("needs a [fluid]"), std::string::npos) << d.what();
  EXPECT_NE(d.key().find("probes[0]"), std::string::npos) << d.key();
}
