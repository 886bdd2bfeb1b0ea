#include "wetsep/models/damping.hpp"

#include <cmath>

#include "wetsep/core/error.hpp"
#include "wetsep/core/types.hpp"

namespace wetsep {

double restitution_for_damping(double alpha, NormalExponents law, bool clip) {
  const double p = law.p;
  const double q = law.q;
  // Force before clipping; with `clip` the applied force is max(0, raw).
  auto raw = [&](double x, double v) {
    const double xx = std::max(x, 0.0);
    return std::pow(xx, p) + alpha * std::pow(xx, q) * v;
  };
  auto accel = [&](double x, double v) {
    const double f = raw(x, v);
    return clip && f < 0.0 ? 0.0 : -f;
  };
  // Elastic contact time is ~3.2 (Hertz) or pi (linear) in these units.
  const double h = 2.0e-4;
  double x = 0.0, v = 1.0;
  for (int step = 0; step < 10000000; ++step) {
    // RK4 for (x' = v, v' = accel(x, v))
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
    const double xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double vn = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (vn < 0.0) {
      // Unloading. The contact ends when x returns to 0 or, clipped, when the force reaches zero
      // (after that the velocity no longer changes). Interpolate linearly inside the step.
      double s = 2.0;
      if (xn <= 0.0) s = x / (x - xn);
      if (clip) {
        const double f0 = raw(x, v), f1 = raw(xn, vn);
        if (f1 <= 0.0) s = std::min(s, f0 > 0.0 ? f0 / (f0 - f1) : 0.0);
      }
      if (s <= 1.0) return -(v + s * (vn - v));
    }
    x = xn;
    v = vn;
  }
  return 0.0;  // overdamped: never leaves
}

double normal_damping_for_restitution(double e, NormalExponents law, bool clip) {
  if (!(e > 0.0 && e <= 1.0))
    throw Error("restitution must be in (0, 1], got " + std::to_string(e));
  if (e == 1.0) return 0.0;
  double lo = 0.0, hi = 1.0;
  while (restitution_for_damping(hi, law, clip) > e) {
    hi *= 2.0;
    if (hi > 1e4) throw Error("cannot reach restitution " + std::to_string(e));
  }
  for (int it = 0; it < 50 && hi - lo > 1e-10 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (restitution_for_damping(mid, law, clip) > e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double tsuji_alpha_closed_form(double e) {
  if (e >= 1.0) return 0.0;
  const double l = std::log(e);
  return -std::sqrt(5.0) * l / std::sqrt(l * l + kPi * kPi);
}

}  // namespace wetsep
