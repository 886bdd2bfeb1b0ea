// The time step at its stability limit and ten times above it, and the stability monitor:
//   - DEM: the paper's 1000 spheres dropped into the tank (cases/dry_drop.toml, a dense pile at
//     the end) run with the step at the stable limit the case reader accepts, half the Rayleigh
//     time, and come to rest; ten times that is refused, naming run.time_step;
//   - fluid: the hydrostatic tank (cases/validation/hydrostatic.toml) runs with its step fixed
//     at the stable limit and stays at rest; ten times it is refused, naming fluid.time_step;
//   - a non-finite velocity of a solid or of a fluid particle stops the next step with an
//     InstabilityError naming the quantity, the particle and the time (never a silent NaN).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include "support/files.hpp"
#include "support/fluid_cases.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_system.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

using test::read_text;

// cases/dry_drop.toml with `rayleigh_fraction = ...` replaced by `time_step = dt`.
Scene dry_drop(double dt, double end_time) {
  const std::string path = std::string(WETSEP_SOURCE_DIR) + "/cases/dry_drop.toml";
  std::string text = read_text(path);
  std::ostringstream ts;
  ts.precision(17);
  ts << "time_step = " << dt;
  text = std::regex_replace(text, std::regex("rayleigh_fraction = [^\n]*"), ts.str());
  text = std::regex_replace(text, std::regex("end_time = [^\n]*"),
                            "end_time = " + std::to_string(end_time),
                            std::regex_constants::format_first_only);
  return load_case_from_string(text, path);
}

// cases/validation/hydrostatic.toml with a fixed fluid step (dt > 0) and a shorter run.
Scene hydrostatic(double dt, double end_time) {
  const std::string path = test::validation_case_path("hydrostatic");
  std::string text = read_text(path);
  if (dt > 0.0) {
    std::ostringstream ts;
    ts.precision(17);
    ts << "[fluid]\ntime_step = " << dt;
    text = std::regex_replace(text, std::regex("\\[fluid\\]"), ts.str());
  }
  text = std::regex_replace(text, std::regex("end_time = [^\n]*"),
                            "end_time = " + std::to_string(end_time),
                            std::regex_constants::format_first_only);
  // 6.7 mm spacing (six particles across the tank, as the coarse S1): the step's limit, not
  // the resolution, is under test.
  text = std::regex_replace(text, std::regex("spacing = [^\n]*"), "spacing = 0.0066666666666667",
                            std::regex_constants::format_first_only);
  return load_case_from_string(text, path);
}

Logger quiet() {
  return Logger([](LogLevel, const std::string&) {});
}

double rayleigh_time_of_dry_drop() {
  // The light class (800 kg/m^3) has the shortest Rayleigh time: E = 1e7 Pa, nu = 0.3, r = 2 mm.
  return rayleigh_time(0.002, 800.0, 1.0e7, 0.3);
}

}  // namespace

TEST(TimeStepLimits, DemAtTheStableLimitRunsAndTenTimesItIsRefused) {
  const double t_r = 0.5 * rayleigh_time_of_dry_drop();  // the stable limit
  Logger log = quiet();
  Simulation sim(dry_drop(t_r, 1.0), log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  const double e0 = sim.solids().kinetic_energy() + sim.solids().potential_energy();
  double e_max = -1e300, v_max = 0.0;
  std::string failure;
  try {
    while (sim.time() < 1.0 - 0.5 * sim.time_step()) {
      sim.advance();
      e_max = std::max(e_max, sim.solids().kinetic_energy() + sim.solids().potential_energy() +
                                  sim.solids().elastic_energy());
      for (const Vec3& v : sim.solids().particles().v) v_max = std::max(v_max, v.norm());
    }
  } catch (const InstabilityError& e) {
    failure = e.what();
  }
  const SolidParticles& p = sim.solids().particles();
  double lowest = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i) lowest = std::min(lowest, p.x[i].z() / p.radius[i]);
  std::printf(
      "DEM at dt = t_R / 2 = %.4g s: %lld steps, %zu spheres left, fastest %.3f m/s, energy "
      "(kinetic + potential + elastic) at most %+.3e J against %.3e J at the start; lowest "
      "centre %.3f r above the floor; %s\n",
      t_r, sim.steps(), p.size(), v_max, e_max - e0, e0, lowest,
      failure.empty() ? "ran to the end" : failure.c_str());
  EXPECT_TRUE(failure.empty()) << failure;
  EXPECT_EQ(p.size(), 1000u);
  EXPECT_LT(e_max, e0 + 1e-3 * std::abs(e0)) << "the energy rose";
  EXPECT_GT(lowest, 0.5) << "a sphere went through the floor";
  EXPECT_LT(sim.solids().kinetic_energy(), 1e-6 * e0) << "the pile is not at rest";

  // Between the limit and the Rayleigh time (accepted before the limit was measured): refused.
  try {
    Simulation refused(dry_drop(1.2 * t_r, 1.0), log);
    FAIL() << "a step of 0.6 x the Rayleigh time was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "run.time_step");
  }
  try {
    Simulation refused(dry_drop(10.0 * t_r, 1.0), log);
    FAIL() << "a step of 10 x the stable limit was accepted";
  } catch (const InputError& e) {
    std::printf("DEM at 5 t_R: %s\n", e.what());
    EXPECT_EQ(e.key(), "run.time_step");
    EXPECT_GT(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("stable limit"), std::string::npos);
  }
}

TEST(TimeStepLimits, FluidAtItsStableLimitStaysAtRestAndTenTimesItIsRefused) {
  Logger log = quiet();
  // The stable step of the water at rest, as the adaptive step starts.
  const double dt = Simulation(hydrostatic(0.0, 0.3), log).time_step();
  Simulation sim(hydrostatic(dt, 0.3), log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  double v_max = 0.0;
  std::string failure;
  try {
    while (sim.time() < 0.3 - 0.5 * dt) {
      sim.advance();
      v_max = std::max(v_max, sim.fluid().max_speed());
    }
  } catch (const InstabilityError& e) {
    failure = e.what();
  }
  const double scale = std::sqrt(9.81 * 0.1);  // sqrt(g H)
  std::printf(
      "fluid at its stable step %.4g s (fixed): %lld steps to %.2f s; largest spurious speed "
      "%.4f m/s = %.2f %% of sqrt(g H); %s\n",
      dt, sim.steps(), sim.time(), v_max, 100.0 * v_max / scale,
      failure.empty() ? "ran to the end" : failure.c_str());
  EXPECT_TRUE(failure.empty()) << failure;
  EXPECT_LT(v_max, 0.01 * scale);
  EXPECT_EQ(sim.fluid().removed(), 0);

  try {
    Simulation refused(hydrostatic(10.0 * dt, 0.3), log);
    FAIL() << "a fluid step of 10 x the stable limit was accepted";
  } catch (const InputError& e) {
    std::printf("fluid at 10 x its limit: %s\n", e.what());
    EXPECT_EQ(e.key(), "fluid.time_step");
    EXPECT_NE(std::string(e.what()).find("stable limit"), std::string::npos);
  }
}

TEST(StabilityMonitor, ANonFiniteSolidVelocityStopsTheRunNamingIt) {
  Logger log = quiet();
  Simulation sim(dry_drop(0.2 * rayleigh_time_of_dry_drop(), 0.1), log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  for (int k = 0; k < 10; ++k) sim.advance();
  SolidParticles& p = sim.solids().particles();
  const std::uint64_t id = p.id[17];
  p.v[17].x() = std::numeric_limits<double>::quiet_NaN();
  try {
    sim.advance();
    FAIL() << "a NaN velocity went unnoticed";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    std::printf("%s\n", m.c_str());
    EXPECT_NE(m.find("unstable at t = "), std::string::npos) << m;
    EXPECT_NE(m.find("step 11"), std::string::npos) << m;
    EXPECT_NE(m.find("solid particle " + std::to_string(id)), std::string::npos) << m;
    EXPECT_NE(m.find("not finite"), std::string::npos) << m;
  }
}

TEST(StabilityMonitor, ANonFiniteFluidParticleIsNotRemovedSilently) {
  Logger log = quiet();
  Simulation sim(hydrostatic(0.0, 0.1), log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  for (int k = 0; k < 5; ++k) sim.advance();
  sph::FluidParticles& f = sim.fluid().particles();
  const std::uint64_t id = f.id[100];
  f.v[100].z() = std::numeric_limits<double>::infinity();
  try {
    sim.advance();
    FAIL() << "an infinite fluid velocity went unnoticed";
  } catch (const InstabilityError& e) {
    const std::string m = e.what();
    std::printf("%s\n", m.c_str());
    EXPECT_NE(m.find("fluid particle " + std::to_string(id)), std::string::npos) << m;
    EXPECT_NE(m.find("finite"), std::string::npos) << m;
  }
}
