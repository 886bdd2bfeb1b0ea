// Solids honour periodic axes: a sphere leaving one side enters at the other with its velocity,
// and two spheres that meet across the periodic boundary collide as they would anywhere else:
// the same restitution and the same momentum exchange as a head-on collision in the middle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/dem_driver.hpp"

using namespace wetsep;

namespace {

// Two equal spheres approaching head-on along x at +-v, centred on x = x0 and x0 + 3 r apart.
// Returns their x-velocities after the collision.
std::pair<double, double> collide(double x0, bool periodic) {
  test::DemSetup s;
  s.materials = {test::material("m", 1e7, 0.3, 0.5)};
  s.model.tangential = "none";
  s.domain = Box{Vec3(0, 0, 0), Vec3(0.1, 0.05, 0.05)};
  auto sys = test::make_system(s);
  sys->set_max_diameter(0.004);
  if (periodic) sys->set_periodic({true, false, false});
  const double r = 0.002, v = 0.5;
  auto& p = sys->particles();
  p.add(0, 0, 0, r, 1000.0, Vec3(x0, 0.025, 0.025), Vec3(v, 0, 0));
  p.add(1, 0, 0, r, 1000.0, sys->grid_wrap(Vec3(x0 + 3 * r, 0.025, 0.025)), Vec3(-v, 0, 0));
  sys->sync_sizes();
  const double dt = 1e-6;
  sys->compute_forces(dt);
  for (int k = 0; k < 8000; ++k) sys->step(dt, (k + 1) * dt);
  return {p.v[0].x(), p.v[1].x()};
}

}  // namespace

TEST(DemPeriodic, CollisionAcrossTheBoundaryEqualsOneInTheMiddle) {
  const auto mid = collide(0.05, false);
  const auto across = collide(0.1 - 1.5 * 0.002, true);  // the gap straddles x = 0.1 = 0
  std::printf("head-on, e = 0.5: middle v' = %.6f / %.6f m/s, across the periodic boundary "
              "%.6f / %.6f m/s\n",
              mid.first, mid.second, across.first, across.second);
  EXPECT_NEAR(mid.first, -0.25, 0.01);  // restitution 0.5
  EXPECT_NEAR(across.first, mid.first, 1e-5);  // positions round differently
  EXPECT_NEAR(across.second, mid.second, 1e-5);
}

TEST(DemPeriodic, ASphereLeavingOneSideEntersAtTheOther) {
  test::DemSetup s;
  s.materials = {test::material("m", 1e7, 0.3, 0.5)};
  s.domain = Box{Vec3(0, 0, 0), Vec3(0.1, 0.05, 0.05)};
  auto sys = test::make_system(s);
  sys->set_max_diameter(0.004);
  sys->set_periodic({true, false, false});
  auto& p = sys->particles();
  p.add(0, 0, 0, 0.002, 1000.0, Vec3(0.099, 0.025, 0.025), Vec3(1.0, 0, 0));
  sys->sync_sizes();
  sys->compute_forces(1e-4);
  for (int k = 0; k < 20; ++k) sys->step(1e-4, (k + 1) * 1e-4);  // 2 mm
  EXPECT_NEAR(p.x[0].x(), 0.001, 1e-9);
  EXPECT_NEAR(p.v[0].x(), 1.0, 1e-12);
}
