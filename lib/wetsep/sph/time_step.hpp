// Time-step criteria of weakly compressible SPH (Morris et al. 1997; Monaghan 1992), as one pure
// function, so the fluid system can report which criterion binds.
#pragma once

#include <algorithm>
#include <cmath>

namespace wetsep::sph {

struct TimeStepLimits {
  double cfl = 0.0;      // 0.25 h / (c + |u|_max)
  double viscous = 0.0;  // 0.125 h^2 / nu
  double force = 0.0;    // 0.25 sqrt(h / |a|_max)
  double dt = 0.0;       // the smallest
  enum class Binding { cfl, viscous, force } binding = Binding::cfl;
};

inline TimeStepLimits sph_time_step(double h, double c, double u_max, double nu, double a_max,
                                    double safety = 1.0) {
  TimeStepLimits t;
  t.cfl = 0.25 * h / (c + u_max);
  t.viscous = nu > 0.0 ? 0.125 * h * h / nu : INFINITY;
  t.force = a_max > 0.0 ? 0.25 * std::sqrt(h / a_max) : INFINITY;
  t.dt = t.cfl;
  if (t.viscous < t.dt) t.dt = t.viscous, t.binding = TimeStepLimits::Binding::viscous;
  if (t.force < t.dt) t.dt = t.force, t.binding = TimeStepLimits::Binding::force;
  t.dt *= safety;
  return t;
}

inline const char* binding_name(TimeStepLimits::Binding b) {
  switch (b) {
    case TimeStepLimits::Binding::cfl:
      return "cfl";
    case TimeStepLimits::Binding::viscous:
      return "viscous";
    case TimeStepLimits::Binding::force:
      return "force";
  }
  return "?";
}

}  // namespace wetsep::sph
