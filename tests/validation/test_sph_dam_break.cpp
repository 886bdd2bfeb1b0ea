// Dam break against Martin & Moyce (1952), n^2 = 2 (../shared/reference/martin_moyce_1952.csv,
// MM Table 2): the surge front Z = x_front / a against T = t sqrt(2 g / a), for T up to 3, from
// the shipped case cases/validation/dam_break.toml (quasi-2-D slab, periodic in y). The error is
// the relative deviation (Z_sim - Z_exp) / Z_exp, as mean of its magnitude and maximum, raw
// (simulation released at T = 0, the target) and with the gate-lag treatment of the CSV header
// (simulated time shifted by +0.175 in T, as Lethe does), printed for information.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "support/fluid_cases.hpp"
#include "support/reference.hpp"
#include "wetsep/analysis/dam_break.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

constexpr double kA = 0.05715;  // column width, m (2.25 in)

analysis::FrontCurve run_front(const Scene& scene, double t_end) {
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  const double dx = scene.fluid->spacing;
  const double tscale = std::sqrt(2.0 * -scene.run.gravity.z() / kA);  // T = t sqrt(2 g / a)
  analysis::FrontCurve f;
  f.add(0.0, analysis::surge_front(sim.fluid().particles().x, dx) / kA);
  while (sim.time() < t_end) {
    sim.advance();
    f.add(sim.time() * tscale, analysis::surge_front(sim.fluid().particles().x, dx) / kA);
  }
  EXPECT_EQ(sim.fluid().removed(), 0) << "water left the domain";
  return f;
}

// The front of `profile`'s settings against MM Table 2 up to T = 3: the raw mean deviation at
// most 8 %, and the front still accelerating at T = 3.
void check_front(const std::string& profile) {
  const Scene scene = test::load_validation_case("dam_break", {}, profile);
  const double t3 = 3.0 / std::sqrt(2.0 * 9.81 / kA);  // T = 3
  const analysis::FrontCurve f = run_front(scene, t3 + 0.002);
  const auto exp =
      analysis::read_martin_moyce(test::reference_path("martin_moyce_1952.csv"), 2, "MM_T2");
  const auto raw = analysis::front_deviation(f, exp, 3.0, 0.0);
  const auto lag = analysis::front_deviation(f, exp, 3.0, 0.175);
  std::printf(
      "dam break (%s settings, dx = a/%.0f, %d points of MM Table 2, T <= 3): raw mean %.2f%% "
      "max %.2f%%; with gate lag +0.175: mean %.2f%% max %.2f%%\n",
      profile.empty() ? "default" : profile.c_str(), kA / scene.fluid->spacing, raw.points,
      100 * raw.mean, 100 * raw.max, 100 * lag.mean, 100 * lag.max);
  for (double T : {0.5, 1.0, 1.5, 2.0, 2.5, 3.0}) std::printf("  T = %.1f: Z = %.3f\n", T, f.at(T));
  ASSERT_GE(raw.points, 10);
  EXPECT_LE(raw.mean, 0.08);
  // The front moves out and keeps accelerating towards the experiment's slope.
  EXPECT_GT(f.at(3.0), 3.0);
}

}  // namespace

TEST(DamBreak, SurgeFrontFollowsMartinMoyce) {
  check_front("");
}

// The `fast` profile (cubic spline, h = 1.3 dx), which the throughput comparison with PySPH uses:
// its accuracy is held to the same bound.
TEST(DamBreak, FastProfileSurgeFrontFollowsMartinMoyce) {
  check_front("fast");
}
