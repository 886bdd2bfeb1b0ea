// A coupled run's output and checkpoints: the settling sphere writes the interaction arrays on
// the solids (interaction, drag and pressure-gradient force, fluid velocity, fluid fraction,
// Reynolds number) and fluid_fraction below 1 on the fluid, stats.csv counts the clamps, run.json
// has its coupling block and the log lists the active terms; a restart continues both phases bit
// for bit; a term switched off is off.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "support/checkpoints.hpp"
#include "support/files.hpp"
#include "support/fluid_cases.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/validation/settling.hpp"

using namespace wetsep;
namespace fs = std::filesystem;

namespace {

using test::temp_dir;

Scene short_case(double end_time) {
  Scene s = load_case(test::validation_case_path("settling_sphere"));
  validation::SettlingOptions o;
  o.end_time = end_time;
  validation::configure_settling(s, o);
  s.output.interval = 0.01;
  return s;
}

}  // namespace

TEST(CoupledOutput, SolidsCarryTheInteractionAndTablesReportIt) {
  const fs::path dir = temp_dir("coupled_out");
  std::vector<std::string> info;
  Logger log([&](LogLevel, const std::string& m) { info.push_back(m); });
  Simulation sim(short_case(0.02), log);
  RunOptions opt;
  opt.output_directory = dir.string();
  ASSERT_EQ(sim.run(opt), RunStatus::finished);
  ASSERT_TRUE(sim.has_coupling());
  bool listed = false;
  for (const auto& m : info)
    listed = listed || (m.find("coupling: terms: drag (di_felice), pressure gradient, "
                               "back-reaction on the fluid") != std::string::npos);
  EXPECT_TRUE(listed);
  std::string last_solids, last_fluid;
  double ts = -1, tf = -1;
  for (const auto& e : io::read_pvd((dir / "settling_sphere.pvd").string())) {
    if (e.part == "solids" && e.time > ts) ts = e.time, last_solids = e.file;
    if (e.part == "fluid" && e.time > tf) tf = e.time, last_fluid = e.file;
  }
  const io::ReadBack s = io::read_vtp((dir / last_solids).string());
  std::map<std::string, std::vector<double>> a;
  for (const auto& arr : s.arrays) a[arr.name] = arr.values;
  for (const char* name : {"interaction_force", "drag_force", "pressure_gradient_force",
                           "fluid_velocity", "fluid_fraction", "reynolds_number"})
    ASSERT_TRUE(a.count(name)) << name;
  // One sphere of 1200 sinking for 0.02 s: buoyancy up (~rho V g), drag up, Re > 0, eps < 1.
  const double V = kPi / 6 * 0.004 * 0.004 * 0.004;
  EXPECT_NEAR(a["pressure_gradient_force"][2] / (1000 * V * 9.81), 1.0, 0.02);
  EXPECT_GT(a["drag_force"][2], 0.0);
  EXPECT_NEAR(a["interaction_force"][2], a["drag_force"][2] + a["pressure_gradient_force"][2],
              1e-12);
  EXPECT_GT(a["reynolds_number"][0], 1.0);
  EXPECT_LT(a["fluid_fraction"][0], 1.0);
  EXPECT_GT(a["fluid_fraction"][0], 0.98);
  const io::ReadBack f = io::read_vtp((dir / last_fluid).string());
  double eps_min = 1.0;
  for (const auto& arr : f.arrays)
    if (arr.name == "fluid_fraction")
      for (double v : arr.values) eps_min = std::min(eps_min, v);
  EXPECT_LT(eps_min, 0.995);
  std::ifstream table(dir / "stats.csv");
  std::string header;
  std::getline(table, header);
  EXPECT_NE(header.find(",fluid_fraction_clamps"), std::string::npos) << header;
  std::ifstream json(dir / "run.json");
  std::stringstream js;
  js << json.rdbuf();
  EXPECT_NE(js.str().find("\"coupling\": {\"drag\": \"di_felice\""), std::string::npos) << js.str();
  EXPECT_NE(js.str().find("\"fluid_fraction_clamps\": 0"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CoupledOutput, RestartContinuesBothPhasesBitIdentically) {
  const fs::path dir_a = temp_dir("coupled_restart_a"), dir_b = temp_dir("coupled_restart_b");
  Logger log;
  RunOptions opt;
  opt.threads = 1;
  opt.output_directory = dir_a.string();
  Scene scene = short_case(0.02);
  scene.checkpoint.interval = 0.01;
  const test::RestartedRuns runs = test::run_and_restart(scene, log, opt, dir_a, dir_b);
  const Simulation &a = *runs.a, &b = *runs.b;
  EXPECT_EQ(a.steps(), b.steps());
  const auto &fa = a.fluid().particles(), &fb = b.fluid().particles();
  ASSERT_EQ(fa.size(), fb.size());
  for (std::size_t i = 0; i < fa.size(); ++i) {
    ASSERT_EQ(fa.x[i], fb.x[i]) << "fluid particle " << i;
    ASSERT_EQ(fa.v[i], fb.v[i]);
    ASSERT_EQ(fa.rho[i], fb.rho[i]);
    ASSERT_EQ(fa.eps[i], fb.eps[i]);
  }
  const auto &sa = a.solids().particles(), &sb = b.solids().particles();
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    ASSERT_EQ(sa.x[i], sb.x[i]);
    ASSERT_EQ(sa.v[i], sb.v[i]);
  }
  fs::remove_all(dir_a);
  fs::remove_all(dir_b);
}

TEST(CoupledOutput, TermsSwitchOff) {
  // Without the pressure-gradient force and the drag the sphere falls freely; without coupling
  // the fluid does not see it either.
  for (int variant = 0; variant < 2; ++variant) {
    Scene s = short_case(0.03);
    if (variant == 0) {
      s.coupling.drag_force = false;
      s.coupling.pressure_gradient_force = false;
    } else {
      s.coupling.enabled = false;
    }
    Logger log;
    Simulation sim(s, log);
    RunOptions opt;
    opt.write_output = false;
    sim.initialize(opt);
    while (sim.time() < 0.03) sim.advance();
    EXPECT_NEAR(sim.solids().particles().v[0].z(), -9.81 * sim.time(), 1e-9 * 9.81);
    EXPECT_EQ(sim.has_coupling(), variant == 0);
    double eps_min = 1.0;
    for (double e : sim.fluid().particles().eps) eps_min = std::min(eps_min, e);
    if (variant == 0)
      EXPECT_LT(eps_min, 0.995);  // the fluid fraction is still there
    else
      EXPECT_EQ(eps_min, 1.0);
  }
}

TEST(CoupledOutput, FluidFractionBelowTheClampIsCountedNeverNaN) {
  // The porous block packed at spacing d (eps = 1 - pi/6 = 0.476) with the clamp at 0.5: every
  // fluid particle is clamped at every step, and the run stays finite.
  Scene s = load_case(test::validation_case_path("hindered_settling"));
  const double d = s.classes[0].size.diameter, L = 12 * d;
  s.run.domain = Box{Vec3::Zero(), Vec3::Constant(L)};
  s.classes[0].count = 12 * 12 * 12;
  s.classes[0].insertion.spacing = d;
  s.classes[0].insertion.region = Box{Vec3::Zero(), Vec3::Constant(L * (1 + 1e-12))};
  s.fluid->fills[0].box = Box{Vec3::Zero(), Vec3::Constant(L)};
  s.fluid->spacing = d;
  s.coupling.min_fluid_fraction = 0.5;
  Logger log;
  Simulation sim(s, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  for (int k = 0; k < 20; ++k) sim.advance();
  const auto& f = sim.fluid().particles();
  for (std::size_t a = 0; a < f.size(); ++a) {
    ASSERT_TRUE(std::isfinite(f.rho[a]) && std::isfinite(f.v[a].norm())) << a;
    ASSERT_GE(f.eps[a], 0.5);
  }
  for (const auto& v : sim.solids().particles().v) ASSERT_TRUE(std::isfinite(v.norm()));
  std::printf(
      "packed block: %lld clamps in %lld steps (%zu fluid particles), lowest eps before "
      "clamping %.4f\n",
      sim.coupling().clamped_total(), sim.steps(), f.size(),
      sim.coupling().min_fluid_fraction_seen());
  EXPECT_GE(sim.coupling().clamped_total(), static_cast<long long>(f.size()) * sim.steps());
  EXPECT_LT(sim.coupling().min_fluid_fraction_seen(), 0.5);
}
