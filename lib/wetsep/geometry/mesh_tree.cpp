// The only translation unit that includes CGAL (it compiles slowly; keep it that way).
#include "wetsep/geometry/mesh_tree.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/intersections.h>

#include "wetsep/core/error.hpp"

namespace wetsep {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Iterator>;
using Traits = CGAL::AABB_traits<Kernel, Primitive>;
using Tree = CGAL::AABB_tree<Traits>;

Point to_point(const Vec3& v) {
  return Point(v.x(), v.y(), v.z());
}
}  // namespace

struct MeshTree::Impl {
  std::vector<Triangle> triangles;
  Tree tree;
};

MeshTree::MeshTree(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.triangles.empty()) throw Error("mesh '" + mesh.name + "' has no triangles");
  impl_->triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    impl_->triangles.emplace_back(to_point(mesh.vertices[t[0]]), to_point(mesh.vertices[t[1]]),
                                  to_point(mesh.vertices[t[2]]));
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
  // The distance-query search tree is built lazily by the first query; build it here, on one
  // thread, so that later queries from several threads only read.
  (void)impl_->tree.squared_distance(to_point(mesh.vertices.front()));
}

MeshTree::~MeshTree() = default;
MeshTree::MeshTree(MeshTree&&) noexcept = default;
MeshTree& MeshTree::operator=(MeshTree&&) noexcept = default;

double MeshTree::squared_distance(const Vec3& p) const {
  return impl_->tree.squared_distance(to_point(p));
}

Vec3 MeshTree::closest_point(const Vec3& p, int* triangle) const {
  const auto [point, id] = impl_->tree.closest_point_and_primitive(to_point(p));
  if (triangle) *triangle = static_cast<int>(id - impl_->triangles.cbegin());
  return Vec3(point.x(), point.y(), point.z());
}

void MeshTree::triangles_in_box(const Vec3& lo, const Vec3& hi, std::vector<int>& out) const {
  // The box-triangle test is done in floating point; widen the box by a relative epsilon so the
  // answer is a superset (callers compute exact distances to what they get).
  const double eps = 1e-9 * ((hi - lo).norm() + hi.cwiseAbs().maxCoeff());
  const CGAL::Bbox_3 box(lo.x() - eps, lo.y() - eps, lo.z() - eps, hi.x() + eps, hi.y() + eps,
                         hi.z() + eps);
  std::vector<Iterator> hits;
  impl_->tree.all_intersected_primitives(box, std::back_inserter(hits));
  for (const auto& it : hits) out.push_back(static_cast<int>(it - impl_->triangles.cbegin()));
}

long long count_self_intersections(const TriMesh& mesh) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using P = K::Point_3;
  std::vector<P> pts;
  pts.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) pts.emplace_back(v.x(), v.y(), v.z());
  const MeshTree tree(mesh);
  std::vector<int> near;
  long long count = 0;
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
      if (cross) ++count;
    }
  }
  return count;
}

}  // namespace wetsep
