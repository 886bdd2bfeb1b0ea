// The AABB tree of a wall mesh: CGAL headers only (Simple_cartesian<double>; no GMP, no CGAL
// library), in this one translation unit (it compiles slowly; keep it that way).
#include "wetsep/geometry/mesh_tree.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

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

}  // namespace wetsep
