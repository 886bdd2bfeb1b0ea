// SPH pieces: the Tait equation of state and its inverse, and the discrete Morris viscous
// operator and continuity term summed over a lattice against analytic derivatives of simple
// velocity fields (u = (y^2, 0, 0): nu lap u = (2 nu, 0, 0); uniform and linear fields).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <type_traits>

#include "wetsep/models/kernels.hpp"
#include "wetsep/sph/pair_terms.hpp"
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
// The pair terms (pair_terms.hpp, the form the fluid's pair loop runs) of a particle at the
// origin with the neighbours of a cubic lattice of spacing dx within the Wendland support, all
// of density rho, for a velocity field u(x): d rho / dt is -rho div u and the viscous part
// nu lap u, as lattice sums. No pressure, no artificial viscosity, no diffusion.
template <class Field>
PairSums lattice_pair_sums(double dx, double h, double nu, Field u) {
  const double rho = 1000.0, m = rho * dx * dx * dx;
  const int n = static_cast<int>(std::ceil(2 * h / dx)) + 1;
  const Vec3 ua = u(Vec3::Zero());
  PairConstants c{};
  c.rhoa = rho;
  c.inv_rhoa = 1.0 / rho;
  c.rho_true_a = rho;
  c.epsa = 1.0;
  c.eta2 = 0.01 * h * h;
  c.nu = nu;
  c.rho0 = rho;
  c.inv_gamma = 1.0 / 7.0;
  c.g_hydro = Vec3::Zero();
  const WendlandC2::Gradient grad(h);
  PairSums sums;
  FluidLanes lanes;
  int q = 0;
  auto flush = [&] {
    pair_terms<false, false, NoDiffusion>(lanes, q, grad, c, sums);
    q = 0;
  };
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int l = -n; l <= n; ++l) {
        if (i == 0 && j == 0 && l == 0) continue;
        const Vec3 xb(i * dx, j * dx, l * dx);
        const Vec3 r_ab = -xb;  // r_a - r_b with a at the origin
        if (!(r_ab.norm() < 2.0 * h)) continue;
        const Vec3 u_ab = ua - u(xb);
        lanes.j[q] = q;
        lanes.rx[q] = r_ab.x(), lanes.ry[q] = r_ab.y(), lanes.rz[q] = r_ab.z();
        lanes.r2[q] = r_ab.squaredNorm();
        lanes.ux[q] = u_ab.x(), lanes.uy[q] = u_ab.y(), lanes.uz[q] = u_ab.z();
        lanes.m[q] = m;
        lanes.rho[q] = rho;
        lanes.inv_rho[q] = 1.0 / rho;
        lanes.pterm[q] = 0.0;
        lanes.rho_true[q] = rho;
        if (++q == kFluidLanes) flush();
      }
  flush();
  return sums;
}
Vec3 morris_laplacian(double dx, double h, double nu, const std::function<Vec3(const Vec3&)>& u) {
  const PairSums s = lattice_pair_sums(dx, h, nu, u);
  return Vec3(s.ax, s.ay, s.az);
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
  const double dx = 1e-3, rho = 1000.0;
  for (double hdx : {1.3, 1.6, 2.0}) {
    const double h = hdx * dx;
    const double drho =
        lattice_pair_sums(dx, h, 1e-6, [](const Vec3& x) { return Vec3(x.x(), 0, 0); }).drho;
    const double err = std::abs(drho + rho) / rho;
    std::printf("[continuity] h = %.1f dx: d rho/dt = %.4f for -rho div u = %.1f, rel err %.2e\n",
                hdx, drho, -rho, err);
    EXPECT_LT(err, hdx < 1.5 ? 0.025 : 1e-3);
  }
}

// The profile of the pair loop by term (`wetsep bench --passes`) times the loop with terms left
// out (terms::kLevels): each level must compute exactly the terms it names, so that the time a
// level adds is that term's. A batch of random neighbours (density, pressure, velocity,
// approaching and receding) against the loop with every term: the neighbour walk alone gives no
// force, continuity alone the whole loop's density rate without diffusion, pressure the whole
// loop's pressure acceleration, Morris the viscous acceleration of the loop without artificial
// viscosity, and the last level is the step's loop itself, bit for bit.
TEST(SphPhysics, ThePairLoopsLevelsByTermComputeTheTermsTheyName) {
  const double dx = 0.004, h = 1.3 * dx;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  FluidLanes lanes;
  int n = 0;
  while (n < 48) {
    const Vec3 r(2 * h * (2 * u01(rng) - 1), 2 * h * (2 * u01(rng) - 1),
                 2 * h * (2 * u01(rng) - 1));
    if (!(r.norm() < 2 * h) || r.norm() < 0.2 * dx) continue;
    const double rho = 1000.0 * (1.0 + 0.01 * (2 * u01(rng) - 1)), p = 200.0 * u01(rng);
    lanes.j[n] = n;
    lanes.rx[n] = r.x(), lanes.ry[n] = r.y(), lanes.rz[n] = r.z();
    lanes.r2[n] = r.squaredNorm();
    lanes.ux[n] = 0.1 * (2 * u01(rng) - 1), lanes.uy[n] = 0.1 * (2 * u01(rng) - 1);
    lanes.uz[n] = 0.1 * (2 * u01(rng) - 1);
    lanes.m[n] = 1000.0 * dx * dx * dx;
    lanes.rho[n] = rho;
    lanes.inv_rho[n] = 1.0 / rho;
    lanes.pterm[n] = p / (rho * rho);
    lanes.rho_true[n] = rho;
    ++n;
  }
  PairConstants c{};
  c.rhoa = 1001.0, c.inv_rhoa = 1.0 / 1001.0, c.pa = 150.0, c.pa_term = 150.0 / (1001.0 * 1001.0);
  c.rho_true_a = 1001.0, c.epsa = 1.0, c.eta2 = 0.01 * h * h, c.nu = 1e-6;
  c.alpha_c = 0.1 * 20.0 * h, c.diff_coef = 2.0 * 0.1 * h * 20.0, c.rho0 = 1000.0;
  c.inv_b = 7.0 / (1000.0 * 20.0 * 20.0), c.inv_gamma = 1.0 / 7.0, c.g_hydro = Vec3(0, 0, -9.81);
  const WendlandC2::Gradient grad(h);
  const auto sums = [&](auto level, const PairConstants& k) {
    constexpr unsigned kTerms = decltype(level)::value;
    PairSums s;
    FluidLanes l = lanes;
    if constexpr ((kTerms & terms::kDiffusion) != 0u)
      pair_terms<false, false, Fourtakas, kTerms>(l, n, grad, k, s);
    else
      pair_terms<false, false, NoDiffusion, kTerms>(l, n, grad, k, s);
    return s;
  };
  using L0 = std::integral_constant<unsigned, terms::kLevels[0]>;
  using L1 = std::integral_constant<unsigned, terms::kLevels[1]>;
  using L2 = std::integral_constant<unsigned, terms::kLevels[2]>;
  using L3 = std::integral_constant<unsigned, terms::kLevels[3]>;
  using L4 = std::integral_constant<unsigned, terms::kLevels[4]>;
  using L5 = std::integral_constant<unsigned, terms::kLevels[5]>;
  PairConstants no_av = c;
  no_av.alpha_c = 0.0;
  const PairSums s0 = sums(L0{}, c), s1 = sums(L1{}, c), s2 = sums(L2{}, c);
  const PairSums s3 = sums(L3{}, c), s4 = sums(L4{}, c), s5 = sums(L5{}, c);
  const PairSums morris_only = sums(L4{}, no_av);
  PairSums step;  // the step's call: every term by default
  {
    FluidLanes l = lanes;
    pair_terms<false, false, Fourtakas>(l, n, grad, c, step);
  }
  // The walk alone and continuity alone: no force.
  for (const PairSums& s : {s0, s1})
    for (double v : {s.ax, s.ay, s.az, s.px, s.py, s.pz}) EXPECT_EQ(v, 0.0);
  EXPECT_NE(s1.drho, 0.0);
  EXPECT_DOUBLE_EQ(s1.drho, s4.drho);  // the density rate without diffusion
  EXPECT_NE(s4.drho, s5.drho);         // diffusion adds to it
  for (double v : {s2.ax, s2.ay, s2.az}) EXPECT_EQ(v, 0.0);
  EXPECT_NE(s2.pz, 0.0);
  EXPECT_DOUBLE_EQ(s2.px, s5.px);
  EXPECT_DOUBLE_EQ(s2.py, s5.py);
  EXPECT_DOUBLE_EQ(s2.pz, s5.pz);
  EXPECT_NE(s3.ax, 0.0);
  EXPECT_DOUBLE_EQ(s3.ax, morris_only.ax);
  EXPECT_DOUBLE_EQ(s3.ay, morris_only.ay);
  EXPECT_DOUBLE_EQ(s3.az, morris_only.az);
  EXPECT_NE(s4.ax, s3.ax);  // some pairs approach: the artificial viscosity acts
  EXPECT_DOUBLE_EQ(s4.ax, s5.ax);
  // The last level is the step's loop, bit for bit.
  EXPECT_EQ(s5.drho, step.drho);
  EXPECT_EQ(s5.ax, step.ax);
  EXPECT_EQ(s5.pz, step.pz);
  std::printf(
      "[pair terms by level] drho: continuity %.6e, with diffusion %.6e; pressure z %.6e; "
      "Morris x %.6e, with artificial viscosity %.6e\n",
      s1.drho, s5.drho, s2.pz, s3.ax, s4.ax);
}

// The artificial viscosity against wall particles (fluid.wall_artificial_viscosity). A fluid
// particle a above a floor of wall particles (three layers, spacing dx) slides along it at U:
// u_a - v_wall = (U, 0, 0), against the no-slip ghost (2U, 0, 0). `none` leaves only the Morris
// term (the loop with alpha 0, bit for bit); `no_slip` brakes the slide, `free_slip` less (it
// sees U, not 2U: the pairs ahead of a still approach along r_ab); the Morris term is the same in
// all three. Moving straight down onto the floor (ghost and wall velocity alike), free slip and
// no-slip are the same.
TEST(SphPhysics, TheArtificialViscosityAgainstWallsActsAsItsSettingSays) {
  const double dx = 0.004, h = 1.7 * dx, U = 0.5;
  const auto run = [&](const Vec3& u_wall, const Vec3& u_ghost, double alpha_wall, double g,
                       double w) {
    FluidLanes L;
    int n = 0;
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j)
        for (int k = 0; k < 3; ++k) {
          const Vec3 r(-i * dx, -j * dx, 0.5 * dx + (k + 0.5) * dx);  // r_a - r_w
          if (!(r.norm() < 2 * h) || n == kFluidLanes) continue;
          L.j[n] = n;
          L.rx[n] = r.x(), L.ry[n] = r.y(), L.rz[n] = r.z(), L.r2[n] = r.squaredNorm();
          L.wx[n] = u_wall.x(), L.wy[n] = u_wall.y(), L.wz[n] = u_wall.z();
          L.ux[n] = u_ghost.x(), L.uy[n] = u_ghost.y(), L.uz[n] = u_ghost.z();
          L.m[n] = 1000.0 * dx * dx * dx, L.rho[n] = 1000.0, L.inv_rho[n] = 1e-3;
          L.pterm[n] = 0.0, L.rho_true[n] = dx * dx * dx;
          ++n;
        }
    PairConstants c{};
    c.rhoa = 1000.0, c.inv_rhoa = 1e-3, c.rho_true_a = 1000.0, c.epsa = 1.0;
    c.eta2 = 0.01 * h * h, c.nu = 1e-6, c.alpha_c = 0.1 * 20.0 * h;
    c.rho0 = 1000.0, c.inv_b = 7.0 / (1000.0 * 400.0), c.inv_gamma = 1.0 / 7.0;
    c.alpha_wall = alpha_wall * c.alpha_c, c.av_ghost = g, c.av_wall = w;
    PairSums s;
    pair_terms<true, false, NoDiffusion>(L, n, WendlandC2::Gradient(h), c, s);
    return s;
  };
  const Vec3 slide(U, 0, 0), ghost(2 * U, 0, 0);
  const PairSums none = run(slide, ghost, 0.0, 1.0, 0.0);
  const PairSums no_slip = run(slide, ghost, 1.0, 1.0, 0.0);
  const PairSums free_slip = run(slide, ghost, 1.0, 0.0, 1.0);
  const PairSums morris = run(slide, ghost, 0.0, 0.0, 1.0);  // alpha 0 altogether
  EXPECT_EQ(none.ax, morris.ax);
  EXPECT_EQ(none.az, morris.az);
  EXPECT_LT(no_slip.ax, free_slip.ax);  // braking: the acceleration along -x
  EXPECT_LT(free_slip.ax, none.ax);
  EXPECT_LT(none.ax, 0.0);  // (Morris alone brakes a little)
  std::printf("[walls] sliding at %.1f m/s: ax Morris %.4e, free slip %.4e, no-slip %.4e m/s^2\n",
              U, none.ax, free_slip.ax, no_slip.ax);
  const Vec3 down(0, 0, -U);
  const PairSums ns_down = run(down, down, 1.0, 1.0, 0.0);
  const PairSums fs_down = run(down, down, 1.0, 0.0, 1.0);
  EXPECT_EQ(ns_down.az, fs_down.az);
  EXPECT_GT(ns_down.az, run(down, down, 0.0, 1.0, 0.0).az);  // it resists the approach
}
