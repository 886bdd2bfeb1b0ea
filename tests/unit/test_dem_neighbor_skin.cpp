// The DEM's neighbour lists are rebuilt when the particles have moved apart by the skin, not
// when they have moved together: a cloud in free fall keeps its lists, and a collision inside a
// cloud moving at speed is found as it is at rest (Galilean invariance).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/dem_driver.hpp"

using namespace wetsep;
using namespace wetsep::test;

namespace {

constexpr double kR = 0.002, kRho = 1000.0, kE = 1e7, kNu = 0.3;

// A 7 x 7 x 7 lattice (343 spheres, 1 mm gaps) moving with velocity u, and in its middle row
// two spheres approaching each other at 0.5 m/s relative to it (they meet after 2 ms and part
// before they reach their other neighbours). Returns the largest normal force between the two
// over 5 ms; `builds` gets the neighbour builds.
double run(const Vec3& u, long long& builds) {
  DemSetup s;
  s.materials = {material("p", kE, kNu, 0.5, 0.5)};
  s.domain = {Vec3::Constant(-1.0), Vec3::Constant(1.0)};
  auto sys = make_system(s);
  sys->set_max_diameter(2 * kR);
  const double pitch = 2 * kR + 0.001;
  int id = 0, a = -1, b = -1;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j)
      for (int k = 0; k < 7; ++k) {
        Vec3 v = u;
        if (j == 3 && k == 3 && i == 2) v.x() += 0.25, a = id;
        if (j == 3 && k == 3 && i == 3) v.x() -= 0.25, b = id;
        sys->particles().add(id++, 0, 0, kR, kRho, Vec3(i, j, k) * pitch - Vec3::Constant(0.3), v);
      }
  sys->sync_sizes();
  const double dt = 0.1 * rayleigh_time(kR, kRho, kE, kNu);
  sys->compute_forces(dt);
  double peak = 0.0;
  const auto& p = sys->particles();
  const int steps = static_cast<int>(0.005 / dt);
  for (int k = 0; k < steps; ++k) {
    sys->step(dt, (k + 1) * dt);
    // a and b keep their indices: the system is not renumbered here. Each feels the other only.
    if (p.contacts[a] > 0) {
      EXPECT_EQ(p.contacts[a], 1);
      EXPECT_NEAR(p.force[a].x(), -p.force[b].x(), 1e-12 * std::abs(p.force[a].x()));
      peak = std::max(peak, std::abs(p.force[a].x()));
    }
  }
  builds = sys->timings().neighbor_builds;
  return peak;
}

}  // namespace

TEST(DemNeighbourSkin, ACloudMovingTogetherKeepsItsListsAndItsCollision) {
  long long builds_rest = 0, builds_moving = 0;
  const double peak_rest = run(Vec3::Zero(), builds_rest);
  // 2 m/s: 10 mm in the run, twelve times the skin (0.8 mm).
  const double peak_moving = run(Vec3(2.0, -1.0, 1.0) * (2.0 / std::sqrt(6.0)), builds_moving);
  const double rel = std::abs(peak_moving - peak_rest) / peak_rest;
  std::printf(
      "[skin] peak pair force at rest %.6e N, in a cloud at 2 m/s %.6e N (rel. %.2e); "
      "neighbour builds %lld at rest, %lld moving\n",
      peak_rest, peak_moving, rel, builds_rest, builds_moving);
  EXPECT_GT(peak_rest, 0.0) << "the pair must collide";
  EXPECT_LT(rel, 1e-6) << "the collision must not depend on the cloud's velocity";
  // Only the colliding pair and its rebound move apart within the cloud: a handful of builds,
  // not one per 0.4 mm of travel (25 for 10 mm).
  EXPECT_LE(builds_moving, builds_rest + 2);
  EXPECT_LT(builds_moving, 10);
}
