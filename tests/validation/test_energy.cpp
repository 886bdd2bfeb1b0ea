// Elastic (e = 1), frictionless spheres in a closed mesh box conserve energy: total energy
// (kinetic + elastic, no gravity) drifts by less than 1e-4 relative over 1e5 steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "support/dem_driver.hpp"

using namespace wetsep;
using namespace wetsep::test;

TEST(Energy, ElasticFrictionlessSpheresInClosedMeshBoxConserveEnergy) {
  const double r = 0.002, rho = 1000.0, E = 1e7, nu = 0.3;
  DemSetup s;
  s.model.tangential = "none";
  s.materials = {material("p", E, nu, 1.0), material("w", E, nu, 1.0)};
  s.domain = {Vec3::Constant(-0.001), Vec3::Constant(0.031)};
  auto sys = make_system(s);
  add_wall(*sys, box_mesh(Vec3::Zero(), Vec3::Constant(0.03)), 1);
  sys->set_max_diameter(2 * r);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // 125 spheres on a lattice with random velocities of ~0.5 m/s.
  int id = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k)
        sys->particles().add(id++, 0, 0, r, rho,
                             Vec3(0.003 + 0.006 * i, 0.003 + 0.006 * j, 0.003 + 0.006 * k),
                             0.5 * Vec3(u(rng), u(rng), u(rng)));
  sys->sync_sizes();
  const double dt = 0.05 * rayleigh_time(r, rho, E, nu);
  sys->compute_forces(dt);
  auto energy = [&] { return sys->kinetic_energy() + sys->elastic_energy(); };
  const double e0 = energy();
  double t = 0.0, worst = 0.0;
  long long contacts = 0;
  const int steps = 100000;
  for (int k = 0; k < steps; ++k) {
    sys->step(dt, t += dt);
    if (k % 1000 == 999) {
      worst = std::max(worst, std::abs(energy() - e0) / e0);
      for (int c : sys->particles().contacts) contacts += c;
    }
  }
  const double drift = std::abs(energy() - e0) / e0;
  std::printf(
      "[energy] %d steps (dt = %.3e s), %zu spheres, sampled contacts %lld: final drift "
      "%.3e, max sampled %.3e\n",
      steps, dt, sys->particles().size(), contacts, drift, worst);
  EXPECT_GT(contacts, 100) << "the test must exercise contacts";
  EXPECT_LT(drift, 1e-4);
  EXPECT_LT(worst, 1e-4);
  EXPECT_EQ(sys->particles().size(), 125u);
}
