// Rolling resistance (contact.rolling = "constant_torque") against the analytic solution: a 4 mm
// sphere rolling on a flat mesh floor decelerates at 5/7 mu_r g without slipping, so it stops
// after 7 v0 / (5 mu_r g) at 7 v0^2 / (10 mu_r g) (lib/wetsep/validation/rolling.hpp). Without the
// term it rolls on at its initial speed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/reference.hpp"
#include "wetsep/validation/impact.hpp"
#include "wetsep/validation/rolling.hpp"

using namespace wetsep;

namespace {

// The project's 4 mm sphere (E = 1e7 Pa) of hertz_impact_analytic.csv, stepped at 0.2 t_R.
validation::RollingCase sphere(double& dt) {
  const validation::HertzCase hz = validation::read_hertz_case(
      test::reference_path("hertz_impact_analytic.csv"), "proj_d4mm_E1e+07_wall");
  validation::RollingCase c;
  c.radius = hz.radius;
  c.density = hz.density;
  c.young_modulus = hz.young_modulus;
  c.poisson_ratio = hz.poisson_ratio;
  dt = 0.2 * hz.rayleigh_time;
  return c;
}

}  // namespace

TEST(RollingResistance, SphereStopsAtTheAnalyticDistanceAndTime) {
  double dt = 0.0;
  for (double mu_r : {0.05, 0.2})
    for (double v0 : {0.05, 0.2}) {
      validation::RollingCase c = sphere(dt);
      c.rolling_friction = mu_r;
      c.speed = v0;
      const validation::RollingResult r = validation::sphere_rolling_on_plane(c, dt);
      std::printf(
          "rolling sphere mu_r = %.2f, v0 = %.2f m/s (dt = %.3g s, %lld steps): stops after "
          "%.5f m against %.5f m (error %.3f%%) at t = %.4f s against %.4f s (error %.3f%%); "
          "largest slip at the contact %.3g m/s\n",
          mu_r, v0, dt, r.steps, r.distance, r.analytic_distance, 100 * r.distance_error,
          r.stop_time, r.analytic_time, 100 * r.time_error, r.slip);
      EXPECT_LE(r.distance_error, 0.01) << "mu_r " << mu_r << ", v0 " << v0;
      EXPECT_LE(r.time_error, 0.01) << "mu_r " << mu_r << ", v0 " << v0;
      EXPECT_LT(r.slip, 0.01 * v0) << "it must roll, not slide";
    }
}

TEST(RollingResistance, WithoutTheTermTheSphereRollsOn) {
  double dt = 0.0;
  validation::RollingCase c = sphere(dt);
  c.rolling = "none";
  const validation::RollingResult r = validation::sphere_rolling_on_plane(c, dt);
  const double t_end = 1.5 * r.analytic_time;
  std::printf(
      "rolling sphere without rolling resistance: %.5f m in %.3f s (%.2f%% of v0 t; with "
      "mu_r = %.2f it would stop after %.5f m)\n",
      r.distance, t_end, 100 * r.distance / (c.speed * t_end), c.rolling_friction,
      r.analytic_distance);
  EXPECT_LT(r.stop_time, 0.0);
  EXPECT_NEAR(r.distance, c.speed * t_end, 0.01 * c.speed * t_end);
}
