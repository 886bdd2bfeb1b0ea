// Crossing triangles, by CGAL's exact predicates.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/intersections.h>

#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/mesh_tree.hpp"

namespace wetsep {

std::vector<std::array<int, 2>> self_intersecting_pairs(const TriMesh& mesh) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using P = K::Point_3;
  std::vector<P> pts;
  pts.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) pts.emplace_back(v.x(), v.y(), v.z());
  const MeshTree tree(mesh);
  std::vector<int> near;
  std::vector<std::array<int, 2>> found;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& a = mesh.triangles[t];
    Vec3 lo = mesh.vertices[a[0]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(mesh.vertices[a[k]]);
      hi = hi.cwiseMax(mesh.vertices[a[k]]);
    }
    near.clear();
    tree.triangles_in_box(lo, hi, near);
    const K::Triangle_3 ta(pts[a[0]], pts[a[1]], pts[a[2]]);
    for (int u : near) {
      if (u <= static_cast<int>(t)) continue;
      const auto& b = mesh.triangles[u];
      int shared = 0, sa[3], sb[3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          if (a[i] == b[j]) {
            sa[shared] = i;
            sb[shared] = j;
            ++shared;
          }
      const K::Triangle_3 tb(pts[b[0]], pts[b[1]], pts[b[2]]);
      bool cross = false;
      if (shared == 0) {
        cross = CGAL::do_intersect(ta, tb);
      } else if (shared == 1) {
        // The edge of each opposite the shared vertex must stay clear of the other triangle.
        const int i = sa[0], j = sb[0];
        const K::Segment_3 ea(pts[a[(i + 1) % 3]], pts[a[(i + 2) % 3]]);
        const K::Segment_3 eb(pts[b[(j + 1) % 3]], pts[b[(j + 2) % 3]]);
        cross = CGAL::do_intersect(ea, tb) || CGAL::do_intersect(eb, ta);
      } else if (shared == 2) {
        // Folded onto each other: coplanar, both third vertices on the same side of the edge.
        const P& p = pts[a[sa[0]]];
        const P& q = pts[a[sa[1]]];
        const P& r = pts[a[3 - sa[0] - sa[1]]];
        const P& s2 = pts[b[3 - sb[0] - sb[1]]];
        cross = CGAL::coplanar(p, q, r, s2) &&
                CGAL::coplanar_orientation(p, q, r, s2) == CGAL::POSITIVE;
      }
      if (cross) found.push_back({static_cast<int>(t), u});
    }
  }
  return found;
}

long long count_self_intersections(const TriMesh& mesh) {
  return static_cast<long long>(self_intersecting_pairs(mesh).size());
}

}  // namespace wetsep
