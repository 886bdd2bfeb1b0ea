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

// Lattice points box.min + (i + 1/2) dx inside `box` and below z = `level` (a box edge within
// 1e-6 dx of a whole number of spacings counts as one: wall meshes come in single precision).
std::vector<Vec3> lattice_in_box(const Box& box, double level, double dx);

// Density of water `depth` below the free surface: the Tait inverse of rho0 g depth (0 above
// it).
inline double hydrostatic_density(const Tait& eos, double g, double depth) {
  return eos.density(eos.rho0 * g * (depth > 0.0 ? depth : 0.0));
}

// lattice_in_box() with the hydrostatic density and the mass of each point; gravity along -z
// with magnitude g; p = rho0 g (level - z).
FluidFill fill_box(const Box& box, double level, double dx, const Tait& eos, double g);

}  // namespace wetsep::sph
