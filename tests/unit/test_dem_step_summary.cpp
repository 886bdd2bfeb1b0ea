// The DEM step's summary of the particles (gathered in its last pass, read by the stability
// monitor and the removal test instead of two more passes) says what a pass of its own would:
// the same count of particles above the speed limit or not finite, the same bounding box, and
// nothing where the step could not gather it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "support/dem_driver.hpp"

using namespace wetsep;
using namespace wetsep::test;

namespace {

struct Spheres {
  std::unique_ptr<SolidSystem> sys;
  double dt = 0.0;
};

// 300 spheres (above the size from which the step runs its loops in parallel) in a loose
// lattice with random velocities of up to ~2 m/s, under gravity, in a closed box.
Spheres make_spheres() {
  const double r = 0.002, rho = 1000.0, E = 1e7, nu = 0.3;
  DemSetup s;
  s.materials = {material("p", E, nu, 0.5, 0.5), material("w", E, nu, 0.5, 0.5)};
  s.gravity = Vec3(0.0, 0.0, -9.81);
  s.domain = {Vec3::Constant(-0.001), Vec3::Constant(0.061)};
  Spheres sc;
  sc.sys = make_system(s);
  add_wall(*sc.sys, box_mesh(Vec3::Zero(), Vec3::Constant(0.06)), 1);
  sc.sys->set_max_diameter(2 * r);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int id = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 3; ++k)
        sc.sys->particles().add(id++, 0, 0, r, rho,
                                Vec3(0.004 + 0.0058 * i, 0.004 + 0.0058 * j, 0.004 + 0.0045 * k),
                                1.2 * Vec3(u(rng), u(rng), u(rng)));
  sc.sys->sync_sizes();
  sc.dt = 0.1 * SolidSystem::rayleigh_time(r, rho, E, nu);
  sc.sys->compute_forces(sc.dt);
  return sc;
}

// What a pass of its own finds: the monitor's test, and the bounding box.
struct Pass {
  int n_bad = 0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
};
Pass own_pass(const SolidParticles& p, double limit) {
  Pass out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double t = p.x[i].sum() + p.v[i].sum() + p.omega[i].sum();
    out.n_bad += !(p.v[i].norm() <= limit) || !std::isfinite(t);
    out.lo = out.lo.cwiseMin(p.x[i]);
    out.hi = out.hi.cwiseMax(p.x[i]);
  }
  return out;
}

}  // namespace

TEST(DemStepSummary, CountsAndBoundsAsAPassOfItsOwn) {
  Spheres sc = make_spheres();
  SolidSystem& sys = *sc.sys;
  EXPECT_FALSE(sys.take_step_summary().valid) << "no step yet";
  const double limit = 1.0;  // m/s: some of the spheres are faster
  sys.set_speed_limit(limit);
  double t = 0.0;
  int checked = 0, worst_mismatch = 0, most_bad = 0;
  for (int k = 0; k < 2000; ++k) {
    sys.step(sc.dt, t += sc.dt);
    if (k % 50 != 49) continue;
    const SolidSystem::StepSummary s = sys.take_step_summary();
    ASSERT_TRUE(s.valid) << "step " << k;
    const Pass own = own_pass(sys.particles(), limit);
    EXPECT_EQ(s.n, sys.particles().size());
    EXPECT_EQ(s.n_bad, own.n_bad) << "step " << k;
    EXPECT_EQ(s.lo, own.lo) << "step " << k;
    EXPECT_EQ(s.hi, own.hi) << "step " << k;
    worst_mismatch = std::max(worst_mismatch, std::abs(s.n_bad - own.n_bad));
    most_bad = std::max(most_bad, own.n_bad);
    EXPECT_FALSE(sys.take_step_summary().valid) << "handed over once";
    ++checked;
  }
  std::printf(
      "[step summary] %d steps compared, up to %d of %zu spheres above %.1f m/s, "
      "largest count difference %d\n",
      checked, most_bad, sys.particles().size(), limit, worst_mismatch);
  EXPECT_GT(most_bad, 0) << "the test must have particles above the limit";
}

TEST(DemStepSummary, ANonFiniteVelocityIsCounted) {
  Spheres sc = make_spheres();
  SolidSystem& sys = *sc.sys;
  sys.set_speed_limit(1e3);
  sys.step(sc.dt, sc.dt);
  EXPECT_EQ(sys.take_step_summary().n_bad, 0);
  sys.particles().omega[17].z() = std::numeric_limits<double>::quiet_NaN();
  sys.step(sc.dt, 2 * sc.dt);
  const SolidSystem::StepSummary s = sys.take_step_summary();
  ASSERT_TRUE(s.valid);
  EXPECT_GE(s.n_bad, 1);
}

TEST(DemStepSummary, NoneWhereTheStepCannotGatherIt) {
  Spheres sc = make_spheres();
  SolidSystem& sys = *sc.sys;
  sys.step(sc.dt, sc.dt);
  sys.compute_forces(sc.dt);  // forces without a kick
  EXPECT_FALSE(sys.take_step_summary().valid);
  // A rigid class is projected after the pass: its velocities are not the ones counted.
  sys.set_rigid_classes({1});
  sys.step(sc.dt, 2 * sc.dt);
  EXPECT_FALSE(sys.take_step_summary().valid);
}
