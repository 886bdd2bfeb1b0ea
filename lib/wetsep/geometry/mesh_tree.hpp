// Spatial queries on a static triangle mesh (CGAL AABB tree; mesh_tree.cpp is the only file that
// includes CGAL). Walls query it in their own reference frame, so a moving wall never rebuilds it.
#pragma once

#include <memory>
#include <vector>

#include "wetsep/geometry/mesh.hpp"

namespace wetsep {

class MeshTree {
 public:
  explicit MeshTree(const TriMesh& mesh);
  ~MeshTree();
  MeshTree(MeshTree&&) noexcept;
  MeshTree& operator=(MeshTree&&) noexcept;

  // Squared distance from p to the closest point of the surface.
  double squared_distance(const Vec3& p) const;
  // Closest point of the surface and the triangle holding it.
  Vec3 closest_point(const Vec3& p, int* triangle = nullptr) const;
  // Indices of the triangles whose bounding boxes overlap the box [lo, hi], appended to `out`.
  void triangles_in_box(const Vec3& lo, const Vec3& hi, std::vector<int>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wetsep
