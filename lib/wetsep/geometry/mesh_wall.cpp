#include "wetsep/geometry/mesh_wall.hpp"

#include <Eigen/Geometry>

namespace wetsep {

MeshWall::MeshWall(std::string name, TriMesh reference_mesh, int material, const WallMotion& motion)
    : name_(std::move(name)),
      mesh_(std::move(reference_mesh)),
      tree_(mesh_),
      material_(material),
      motion_(motion) {
  plane_n_.resize(mesh_.triangles.size());
  plane_d_.resize(mesh_.triangles.size());
  for (std::size_t t = 0; t < mesh_.triangles.size(); ++t) {
    const auto& tri = mesh_.triangles[t];
    const Vec3 n = (mesh_.vertices[tri[1]] - mesh_.vertices[tri[0]])
                       .cross(mesh_.vertices[tri[2]] - mesh_.vertices[tri[0]]);
    const double len = n.norm();
    plane_n_[t] = len > 0.0 ? Vec3(n / len) : Vec3::Zero();
    plane_d_[t] = plane_n_[t].dot(mesh_.vertices[tri[0]]);
  }
}

namespace {
// Ramp of a rate from 0 to full over `ramp`: returns the fraction of full rate at t and the
// integral of that fraction over [0, t].
void ramp(double t, double ramp_time, double& fraction, double& integral, double& rate) {
  if (ramp_time > 0.0 && t < ramp_time) {
    fraction = t / ramp_time;
    integral = 0.5 * t * t / ramp_time;
    rate = 1.0 / ramp_time;
  } else {
    fraction = 1.0;
    integral = t - 0.5 * ramp_time;
    rate = 0.0;
  }
}
}  // namespace

WallPose MeshWall::pose(double t) const {
  WallPose q;
  q.fixed = motion_.kind == WallMotion::Kind::fixed;
  double f = 0.0, integral = 0.0, rate = 0.0;
  ramp(std::max(t, 0.0), motion_.ramp_time, f, integral, rate);
  switch (motion_.kind) {
    case WallMotion::Kind::fixed:
      break;
    case WallMotion::Kind::rotation: {
      const Vec3 axis = motion_.axis.normalized();
      q.rot = Eigen::AngleAxisd(motion_.omega * integral, axis).toRotationMatrix();
      q.shift = motion_.center - q.rot * motion_.center;
      q.omega = motion_.omega * f * axis;
      q.alpha = motion_.omega * rate * axis;
      q.center = motion_.center;
      break;
    }
    case WallMotion::Kind::translation:
      q.shift = motion_.velocity * integral;
      q.velocity = motion_.velocity * f;
      q.acceleration = motion_.velocity * rate;
      q.center = q.shift;
      break;
  }
  return q;
}

TriMesh MeshWall::world_mesh(double t) const {
  const WallPose q = pose(t);
  TriMesh m = mesh_;
  for (auto& v : m.vertices) v = q.to_world(v);
  return m;
}

Box MeshWall::world_bounds(double t) const {
  return world_mesh(t).bounds();
}

}  // namespace wetsep
