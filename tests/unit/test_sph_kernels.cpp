// SPH kernels: normalisation, compact support, gradient = derivative (finite differences),
// a gradient finite at r = 0 (so grad W is odd), and the fluid fraction an isolated solid leaves at
// its own centre against the table of ../shared/reference/NOTES.md (sec. 1.2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "wetsep/core/error.hpp"
#include "wetsep/models/kernels.hpp"

using namespace wetsep;
using namespace wetsep::sph;

TEST(SphKernels, EveryKernelIntegratesToOneWithCompactSupport) {
  const double h = 1.0;
  for (const auto& k : kernel_registry()) {
    // Midpoint sum over a lattice of spacing h/40 covering the support.
    const double dx = h / 40.0;
    const int n = static_cast<int>(std::ceil(k.support * h / dx));
    double sum = 0.0;
    for (int i = -n; i < n; ++i)
      for (int j = -n; j < n; ++j)
        for (int l = -n; l < n; ++l) {
          const double r = std::sqrt(std::pow((i + 0.5) * dx, 2) + std::pow((j + 0.5) * dx, 2) +
                                     std::pow((l + 0.5) * dx, 2));
          sum += k.w(r, h) * dx * dx * dx;
        }
    std::printf("[kernel %s] integral %.6f (error %.1e)\n", k.name, sum, std::abs(sum - 1.0));
    EXPECT_NEAR(sum, 1.0, 1e-4) << k.name;
    EXPECT_EQ(k.w(k.support * h, h), 0.0) << k.name;
    EXPECT_EQ(k.w(3.0 * h, h), 0.0) << k.name;
    EXPECT_EQ(k.f(k.support * h * 1.0001, h), 0.0) << k.name;
    for (double r = 0.0; r < k.support * h; r += 0.01 * h) EXPECT_GE(k.w(r, h), 0.0) << k.name;
  }
}

TEST(SphKernels, GradientIsTheDerivativeAndAntisymmetric) {
  const double h = 0.7;
  for (const auto& k : kernel_registry()) {
    double worst = 0.0;
    for (double r = 0.05 * h; r < 1.98 * h; r += 0.0371 * h) {
      const double e = 1e-6 * h;
      const double dwdr = (k.w(r + e, h) - k.w(r - e, h)) / (2 * e);
      const double err = std::abs(k.f(r, h) * r - dwdr) / (std::abs(dwdr) + 1e-12 / std::pow(h, 4));
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-5) << k.name << " at r/h = " << r / h;
      EXPECT_LE(k.f(r, h), 0.0) << k.name << ": W decreases with r";
    }
    // grad W(r_vec) = r_vec F(|r_vec|) is odd in r_vec when F is finite, also at r = 0.
    EXPECT_TRUE(std::isfinite(k.f(0.0, h))) << k.name;
    EXPECT_TRUE(std::isfinite(k.f(1e-300, h))) << k.name;
    std::printf("[kernel %s] gradient vs finite difference: max rel err %.1e\n", k.name, worst);
  }
}

TEST(SphKernels, SelfFluidFractionMatchesReferenceTable) {
  // eps_self = 1 - (pi d^3 / 6) W(0, h_c): NOTES.md sec. 1.2 (computed there, 3 digits).
  struct Row {
    double hd, wendland, cubic;
  } rows[] = {{1.0, 0.781, 0.833}, {1.2, 0.873, 0.904}, {1.5, 0.935, 0.951},
              {2.0, 0.973, 0.979}, {3.0, 0.992, 0.994}, {4.0, 0.997, 0.997}};
  const double d = 0.004;
  for (const auto& r : rows) {
    const double v = kPi * d * d * d / 6.0;
    const double ew = 1.0 - v * kernel("wendland_c2").w(0.0, r.hd * d);
    const double ec = 1.0 - v * kernel("cubic_spline").w(0.0, r.hd * d);
    EXPECT_NEAR(ew, r.wendland, 6e-4) << "h_c/d = " << r.hd;
    EXPECT_NEAR(ec, r.cubic, 6e-4) << "h_c/d = " << r.hd;
  }
}

TEST(SphKernels, UnknownNameListsTheKnownOnes) {
  try {
    kernel("gaussian");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("wendland_c2"), std::string::npos);
  }
}

// On a cubic lattice of spacing dx, the particles' kernel sum is a partition of unity,
// sum_b dx^3 W(x - x_b) ~ 1, and the gradient sum vanishes, sum_b dx^3 grad W ~ 0, at any point
// (lattice sites and points between them), for the smoothing ratios the fluid uses.
TEST(SphKernels, PartitionOfUnityOnALattice) {
  for (const auto& k : kernel_registry()) {
    for (double ratio : {1.3, 1.7, 2.0}) {
      const double dx = 1.0, h = ratio * dx;
      const int n = static_cast<int>(std::ceil(k.support * h)) + 1;
      double worst_sum = 0.0, worst_grad = 0.0;
      for (const Vec3& x :
           {Vec3(0, 0, 0), Vec3(0.5, 0, 0), Vec3(0.5, 0.5, 0.5), Vec3(0.25, 0.1, 0.4)}) {
        double sum = 0.0;
        Vec3 grad = Vec3::Zero();
        for (int i = -n; i <= n; ++i)
          for (int j = -n; j <= n; ++j)
            for (int l = -n; l <= n; ++l) {
              const Vec3 r = x - Vec3(i, j, l) * dx;
              sum += k.w(r.norm(), h);
              grad += k.f(r.norm(), h) * r;
            }
        worst_sum = std::max(worst_sum, std::abs(sum - 1.0));
        worst_grad = std::max(worst_grad, grad.norm() * h);
      }
      std::printf(
          "[kernel %s, h = %.1f dx] lattice sum |sum W dx^3 - 1| <= %.1e, |h sum grad W "
          "dx^3| <= %.1e\n",
          k.name, ratio, worst_sum, worst_grad);
      EXPECT_LT(worst_sum, ratio < 1.5 ? 0.02 : 0.005) << k.name << " h/dx " << ratio;
      EXPECT_LT(worst_grad, ratio < 1.5 ? 0.05 : 0.01) << k.name << " h/dx " << ratio;
    }
  }
}

// The pair loops evaluate f and w through K::Gradient and K::Value (constants of h computed once,
// r / h as a product): the same functions to rounding, zero outside the support, for small and
// large h.
template <class K>
double largest_gradient_difference(double h) {
  const typename K::Gradient g(h);
  const typename K::Value v(h);
  double worst = 0.0;
  const double scale_f = std::abs(K::f(0.0, h)), scale_w = K::w(0.0, h);
  for (int i = 0; i <= 2200; ++i) {
    const double r = i * 1e-3 * h;
    worst = std::max(worst, std::abs(g(r) - K::f(r, h)) / scale_f);
    worst = std::max(worst, std::abs(v(r) - K::w(r, h)) / scale_w);
  }
  return worst;
}

TEST(SphKernels, PairLoopGradientMatchesTheKernel) {
  for (double h : {0.0017 * 1.3, 0.0028575 * 1.7, 0.7, 3.0}) {
    const double wendland = largest_gradient_difference<WendlandC2>(h);
    const double cubic = largest_gradient_difference<CubicSpline>(h);
    std::printf(
        "[gradient] h = %g: largest difference %.1e (Wendland C2), %.1e (cubic spline) of "
        "|f(0)|\n",
        h, wendland, cubic);
    EXPECT_LT(wendland, 1e-13);
    EXPECT_LT(cubic, 1e-13);
    EXPECT_EQ(WendlandC2::Gradient(h)(2.0 * h), 0.0);
    EXPECT_EQ(CubicSpline::Gradient(h)(2.0 * h * 1.0001), 0.0);
    EXPECT_EQ(WendlandC2::Value(h)(2.0 * h), 0.0);
    EXPECT_EQ(CubicSpline::Value(h)(2.0 * h), 0.0);
  }
}

// The vectorised pair loops take K::Gradient::lane(), the branch-free form: the same bits as the
// scalar operator() at every distance, inside the support (both rings of the cubic spline, and
// r = 0), on its edge and beyond it.
template <class K>
int lane_mismatches(double h) {
  const typename K::Gradient g(h);
  int bad = 0;
  auto check = [&](double r) { bad += g.lane(r) != g(r); };
  for (int i = 0; i <= 3000; ++i) check(i * 1e-3 * h);
  for (double r : {h, 2.0 * h, std::nextafter(2.0 * h, 0.0), std::nextafter(h, 0.0)}) check(r);
  return bad;
}

TEST(SphKernels, BranchFreeGradientIsTheScalarOne) {
  for (double h : {0.0017 * 1.3, 0.0028575 * 1.7, 0.7, 3.0}) {
    EXPECT_EQ(lane_mismatches<WendlandC2>(h), 0) << "h = " << h;
    EXPECT_EQ(lane_mismatches<CubicSpline>(h), 0) << "h = " << h;
  }
}
