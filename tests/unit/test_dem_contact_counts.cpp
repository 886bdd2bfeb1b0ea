// Every particle's contact count (the `contacts` point array) is the number of spheres and wall
// faces it touches, after every step: also for the contacts that go on across a neighbour
// build, a renumbering by cell, and on one thread or two (where the partner of a pair that
// crosses between the threads' ranges counts it on its own).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "support/dem_driver.hpp"

using namespace wetsep;
using namespace wetsep::test;

namespace {

constexpr double kR = 0.002, kRho = 1000.0, kE = 1e7, kNu = 0.3, kBox = 0.03;

// 396 spheres (6 x 6 x 11) in a loose lattice with random velocities of up to ~2 m/s, under
// gravity, in a closed 30 mm box: they collide with each other and the walls at once, and many
// contacts last longer than the ~20 steps between two neighbour builds.
std::unique_ptr<SolidSystem> make_spheres(double& dt) {
  DemSetup s;
  s.materials = {material("p", kE, kNu, 0.5, 0.5), material("w", kE, kNu, 0.5, 0.5)};
  s.gravity = Vec3(0.0, 0.0, -9.81);
  s.domain = {Vec3::Constant(-0.001), Vec3::Constant(kBox + 0.001)};
  auto sys = make_system(s);
  add_wall(*sys, box_mesh(Vec3::Zero(), Vec3::Constant(kBox)), 1);
  sys->set_max_diameter(2 * kR);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int id = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 11; ++k)
        sys->particles().add(id++, 0, 0, kR, kRho,
                             Vec3(0.0025 + 0.0049 * i, 0.0025 + 0.0049 * j, 0.0025 + 0.0026 * k),
                             1.2 * Vec3(u(rng), u(rng), u(rng)));
  sys->sync_sizes();
  dt = 0.1 * rayleigh_time(kR, kRho, kE, kNu);
  sys->compute_forces(dt);
  return sys;
}

// The spheres and faces of the box each sphere touches, counted from the positions.
std::vector<int> touching(const SolidParticles& p) {
  const int n = static_cast<int>(p.size());
  std::vector<int> c(n, 0);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double rs = p.radius[i] + p.radius[j];
      if ((p.x[i] - p.x[j]).squaredNorm() < rs * rs) ++c[i], ++c[j];
    }
    for (int d = 0; d < 3; ++d)
      c[i] += (p.x[i][d] < p.radius[i]) + (kBox - p.x[i][d] < p.radius[i]);
  }
  return c;
}

}  // namespace

TEST(DemContactCounts, AreTheTouchingSpheresAndFacesAcrossBuildsAndThreads) {
  for (int threads : {1, 2}) {
    double dt = 0.0;
    auto sys = make_spheres(dt);
    sys->set_threads(threads);
    const SolidParticles& p = sys->particles();
    long long wrong = 0, counted = 0, builds_before = sys->timings().neighbor_builds;
    int steps = 0;
    for (; steps < 1500; ++steps) {
      if (steps % 500 == 250) sys->sort_by_cell();  // (as the driver does)
      sys->step(dt, (steps + 1) * dt);
      const std::vector<int> expected = touching(p);
      for (std::size_t i = 0; i < p.size(); ++i) {
        wrong += p.contacts[i] != expected[i];
        counted += expected[i];
      }
    }
    const long long builds = sys->timings().neighbor_builds - builds_before;
    std::printf(
        "[contact counts] %d thread(s): %d steps, %lld neighbour builds, %lld contacts counted, "
        "%lld counts wrong\n",
        threads, steps, builds, counted, wrong);
    EXPECT_GT(builds, 10) << "contacts must go on across builds";
    EXPECT_GT(counted, 100000) << "the spheres must touch";
    EXPECT_EQ(wrong, 0);
  }
}
