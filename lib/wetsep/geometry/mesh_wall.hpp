// A wall: a triangle mesh in its own reference frame, a rigid motion, and a material.
// Queries are made in the reference frame (the AABB tree is built once and never moves); points
// and directions are mapped between the frames by the current rigid transform.
#pragma once

#include <string>

#include "wetsep/geometry/mesh.hpp"
#include "wetsep/geometry/mesh_tree.hpp"
#include "wetsep/scene/scene.hpp"

namespace wetsep {

class MeshWall {
 public:
  MeshWall(std::string name, TriMesh reference_mesh, int material, const WallMotion& motion);

  // Place the wall at simulation time t (transform, angular velocity, translation velocity).
  void set_time(double t);

  Vec3 to_reference(const Vec3& world) const {
    return fixed_ ? world : Vec3(rot_.transpose() * (world - shift_));
  }
  Vec3 to_world(const Vec3& ref) const { return fixed_ ? ref : Vec3(rot_ * ref + shift_); }
  Vec3 direction_to_world(const Vec3& ref) const { return fixed_ ? ref : Vec3(rot_ * ref); }
  // Velocity of the wall's material point at world position p.
  Vec3 velocity_at(const Vec3& p) const { return velocity_ + omega_.cross(p - center_now_); }
  const Vec3& angular_velocity() const { return omega_; }
  // Upper bound of the distance any point within `radius` of the rotation centre moves in dt
  // (a broad phase for moving walls).
  double max_speed(double radius) const { return velocity_.norm() + omega_.norm() * radius; }

  const std::string& name() const { return name_; }
  int material() const { return material_; }
  const TriMesh& reference_mesh() const { return mesh_; }
  const MeshTree& tree() const { return tree_; }
  // Unit normal and offset of each triangle's plane (reference frame): n . x = offset.
  const std::vector<Vec3>& plane_normals() const { return plane_n_; }
  const std::vector<double>& plane_offsets() const { return plane_d_; }
  TriMesh world_mesh() const;
  Box world_bounds() const;
  bool moving() const { return motion_.kind != WallMotion::Kind::fixed; }

 private:
  std::string name_;
  TriMesh mesh_;
  MeshTree tree_;
  std::vector<Vec3> plane_n_;
  std::vector<double> plane_d_;
  int material_;
  WallMotion motion_;
  bool fixed_ = true;  // no motion: the frames coincide
  Mat3 rot_ = Mat3::Identity();
  Vec3 shift_ = Vec3::Zero();  // world = rot_ * ref + shift_
  Vec3 omega_ = Vec3::Zero();
  Vec3 velocity_ = Vec3::Zero();
  Vec3 center_now_ = Vec3::Zero();
};

}  // namespace wetsep
