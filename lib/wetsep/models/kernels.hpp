// SPH smoothing kernels (3-D), as pure functions of the distance, and their registry.
// Every kernel has compact support 2h, integrates to one and has an antisymmetric gradient
// (tests/unit/test_sph_kernels.cpp). The gradient is returned as F(r) = (1/r) dW/dr, so that
// grad W(r_vec) = r_vec F(|r_vec|) needs no division by r in the pair loop.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "wetsep/core/registry.hpp"
#include "wetsep/core/types.hpp"

namespace wetsep::sph {

// Wendland (1995) C2, in the normalisation of Dehnen & Aly (2012) for support 2h:
//   W(q) = 21/(16 pi h^3) (1 - q/2)^4 (2q + 1),  q = r/h in [0, 2].
// The default kernel: no pairing instability, smooth second derivative.
struct WendlandC2 {
  static constexpr const char* name = "wendland_c2";
  static constexpr const char* description = "Wendland (1995) C2, support 2h (default)";
  static constexpr double support = 2.0;  // in units of h
  static double w(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double a = 1.0 - 0.5 * q;
    const double a2 = a * a;
    return 21.0 / (16.0 * kPi * h * h * h) * a2 * a2 * (2.0 * q + 1.0);
  }
  // (1/r) dW/dr = 21/(16 pi h^3) * (-5/h^2) (1 - q/2)^3, regular at r = 0.
  static double f(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double a = 1.0 - 0.5 * q;
    return -105.0 / (16.0 * kPi * h * h * h * h * h) * a * a * a;
  }
  // w(r, h) for one h, its constants computed once (the pair loops' form: no division).
  struct Value {
    double inv_h, c;
    explicit Value(double h) : inv_h(1.0 / h), c(21.0 / (16.0 * kPi * h * h * h)) {}
    double operator()(double r) const {
      const double q = r * inv_h;
      if (q >= 2.0) return 0.0;
      const double a = 1.0 - 0.5 * q;
      const double a2 = a * a;
      return c * a2 * a2 * (2.0 * q + 1.0);
    }
    // The same without branches, for vectorised lanes: equal to operator() for every r >= 0
    // (beyond the support a is clamped at zero).
    double lane(double r) const {
      const double q = r * inv_h;
      const double a = std::max(1.0 - 0.5 * q, 0.0);
      const double a2 = a * a;
      return c * a2 * a2 * (2.0 * q + 1.0);
    }
  };
  // f(r, h) for one h, its constants computed once (the pair loops' form: no division).
  struct Gradient {
    double inv_h, c;
    explicit Gradient(double h) : inv_h(1.0 / h), c(-105.0 / (16.0 * kPi * h * h * h * h * h)) {}
    double operator()(double r) const {
      const double q = r * inv_h;
      if (q >= 2.0) return 0.0;
      const double a = 1.0 - 0.5 * q;
      return c * a * a * a;
    }
    // The same without branches, for the pair loops' vectorised lanes: equal to operator()
    // for every r >= 0 (beyond the support a is clamped at zero).
    double lane(double r) const {
      const double a = std::max(1.0 - 0.5 * (r * inv_h), 0.0);
      return c * a * a * a;
    }
  };
};

// Cubic B-spline (Monaghan & Lattanzio 1985), support 2h:
//   W = 1/(pi h^3) * { 1 - 3/2 q^2 + 3/4 q^3 (q < 1);  1/4 (2 - q)^3 (1 <= q < 2) }.
struct CubicSpline {
  static constexpr const char* name = "cubic_spline";
  static constexpr const char* description =
      "cubic B-spline (Monaghan & Lattanzio 1985), support 2h";
  static constexpr double support = 2.0;
  static double w(double r, double h) {
    const double q = r / h;
    const double s = 1.0 / (kPi * h * h * h);
    if (q < 1.0) return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2.0) {
      const double b = 2.0 - q;
      return s * 0.25 * b * b * b;
    }
    return 0.0;
  }
  static double f(double r, double h) {
    const double q = r / h;
    const double s = 1.0 / (kPi * h * h * h * h * h);  // (1/r) d/dr = (1/(q h^2)) d/dq
    if (q < 1.0) return s * (-3.0 + 2.25 * q);
    if (q < 2.0) {
      const double b = 2.0 - q;
      return q > 0.0 ? s * (-0.75 * b * b / q) : 0.0;
    }
    return 0.0;
  }
  // w(r, h) for one h, its constants computed once (the pair loops' form: no division).
  struct Value {
    double inv_h, s;
    explicit Value(double h) : inv_h(1.0 / h), s(1.0 / (kPi * h * h * h)) {}
    double operator()(double r) const {
      const double q = r * inv_h;
      if (q < 1.0) return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
      if (q < 2.0) {
        const double b = 2.0 - q;
        return s * 0.25 * b * b * b;
      }
      return 0.0;
    }
    // The same without branches, for vectorised lanes: equal to operator() for every r >= 0
    // (both rings computed, b clamped at zero beyond the support).
    double lane(double r) const {
      const double q = r * inv_h;
      const double b = std::max(2.0 - q, 0.0);
      const double outer = s * 0.25 * b * b * b;
      const double inner = s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
      return q < 1.0 ? inner : outer;
    }
  };
  // f(r, h) for one h, its constants computed once (the pair loops' form: one division, in the
  // outer ring only).
  struct Gradient {
    double inv_h, s;
    explicit Gradient(double h) : inv_h(1.0 / h), s(1.0 / (kPi * h * h * h * h * h)) {}
    double operator()(double r) const {
      const double q = r * inv_h;
      if (q < 1.0) return s * (-3.0 + 2.25 * q);
      if (q < 2.0) {
        const double b = 2.0 - q;
        return s * (-0.75 * b * b / q);
      }
      return 0.0;
    }
    // The same without branches, for the pair loops' vectorised lanes: equal to operator()
    // for every r >= 0 (both rings computed, the outer one's division kept finite inside the
    // inner one, and b clamped at zero beyond the support).
    double lane(double r) const {
      const double q = r * inv_h;
      const double b = std::max(2.0 - q, 0.0);
      const double outer = s * (-0.75 * b * b / std::max(q, 1.0));
      const double inner = s * (-3.0 + 2.25 * q);
      return q < 1.0 ? inner : outer;
    }
  };
};

// The registry: the kernels, each a struct above (name, description, support, w, f and the pair
// loops' Gradient). kernel_registry() and the fluid's dispatch to its pair loop are generated
// from this list.
using Kernels = Pieces<WendlandC2, CubicSpline>;

struct KernelInfo {
  const char* name;
  const char* description;
  double (*w)(double r, double h);
  double (*f)(double r, double h);
  double support;  // in units of h
};
const std::vector<KernelInfo>& kernel_registry();
const KernelInfo& kernel(const std::string& name);  // throws wetsep::Error listing the names

}  // namespace wetsep::sph
