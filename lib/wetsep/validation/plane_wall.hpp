// The rigid floor of the single-sphere checks (impact, rolling): the square z = 0, |x|, |y| <=
// half, two triangles, fixed.
#pragma once

#include <memory>
#include <string>
#include <utility>

#include "wetsep/dem/solid_system.hpp"
#include "wetsep/geometry/mesh_wall.hpp"

namespace wetsep::validation {

inline void add_square_floor(SolidSystem& sys, const std::string& name, double half, int material) {
  TriMesh plane;
  plane.name = name;
  plane.vertices = {Vec3(-half, -half, 0), Vec3(half, -half, 0), Vec3(half, half, 0),
                    Vec3(-half, half, 0)};
  plane.triangles = {{0, 1, 2}, {0, 2, 3}};
  sys.add_wall(std::make_shared<MeshWall>(name, std::move(plane), material, WallMotion{}));
}

}  // namespace wetsep::validation
