// Drag laws of the fluid-solid coupling, as pure functions, and their registry.
//
// Every law returns the drag force on one sphere of diameter d moving with velocity v through
// fluid of velocity u (u_rel = u - v) at local fluid fraction eps, and the particle Reynolds
// number it used. The Reynolds number is formed with the superficial slip velocity:
//   Re = eps rho_f d |u - v| / mu
// because Di Felice's isolated-particle drag F_0 is that of a particle seeing the volumetric flux
// eps |u - v| (the choice of CFDEMcoupling and of Robinson et al.'s analytic scripts; at eps = 1
// every common definition agrees).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep::coupling {

struct DragInput {
  double diameter = 0.0;      // m
  double rho_f = 1000.0;      // fluid reference density, kg/m^3
  double mu = 1e-3;           // dynamic viscosity, Pa s
  double eps = 1.0;           // fluid fraction at the particle
  Vec3 u_rel = Vec3::Zero();  // fluid velocity minus particle velocity, m/s
};

struct DragResult {
  Vec3 force = Vec3::Zero();  // on the particle, N
  double reynolds = 0.0;
};

// Dallavalle's drag coefficient, as used by Di Felice (1994): Cd = (0.63 + 4.8/sqrt(Re))^2.
inline double dallavalle_cd(double re) {
  const double s = 0.63 + 4.8 / std::sqrt(re);
  return s * s;
}
// Di Felice's voidage exponent: chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2).
inline double di_felice_chi(double re) {
  const double l = 1.5 - std::log10(re);
  return 3.7 - 0.65 * std::exp(-0.5 * l * l);
}

// The form of the laws built on a drag coefficient:
//   F = 1/8 Cd(Re) rho_f pi d^2 |u - v| (u - v) f(eps, Re),
// law(re, eps) returning {Cd, f}. Zero force (and Re = 0) without slip.
struct DragCoefficient {
  double cd, voidage;
};
template <class Law>
inline DragResult drag_from_coefficient(const DragInput& in, Law law) {
  DragResult r;
  const double speed = in.u_rel.norm();
  r.reynolds = in.eps * in.rho_f * in.diameter * speed / in.mu;
  if (r.reynolds <= 0.0) return r;
  const DragCoefficient c = law(r.reynolds, in.eps);
  r.force =
      (0.125 * c.cd * in.rho_f * kPi * in.diameter * in.diameter * speed * c.voidage) * in.u_rel;
  return r;
}

// Di Felice (1994), the paper's eq. 8:
//   F = 1/8 Cd rho_f pi d^2 |u - v| (u - v) eps^(2 - chi).
inline DragResult di_felice_drag(const DragInput& in) {
  return drag_from_coefficient(in, [](double re, double eps) {
    return DragCoefficient{dallavalle_cd(re), std::pow(eps, 2.0 - di_felice_chi(re))};
  });
}

// Schiller & Naumann (1933), the standard drag curve of an isolated sphere:
//   Cd = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, 0.44 above (Newton's regime),
//   F = 1/8 Cd rho_f pi d^2 |u - v| (u - v),
// within about 5 % of the measured curve up to Re = 2e5 and Stokes' law as Re -> 0. No voidage
// factor: for dilute suspensions, or with a hindrance model of its own.
inline double schiller_naumann_cd(double re) {
  return re < 1000.0 ? 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44;
}
inline DragResult schiller_naumann_drag(const DragInput& in) {
  return drag_from_coefficient(in, [](double re, double) {
    return DragCoefficient{schiller_naumann_cd(re), 1.0};
  });
}

// Stokes drag of an isolated sphere, F = 3 pi mu d (u - v), independent of eps and valid only
// for Re << 1 (for tests with a closed-form answer).
inline DragResult stokes_drag(const DragInput& in) {
  DragResult r;
  r.reynolds = in.eps * in.rho_f * in.diameter * in.u_rel.norm() / in.mu;
  r.force = (3.0 * kPi * in.mu * in.diameter) * in.u_rel;
  return r;
}

struct DragLawInfo {
  const char* name;
  const char* description;
  DragResult (*fn)(const DragInput&);
};
const std::vector<DragLawInfo>& drag_law_registry();
// Throws wetsep::Error naming the known laws.
const DragLawInfo& drag_law(const std::string& name);

}  // namespace wetsep::coupling
