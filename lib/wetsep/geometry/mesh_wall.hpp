// A wall: a triangle mesh in its own reference frame, a rigid motion, and a material.
// Queries are made in the reference frame (the AABB tree is built once and never moves); points
// and directions are mapped between the frames by the pose at a time (pose(t)).
#pragma once

#include <string>

#include "wetsep/geometry/mesh.hpp"
#include "wetsep/geometry/mesh_tree.hpp"
#include "wetsep/scene/scene.hpp"

namespace wetsep {

// Where a wall is at one time: its rigid transform (world = rot * ref + shift) and its
// velocities. A plain value: each system keeps the poses of its walls at its own time.
struct WallPose {
  bool fixed = true;  // no motion: the frames coincide
  Mat3 rot = Mat3::Identity();
  Vec3 shift = Vec3::Zero();
  Vec3 omega = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  Vec3 center = Vec3::Zero();  // the point about which omega turns
  // The rates of velocity and omega (the ramps' accelerations; zero at constant motion).
  Vec3 acceleration = Vec3::Zero();
  Vec3 alpha = Vec3::Zero();

  Vec3 to_reference(const Vec3& world) const {
    return fixed ? world : Vec3(rot.transpose() * (world - shift));
  }
  Vec3 to_world(const Vec3& ref) const { return fixed ? ref : Vec3(rot * ref + shift); }
  Vec3 direction_to_world(const Vec3& ref) const { return fixed ? ref : Vec3(rot * ref); }
  // Velocity of the wall's material point at world position p.
  Vec3 velocity_at(const Vec3& p) const { return velocity + omega.cross(p - center); }
  const Vec3& angular_velocity() const { return omega; }
  // Acceleration of the wall's material point at world position p: the linear acceleration,
  // the angular acceleration's alpha x r and the centripetal omega x (omega x r).
  Vec3 acceleration_at(const Vec3& p) const {
    const Vec3 r = p - center;
    return acceleration + alpha.cross(r) + omega.cross(omega.cross(r));
  }
  // Upper bound of the distance any point within `radius` of the rotation centre moves in dt
  // (a broad phase for moving walls).
  double max_speed(double radius) const { return velocity.norm() + omega.norm() * radius; }
};

class MeshWall {
 public:
  MeshWall(std::string name, TriMesh reference_mesh, int material, const WallMotion& motion);

  // The wall at simulation time t (its motion ramped up over the motion's ramp time). A wall
  // holds no time of its own: it is shared by the solids and the fluid, each at its own.
  WallPose pose(double t) const;

  const std::string& name() const { return name_; }
  int material() const { return material_; }
  const TriMesh& reference_mesh() const { return mesh_; }
  const MeshTree& tree() const { return tree_; }
  // Unit normal and offset of each triangle's plane (reference frame): n . x = offset.
  const std::vector<Vec3>& plane_normals() const { return plane_n_; }
  const std::vector<double>& plane_offsets() const { return plane_d_; }
  TriMesh world_mesh(double t) const;
  Box world_bounds(double t) const;
  bool moving() const { return motion_.kind != WallMotion::Kind::fixed; }

 private:
  std::string name_;
  TriMesh mesh_;
  MeshTree tree_;
  std::vector<Vec3> plane_n_;
  std::vector<double> plane_d_;
  int material_;
  WallMotion motion_;
};

}  // namespace wetsep
