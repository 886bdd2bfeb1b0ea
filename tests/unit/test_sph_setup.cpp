// Fluid set-up and time-step criteria.
#include <gtest/gtest.h>

#include <cmath>

#include "wetsep/sph/fill.hpp"
#include "wetsep/sph/time_step.hpp"

using namespace wetsep;
using namespace wetsep::sph;

TEST(SphSetup, FillIsALatticeBelowTheLevelWithHydrostaticDensity) {
  Tait eos;
  eos.c0 = 14.0;
  const Box box{Vec3(0, 0, 0), Vec3(0.1, 0.04, 0.15)};
  const double dx = 0.005, level = 0.1, g = 9.81;
  const FluidFill f = fill_box(box, level, dx, eos, g);
  ASSERT_EQ(f.x.size(), 20u * 8u * 20u);
  for (std::size_t a = 0; a < f.x.size(); ++a) {
    EXPECT_TRUE(box.contains(f.x[a]));
    EXPECT_LT(f.x[a].z(), level);
    // The Tait pressure of the density is the hydrostatic pressure at that depth.
    EXPECT_NEAR(eos.pressure(f.density[a]), 1000.0 * g * (level - f.x[a].z()), 1e-6);
    EXPECT_NEAR(f.mass[a], f.density[a] * dx * dx * dx, 1e-15);
  }
  // Total mass: the water's mass within the rounding of the density.
  double m = 0.0;
  for (double v : f.mass) m += v;
  EXPECT_NEAR(m, 1000.0 * 0.1 * 0.04 * 0.1, 0.01 * 0.4);
  EXPECT_TRUE(fill_box(box, -1.0, dx, eos, g).x.empty());
}

TEST(SphSetup, TimeStepCriteriaAndTheBindingOne) {
  // Water, h = 1.3 mm, c = 14 m/s: the CFL criterion binds.
  TimeStepLimits t = sph_time_step(1.3e-3, 14.0, 1.4, 1e-6, 9.81);
  EXPECT_NEAR(t.cfl, 0.25 * 1.3e-3 / 15.4, 1e-15);
  EXPECT_EQ(t.binding, TimeStepLimits::Binding::cfl);
  EXPECT_EQ(t.dt, t.cfl);
  // Morris' channel (L = 1 mm, nu = 1e-6, tiny velocities, h = 1.3e-5): viscous binds.
  t = sph_time_step(1.3e-5, 2.5e-4, 2.5e-5, 1e-6, 2e-4);
  EXPECT_EQ(t.binding, TimeStepLimits::Binding::viscous);
  EXPECT_NEAR(t.dt, 0.125 * 1.3e-5 * 1.3e-5 / 1e-6, 1e-18);
  // A huge acceleration: the force criterion binds.
  t = sph_time_step(1e-3, 10.0, 0.0, 0.0, 1e8);
  EXPECT_EQ(t.binding, TimeStepLimits::Binding::force);
  EXPECT_STREQ(binding_name(t.binding), "force");
}
