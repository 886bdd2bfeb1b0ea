// Which side of a wall mesh a point is on, and the lattice samplers built on it: boundary
// particles for the fluid on the solid side of a wall, fluid particles on its fluid side.
// The fluid side is the side the triangle normals point to (the wall meshes' convention: normals
// into the container). The sign comes from the angle-weighted pseudo-normal of the closest
// feature (Baerentsen & Aanaes 2005), so it is right at edges and vertices and needs no closed
// mesh: an open tank works.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/geometry/mesh.hpp"
#include "wetsep/geometry/mesh_tree.hpp"

namespace wetsep {

class SignedDistance {
 public:
  // The mesh and tree must outlive this object (a MeshWall's reference mesh and tree).
  SignedDistance(const TriMesh& mesh, const MeshTree& tree);

  // Distance to the surface, positive on the fluid side (where the normals point), negative on
  // the solid side. `closest` receives the closest point if not null.
  double operator()(const Vec3& p, Vec3* closest = nullptr) const;

 private:
  const TriMesh& mesh_;
  const MeshTree& tree_;
  std::vector<Vec3> face_normals_;
  std::vector<Vec3> vertex_normals_;               // angle-weighted
  std::vector<std::array<Vec3, 3>> edge_normals_;  // per triangle, per edge (opposite vertex)
};

// The cubic lattice origin + dx (i, j, k) in the box [lo, hi].
template <class F>
void for_each_lattice_point(const Vec3& origin, double dx, const Vec3& lo, const Vec3& hi, F&& f) {
  int i0[3], i1[3];
  for (int a = 0; a < 3; ++a) {
    i0[a] = static_cast<int>(std::ceil((lo[a] - origin[a]) / dx - 1e-6));
    i1[a] = static_cast<int>(std::floor((hi[a] - origin[a]) / dx + 1e-6));
  }
  for (int k = i0[2]; k <= i1[2]; ++k)
    for (int j = i0[1]; j <= i1[1]; ++j)
      for (int i = i0[0]; i <= i1[0]; ++i) f(Vec3(origin + dx * Vec3(i, j, k)));
}

// Lattice points on the solid side of the mesh, between 0 (excluded) and `thickness` behind the
// surface, inside `clip`: the layers of boundary particles that give a fluid particle at the wall
// a full kernel support.
std::vector<Vec3> sample_solid_side(const TriMesh& mesh, const MeshTree& tree, const Vec3& origin,
                                    double dx, double thickness, const Box& clip);

// Boundary particles for features thinner than `thickness` (a plate, a lifter): lattice points
// on the fluid side of the mesh that lie behind a face, within `thickness` of its plane and over
// the face itself (its closest point is inside the face). They are the layers that the face's
// water misses because the solid behind the face ends too soon, and they may lie in the water on
// the feature's other side: each carries the foot of its perpendicular on the face and the
// face's normal, and only fluid in front of that face may see it (one-sided particles).
struct OneSidedSample {
  Vec3 x;       // the lattice point
  Vec3 foot;    // its closest point on the face
  Vec3 normal;  // the face's unit normal (towards the fluid that sees the particle)
};
std::vector<OneSidedSample> sample_behind_thin_features(const TriMesh& mesh, const MeshTree& tree,
                                                        const Vec3& origin, double dx,
                                                        double thickness, const Box& clip);

}  // namespace wetsep
