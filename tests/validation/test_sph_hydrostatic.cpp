// Hydrostatic tank: the shipped case cases/validation/hydrostatic.toml (water 0.1 m deep at rest
// in geometry/tank.stl, open top) for 1 s. Checked against rho g (H - z): the pressure at probes
// on the tank's vertical centre line away from the free surface (Shepard interpolation of the
// particles' pressure), the largest particle speed against sqrt(g H), and no particle on the
// solid side of the wall or lost. The speed is reported for the whole run and after its first
// 0.1 s.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "support/fluid_cases.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/geometry/wall_sampling.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/validation/fluid_checks.hpp"

using namespace wetsep;

namespace {

void check_tank(const std::string& profile) {
  const Scene scene = test::load_validation_case("hydrostatic", {}, profile);
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  const double H = *scene.fluid->fills[0].level, g = 9.81;
  const double u_ref = std::sqrt(g * H);
  double vmax = 0.0, t_vmax = 0.0, vmax_settled = 0.0, t_settled = 0.0;
  while (sim.time() < scene.run.end_time) {
    sim.advance();
    if (sim.steps() % 10 == 0) {
      const double v = sim.fluid().max_speed();
      if (v > vmax) vmax = v, t_vmax = sim.time();
      if (sim.time() >= 0.1 && v > vmax_settled) vmax_settled = v, t_settled = sim.time();
    }
  }
  const auto& f = sim.fluid().particles();
  // Probes on the centre line, from 0.1 H to 0.8 H (at least 2 h below the surface).
  const validation::HydrostaticError e =
      validation::hydrostatic_pressure_error(sim.fluid(), 0.05, 0.02, H, g);
  const double worst = e.worst, worst_z = e.worst_z, worst_bottom = e.worst_of_bottom;
  const int probes = e.probes;
  // No particle behind the wall.
  const MeshWall& tank = *sim.walls()[0];
  const SignedDistance sd(tank.reference_mesh(), tank.tree());
  int behind = 0;
  for (const Vec3& x : f.x) behind += sd(x) <= 0.0;
  std::printf(
      "hydrostatic tank (%s settings, dx = %.4g m, %zu particles, %lld steps to t = %.2f s): "
      "pressure "
      "at %d probes within %.2f%% of rho g (H - z) (worst at z = %.3f m; %.2f%% of rho g "
      "H); max speed %.3g m/s = %.2f%% of sqrt(gH) (at t = %.3f s), after 0.1 s %.3g m/s = "
      "%.2f%% (at t = %.3f s); %d particles behind the wall, %lld lost\n",
      profile.empty() ? "default" : profile.c_str(), scene.fluid->spacing, f.size(), sim.steps(),
      sim.time(), probes, 100 * worst, worst_z, 100 * worst_bottom, vmax, 100 * vmax / u_ref,
      t_vmax, vmax_settled, 100 * vmax_settled / u_ref, t_settled, behind, sim.fluid().removed());
  EXPECT_LE(worst, 0.02);
  EXPECT_LE(vmax, 0.01 * u_ref);
  EXPECT_LE(vmax_settled, 0.01 * u_ref);
  EXPECT_EQ(behind, 0);
  EXPECT_EQ(sim.fluid().removed(), 0);
  EXPECT_GE(sim.time(), 1.0);
}

}  // namespace

TEST(Hydrostatic, TankAtRestKeepsHydrostaticPressure) {
  check_tank("");
}

// The `fast` profile (cubic spline, h = 1.3 dx), which the throughput comparison with PySPH uses,
// held to the same bounds.
TEST(Hydrostatic, FastProfileKeepsHydrostaticPressure) {
  check_tank("fast");
}
