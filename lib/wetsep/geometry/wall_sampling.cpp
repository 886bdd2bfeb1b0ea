#include "wetsep/geometry/wall_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "wetsep/geometry/closest_point.hpp"

namespace wetsep {

namespace {

double angle_at(const Vec3& at, const Vec3& p, const Vec3& q) {
  const Vec3 u = (p - at).normalized(), v = (q - at).normalized();
  return std::acos(std::clamp(u.dot(v), -1.0, 1.0));
}

}  // namespace

SignedDistance::SignedDistance(const TriMesh& mesh, const MeshTree& tree)
    : mesh_(mesh), tree_(tree) {
  const std::size_t nt = mesh.triangles.size();
  face_normals_.resize(nt);
  vertex_normals_.assign(mesh.vertices.size(), Vec3::Zero());
  edge_normals_.assign(nt, {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()});
  std::map<std::pair<int, int>, Vec3> edge_sum;
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    const Vec3 n = mesh.normal(static_cast<int>(t));
    face_normals_[t] = n;
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3], c = tri[(k + 2) % 3];
      vertex_normals_[a] += angle_at(mesh.vertices[a], mesh.vertices[b], mesh.vertices[c]) * n;
      // (Eigen vectors are not zero-initialised: insert zero explicitly.)
      edge_sum.try_emplace({std::min(b, c), std::max(b, c)}, Vec3::Zero()).first->second += n;
    }
  }
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const int b = tri[(k + 1) % 3], c = tri[(k + 2) % 3];
      edge_normals_[t][k] = edge_sum[{std::min(b, c), std::max(b, c)}];
    }
  }
}

double SignedDistance::operator()(const Vec3& p, Vec3* closest) const {
  int t = -1;
  const Vec3 c0 = tree_.closest_point(p, &t);
  const auto& tri = mesh_.triangles[t];
  ClosestFeature f;
  const Vec3 c = closest_point_on_triangle(p, mesh_.vertices[tri[0]], mesh_.vertices[tri[1]],
                                           mesh_.vertices[tri[2]], f);
  (void)c0;
  if (closest) *closest = c;
  const Vec3 d = p - c;
  const double dist = d.norm();
  Vec3 n;
  switch (f.kind) {
    case ClosestFeature::Kind::face:
      n = face_normals_[t];
      break;
    case ClosestFeature::Kind::edge:
      n = edge_normals_[t][f.index];
      break;
    default:
      n = vertex_normals_[tri[f.index]];
      break;
  }
  return n.dot(d) >= 0.0 ? dist : -dist;
}

std::vector<Vec3> sample_solid_side(const TriMesh& mesh, const MeshTree& tree, const Vec3& origin,
                                    double dx, double thickness, const Box& clip) {
  const SignedDistance sd(mesh, tree);
  const Box b = mesh.bounds();
  const Vec3 lo = (b.min - Vec3::Constant(thickness)).cwiseMax(clip.min);
  const Vec3 hi = (b.max + Vec3::Constant(thickness)).cwiseMin(clip.max);
  std::vector<Vec3> out;
  const double t2 = thickness * thickness;
  for_each_lattice_point(origin, dx, lo, hi, [&](const Vec3& p) {
    // Along periodic axes `clip` is half-open: the point at clip.max is the image of clip.min.
    for (int a = 0; a < 3; ++a)
      if (p[a] >= clip.max[a] - 1e-9 * dx) return;
    if (tree.squared_distance(p) > t2) return;
    const double s = sd(p);
    if (s < -1e-6 * dx && s >= -thickness) out.push_back(p);
  });
  return out;
}

std::vector<OneSidedSample> sample_behind_thin_features(const TriMesh& mesh, const MeshTree& tree,
                                                        const Vec3& origin, double dx,
                                                        double thickness, const Box& clip) {
  const SignedDistance sd(mesh, tree);
  const Box b = mesh.bounds();
  const Vec3 lo = (b.min - Vec3::Constant(thickness)).cwiseMax(clip.min);
  const Vec3 hi = (b.max + Vec3::Constant(thickness)).cwiseMin(clip.max);
  std::vector<OneSidedSample> out;
  std::vector<int> cand;
  const double t2 = thickness * thickness;
  const double eps = 1e-6 * dx;
  for_each_lattice_point(origin, dx, lo, hi, [&](const Vec3& p) {
    for (int a = 0; a < 3; ++a)
      if (p[a] >= clip.max[a] - 1e-9 * dx) return;
    if (tree.squared_distance(p) > t2) return;
    if (sd(p) <= eps) return;  // the solid side: sample_solid_side's
    cand.clear();
    tree.triangles_in_box(p - Vec3::Constant(thickness), p + Vec3::Constant(thickness), cand);
    double best = thickness;
    int best_t = -1;
    Vec3 best_foot = Vec3::Zero();
    for (int t : cand) {
      const auto& tri = mesh.triangles[t];
      ClosestFeature f;
      const Vec3 c = closest_point_on_triangle(p, mesh.vertices[tri[0]], mesh.vertices[tri[1]],
                                               mesh.vertices[tri[2]], f);
      // Over the face: the offset to the closest point is along the normal (inside the face,
      // or on its border when the lattice point lies on the perpendicular of an edge).
      const Vec3 d = p - c;
      const double behind = -mesh.normal(t).dot(d);
      const double lateral2 = d.squaredNorm() - behind * behind;
      if (f.kind != ClosestFeature::Kind::face && lateral2 > eps * eps) continue;
      if (behind > eps && behind <= best) {
        best = behind;
        best_t = t;
        best_foot = c;
      }
    }
    if (best_t >= 0) out.push_back({p, best_foot, mesh.normal(best_t)});
  });
  return out;
}

}  // namespace wetsep
