// Weakly compressible SPH pieces as pure functions (the paper's eq. 1-2): the Tait equation of
// state, the sound speed from the largest expected velocity, and the Tait density ratio of
// Fourtakas' correction. The pair terms are in pair_terms.hpp, in the one form that runs.
#pragma once

#include <cmath>

#include "wetsep/core/types.hpp"

namespace wetsep::sph {

// Tait (Batchelor 1967) equation of state, p = B ((rho/rho0)^gamma - 1), B = c0^2 rho0 / gamma.
// The density it sees is the true density rho_bar / eps (the coupling supplies eps; eps = 1 for
// a pure fluid).
struct Tait {
  double rho0 = 1000.0;  // kg/m^3, reference density
  double c0 = 10.0;      // m/s, reference speed of sound
  double gamma = 7.0;

  double b() const { return c0 * c0 * rho0 / gamma; }
  // (rho / rho0)^gamma; water's gamma = 7 by products (once per particle and step, ~10x cheaper
  // than std::pow and equal to it to rounding).
  double ratio_pow(double rho) const {
    const double r = rho / rho0;
    if (gamma == 7.0) {
      const double r2 = r * r;
      return r2 * r2 * r2 * r;
    }
    return std::pow(r, gamma);
  }
  double pressure(double rho) const { return b() * (ratio_pow(rho) - 1.0); }
  // Inverse, for hydrostatic initial states: rho(p) = rho0 (1 + p / B)^(1/gamma).
  double density(double p) const { return rho0 * std::pow(1.0 + p / b(), 1.0 / gamma); }
  // Local speed of sound c = sqrt(dp/drho).
  double sound_speed(double rho) const {
    const double r = rho / rho0;
    return gamma == 7.0 ? c0 * r * r * r : c0 * std::pow(r, 0.5 * (gamma - 1.0));
  }
};

// Reference sound speed: `factor` (default 10, for density variations of ~1 %) times the largest
// expected velocity; by default the free-fall velocity sqrt(2 g H) of the fluid height H.
inline double sound_speed_for(double max_velocity, double factor = 10.0) {
  return factor * max_velocity;
}
inline double free_fall_velocity(double g, double height) {
  return std::sqrt(2.0 * g * height);
}

// (1 + x)^(1/gamma) - 1: the relative density change of the Tait equation for a pressure change
// x b (Fourtakas' hydrostatic correction). Over a kernel support x is small (|x| <~ 1e-2 in
// water with c0 >= 10 v_max), where four terms of the binomial series are exact to 1.5e-9 of the
// value and ~20x cheaper than std::pow; larger |x| takes std::pow.
// The four terms alone, without a branch (the pair loops' vectorised lanes; |x| <= 0.01).
inline double tait_density_ratio_series(double x, double inv_gamma) {
  const double a = inv_gamma;
  return x * a * (1.0 + x * (a - 1.0) * (0.5 + x * (a - 2.0) * (1.0 / 6.0 + x * (a - 3.0) / 24.0)));
}
inline double tait_density_ratio_minus_one(double x, double inv_gamma) {
  if (std::abs(x) > 0.01) return std::pow(1.0 + x, inv_gamma) - 1.0;
  return tait_density_ratio_series(x, inv_gamma);
}

}  // namespace wetsep::sph
