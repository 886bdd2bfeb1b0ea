// Fluid set-up: particles on a cubic lattice filling a box up to a water level, with the
// hydrostatic density of the Tait equation of state so that a tank at rest starts at rest.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/core/up.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/scene/scene.hpp"
#include "wetsep/sph/physics.hpp"

namespace wetsep::sph {

struct FluidFill {
  std::vector<Vec3> x;
  std::vector<double> density;  // hydrostatic, from the Tait equation of state
  std::vector<double> mass;     // density * dx^3, so each particle starts with volume dx^3
};

// Lattice points inside `box` and below the height `level` along `up`: in the case frame
// (e1, e2, up; core/up.hpp) the points min + (i + 1/2) dx of the box, e1 fastest, up slowest
// (with up = +z: box.min + (i + 1/2) dx, x fastest). A box edge within 1e-6 dx of a whole
// number of spacings counts as one: wall meshes come in single precision.
std::vector<Vec3> lattice_in_box(const Box& box, double level, double dx, const UpAxis& up = {});

// Density of water `depth` below the free surface: the Tait inverse of rho0 g depth (0 above
// it).
inline double hydrostatic_density(const Tait& eos, double g, double depth) {
  return eos.density(eos.rho0 * g * (depth > 0.0 ? depth : 0.0));
}

// lattice_in_box() with the hydrostatic density and the mass of each point; gravity along -up
// with magnitude g; p = rho0 g (level - height).
FluidFill fill_box(const Box& box, double level, double dx, const Tait& eos, double g,
                   const UpAxis& up = {});

// The case's fill regions as lattice points on the fluid side of the walls (the walls at t = 0;
// the nearest wall decides the side, or the region's own wall for a wall fill). One lattice for
// all regions: the first region's origin, which the wall particles share.
struct FilledRegion {
  std::vector<Vec3> x;
  double level = 0.0;  // the water level of the region (a height along up)
};
struct LatticeFill {
  std::vector<FilledRegion> regions;
  double floor = 1e300, top = -1e300;  // height range of the water (along up)
  Vec3 origin = Vec3::Zero();          // of the lattice (the first region's)
};
// Throws InputError (the region's file, line and key, `file` where the region has none) for a
// spacing too coarse for a region or a region with no fluid inside the walls. `domain` and
// `periodic`: along periodic axes only points inside the period are kept. Levels are heights
// along `up`; the lattice is laid out in its frame (lattice_in_box()).
LatticeFill fill_regions(const std::vector<FluidFillRegion>& fills, const std::string& file,
                         const std::vector<std::shared_ptr<const MeshWall>>& walls,
                         const std::vector<std::string>& wall_names, double dx, const Box& domain,
                         std::array<bool, 3> periodic, const UpAxis& up = {});

// A filled region's particles at the hydrostatic density below its level (gravity g along -up)
// and with mass density * dx^3.
FluidFill hydrostatic_fill(const FilledRegion& region, double dx, const Tait& eos, double g,
                           const UpAxis& up = {});

}  // namespace wetsep::sph
