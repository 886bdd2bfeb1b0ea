// SPH pieces: the Tait equation of state and its inverse, and the discrete Morris viscous
// operator and continuity term summed over a lattice against analytic derivatives of simple
// velocity fields (u = (y^2, 0, 0): nu lap u = (2 nu, 0, 0); uniform and linear fields).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "wetsep/sph/kernels.hpp"
#include "wetsep/sph/physics.hpp"

using namespace wetsep;
using namespace wetsep::sph;

TEST(SphPhysics, TaitEquationOfState) {
  Tait eos;
  eos.rho0 = 1000.0;
  eos.c0 = 14.0;
  EXPECT_EQ(eos.pressure(1000.0), 0.0);
  for (double p : {-1e4, 0.0, 1e3, 5e4})
    EXPECT_NEAR(eos.pressure(eos.density(p)), p, 1e-8 * (1e4 + std::abs(p)));
  // dp/drho at rho0 is c0^2.
  const double e = 1e-4;
  EXPECT_NEAR((eos.pressure(1000.0 + e) - eos.pressure(1000.0 - e)) / (2 * e), 14.0 * 14.0, 1e-4);
  EXPECT_NEAR(eos.sound_speed(1000.0), 14.0, 1e-12);
  // A 1 % density change for a column of 0.1 m: c0 = 10 sqrt(2 g H) keeps rho within ~0.5 %.
  const double c0 = sound_speed_for(free_fall_velocity(9.81, 0.1));
  eos.c0 = c0;
  const double p_bottom = 1000.0 * 9.81 * 0.1;
  EXPECT_LT(eos.density(p_bottom) / 1000.0 - 1.0, 0.005);
  // gamma = 7 by products: std::pow's value to rounding; other exponents by std::pow.
  double worst = 0.0;
  for (double rho = 900.0; rho <= 1100.0; rho += 0.37) {
    const double r = rho / eos.rho0;
    worst = std::max(worst, std::abs(eos.ratio_pow(rho) / std::pow(r, 7.0) - 1.0));
    worst = std::max(worst, std::abs(eos.sound_speed(rho) / (eos.c0 * std::pow(r, 3.0)) - 1.0));
  }
  std::printf("[tait] gamma 7 by products: largest relative difference from std::pow %.1e\n",
              worst);
  EXPECT_LT(worst, 1e-14);
  Tait air = eos;
  air.gamma = 1.4;
  EXPECT_DOUBLE_EQ(air.ratio_pow(1100.0), std::pow(1.1, 1.4));
  EXPECT_DOUBLE_EQ(air.sound_speed(1100.0), air.c0 * std::pow(1.1, 0.2));
}

namespace {
// Sum of the Morris term over a cubic lattice of spacing dx around the origin, for a velocity
// field u(x): an estimate of nu lap u at the origin.
template <class Field>
Vec3 morris_laplacian(double dx, double h, double nu, Field u) {
  const KernelInfo& k = kernel("wendland_c2");
  const double rho = 1000.0, m = rho * dx * dx * dx;
  const int n = static_cast<int>(std::ceil(2 * h / dx)) + 1;
  Vec3 acc = Vec3::Zero();
  const Vec3 ua = u(Vec3::Zero());
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int l = -n; l <= n; ++l) {
        if (i == 0 && j == 0 && l == 0) continue;
        const Vec3 xb(i * dx, j * dx, l * dx);
        const Vec3 r_ab = -xb;  // r_a - r_b with a at the origin
        const Vec3 grad = r_ab * k.f(r_ab.norm(), h);
        acc += morris_viscous_term(m, nu, rho, rho, r_ab, grad, ua - u(xb), h);
      }
  return acc;
}
}  // namespace

TEST(SphPhysics, MorrisViscousOperatorApproximatesTheLaplacian) {
  const double nu = 1e-6, dx = 1e-4, h = 1.3 * dx;
  // Uniform and linear (Couette) fields have no viscous force.
  const Vec3 a0 = morris_laplacian(dx, h, nu, [](const Vec3&) { return Vec3(0.01, 0, 0); });
  const Vec3 a1 =
      morris_laplacian(dx, h, nu, [](const Vec3& x) { return Vec3(3.0 * x.y(), 0, 0); });
  EXPECT_LT(a0.norm(), 1e-15);
  EXPECT_LT(a1.norm(), 1e-12);
  // Parabolic (Poiseuille) profile u = (U y^2 / L^2, 0, 0): nu lap u = (2 nu U / L^2, 0, 0).
  // The lattice error depends on h/dx; print it for the usual choices: below 4 % at
  // h = 1.3 dx, below 1.5 % from 1.6 dx (the 0.01 h^2 regularisation alone biases ~1 %).
  const double U = 1e-3, L = 1e-3, exact = 2 * nu * U / (L * L);
  for (double hdx : {1.3, 1.6, 2.0}) {
    const Vec3 a2 = morris_laplacian(
        dx, hdx * dx, nu, [&](const Vec3& x) { return Vec3(U * x.y() * x.y() / (L * L), 0, 0); });
    const double err = std::abs(a2.x() - exact) / exact;
    std::printf("[morris] h = %.1f dx: nu lap u = %.6e, exact %.6e, rel err %.2e\n", hdx, a2.x(),
                exact, err);
    EXPECT_LT(err, hdx < 1.5 ? 0.04 : 0.015);
    EXPECT_LT(std::abs(a2.y()) + std::abs(a2.z()), 1e-9 * exact);
  }
}

TEST(SphPhysics, ContinuityTermGivesTheDivergence) {
  // d rho / dt = -rho div u: for u = (x, 0, 0) (div u = 1) the lattice sum tends to -rho.
  const KernelInfo& k = kernel("wendland_c2");
  const double dx = 1e-3, rho = 1000.0, m = rho * dx * dx * dx;
  for (double hdx : {1.3, 1.6, 2.0}) {
    const double h = hdx * dx;
    double drho = 0.0;
    for (int i = -5; i <= 5; ++i)
      for (int j = -5; j <= 5; ++j)
        for (int l = -5; l <= 5; ++l) {
          if (i == 0 && j == 0 && l == 0) continue;
          const Vec3 xb(i * dx, j * dx, l * dx);
          const Vec3 r_ab = -xb;
          const Vec3 u_ab = -Vec3(xb.x(), 0, 0);
          drho += continuity_term(m, u_ab, r_ab * k.f(r_ab.norm(), h));
        }
    const double err = std::abs(drho + rho) / rho;
    std::printf("[continuity] h = %.1f dx: d rho/dt = %.4f for -rho div u = %.1f, rel err %.2e\n",
                hdx, drho, -rho, err);
    EXPECT_LT(err, hdx < 1.5 ? 0.025 : 1e-3);
  }
}

// The pair loop's form of the Morris term (per-particle reciprocals, one division per pair) is
// the paper's eq. 2 term to rounding, for unequal densities and any pair geometry.
TEST(SphPhysics, PreparedMorrisTermEqualsTheReference) {
  const double h = 0.005, nu = 1e-6, m = 0.02;
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double rho_a = 990.0 + 0.17 * k, rho_b = 1010.0 - 0.11 * k;
    const Vec3 r(0.001 * std::cos(0.3 * k), 0.002 * std::sin(0.7 * k), 0.0015 * std::cos(1.1 * k));
    const Vec3 u(0.1 * std::sin(k), -0.2, 0.05 * k);
    const Vec3 grad = r * CubicSpline::f(r.norm(), h);
    const Vec3 ref = morris_viscous_term(m, nu, rho_a, rho_b, r, grad, u, h);
    const Vec3 got = morris_viscous_term_prepared(m, nu, 1.0 / rho_a, 1.0 / rho_b, r.dot(grad),
                                                  1.0 / (r.squaredNorm() + 0.01 * h * h), u);
    if (ref.norm() > 0.0) worst = std::max(worst, (got - ref).norm() / ref.norm());
  }
  std::printf("[morris] prepared form: largest relative difference %.1e\n", worst);
  EXPECT_LT(worst, 1e-14);
}
