// Fluid set-up: particles on a cubic lattice filling a box up to a water level, with the
// hydrostatic density of the Tait equation of state so that a tank at rest starts at rest.
#pragma once

#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/sph/physics.hpp"

namespace wetsep::sph {

struct FluidFill {
  std::vector<Vec3> x;
  std::vector<double> density;  // hydrostatic, from the Tait equation of state
  std::vector<double> mass;     // density * dx^3, so each particle starts with volume dx^3
};

// Lattice points (i + 1/2) dx inside `box` and below z = `level`; gravity along -z with
// magnitude g; p = rho0 g (level - z).
FluidFill fill_box(const Box& box, double level, double dx, const Tait& eos, double g);

}  // namespace wetsep::sph
