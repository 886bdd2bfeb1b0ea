// Geometric queries against brute force: closest point on a triangle (with its Voronoi feature),
// the AABB tree's distance, closest point and box queries over meshes of a few hundred triangles,
// and the rigid motion of MeshWall (rotation and translation with a linear ramp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/closest_point.hpp"
#include "wetsep/geometry/mesh.hpp"
#include "wetsep/geometry/mesh_tree.hpp"
#include "wetsep/geometry/mesh_wall.hpp"

using wetsep::ClosestFeature;
using wetsep::kPi;
using wetsep::Mat3;
using wetsep::MeshTree;
using wetsep::MeshWall;
using wetsep::TriMesh;
using wetsep::Vec3;
using wetsep::WallMotion;
using wetsep::WallPose;

namespace {

// ---------------------------------------------------------------------------------------------
// Independent reference geometry

Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return a + t * ab;
}

// Barycentric coordinates (u, v, w) of the projection of p onto the plane of (a, b, c).
Vec3 barycentric(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = (b - a).cross(c - a);
  const double n2 = n.squaredNorm();
  const double u = (c - b).cross(p - b).dot(n) / n2;
  const double v = (a - c).cross(p - c).dot(n) / n2;
  return Vec3(u, v, 1.0 - u - v);
}

// Exact closest point: the projection if it falls inside, else the best of the three edges.
Vec3 reference_closest(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 bc = barycentric(p, a, b, c);
  if (bc.minCoeff() >= 0.0) return bc[0] * a + bc[1] * b + bc[2] * c;
  Vec3 best = closest_on_segment(p, a, b);
  for (const Vec3& q : {closest_on_segment(p, b, c), closest_on_segment(p, c, a)})
    if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
  return best;
}

double reference_sq_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  return (reference_closest(p, a, b, c) - p).squaredNorm();
}

Vec3 corner(const TriMesh& m, int t, int k) {
  return m.vertices[m.triangles[t][k]];
}

// ---------------------------------------------------------------------------------------------
// Meshes

// Icosphere of radius r about c, `levels` subdivisions (20 * 4^levels triangles), outward.
TriMesh icosphere(int levels, double r, const Vec3& c) {
  TriMesh m;
  m.name = "sphere";
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, g, 0},  {1, g, 0},  {-1, -g, 0}, {1, -g, 0}, {0, -1, g},  {0, 1, g},
                         {0, -1, -g}, {0, 1, -g}, {g, 0, -1},  {g, 0, 1},  {-g, 0, -1}, {-g, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& t : f) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({t[1], bc, ab});
      next.push_back({t[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  for (const auto& p : v) m.vertices.push_back(c + r * p);
  m.triangles = f;
  return m;
}

// The box [lo, hi] with each face split into n x n squares (12 n^2 triangles), outward.
TriMesh grid_box(const Vec3& lo, const Vec3& hi, int n) {
  TriMesh m;
  m.name = "grid_box";
  const Vec3 size = hi - lo;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      const int base = static_cast<int>(m.vertices.size());
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          Vec3 p = lo;
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = lo[u] + size[u] * i / n;
          p[w] = lo[w] + size[w] * j / n;
          m.vertices.push_back(p);
        }
      auto id = [&](int i, int j) { return base + j * (n + 1) + i; };
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          // (u, w, axis) is right-handed: the quad (i,j) (i+1,j) (i+1,j+1) has normal +axis.
          if (side) {
            m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
          } else {
            m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i + 1, j)});
            m.triangles.push_back({id(i, j), id(i, j + 1), id(i + 1, j + 1)});
          }
        }
    }
  return m;
}

TriMesh box_mesh(const Vec3& lo, const Vec3& hi) {
  return grid_box(lo, hi, 1);
}

double volume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  return v;
}

Vec3 random_vec(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Vec3(u(rng), u(rng), u(rng));
}

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// closest_point_on_triangle

TEST(ClosestPointOnTriangle, MatchesDenseSamplingAndExactReference) {
  std::mt19937_64 rng(12345);
  int checked = 0, by_kind[3] = {0, 0, 0};
  while (checked < 400) {
    const Vec3 a = random_vec(rng, -1, 1), b = random_vec(rng, -1, 1), c = random_vec(rng, -1, 1);
    const Vec3 nrm = (b - a).cross(c - a);
    if (nrm.norm() < 0.2) continue;  // keep well-shaped triangles
    // Dense barycentric sampling of the triangle.
    const int n = 120;
    std::vector<Vec3> samples;
    samples.reserve((n + 1) * (n + 2) / 2);
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j)
        samples.push_back(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
    const double h = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()}) / n;
    for (int s = 0; s < 5; ++s, ++checked) {
      const Vec3 p = random_vec(rng, -2.0, 2.0);
      ClosestFeature feat;
      const Vec3 q = wetsep::closest_point_on_triangle(p, a, b, c, feat);
      const double d = (q - p).norm();
      double d_sample = std::numeric_limits<double>::infinity();
      for (const auto& x : samples) d_sample = std::min(d_sample, (x - p).norm());
      EXPECT_LE(d, d_sample + 1e-12);
      EXPECT_LE(d_sample - d, h + 1e-12);
      const Vec3 r = reference_closest(p, a, b, c);
      EXPECT_NEAR(d, (r - p).norm(), 1e-12);
      EXPECT_LE((q - r).norm(), 1e-9);
      // q lies on the triangle.
      const Vec3 bq = barycentric(q, a, b, c);
      EXPECT_GE(bq.minCoeff(), -1e-9);
      EXPECT_NEAR(nrm.normalized().dot(q - a), 0.0, 1e-12);
      ++by_kind[static_cast<int>(feat.kind)];
    }
  }
  // Random points far from a small triangle fall in every kind of region.
  EXPECT_GT(by_kind[0], 0);
  EXPECT_GT(by_kind[1], 0);
  EXPECT_GT(by_kind[2], 0);
}

TEST(ClosestPointOnTriangle, FeatureIsConsistentWithThePointsVoronoiRegion) {
  std::mt19937_64 rng(777);
  int tested = 0;
  while (tested < 20000) {
    const Vec3 v[3] = {random_vec(rng, -1, 1), random_vec(rng, -1, 1), random_vec(rng, -1, 1)};
    const Vec3 nrm = (v[1] - v[0]).cross(v[2] - v[0]);
    if (nrm.norm() < 0.05) continue;
    ++tested;
    const Vec3 p = random_vec(rng, -2.5, 2.5);
    ClosestFeature feat;
    const Vec3 q = wetsep::closest_point_on_triangle(p, v[0], v[1], v[2], feat);
    const Vec3 bp = barycentric(p, v[0], v[1], v[2]);
    const double tol = 1e-9;
    switch (feat.kind) {
      case ClosestFeature::Kind::face:
        EXPECT_EQ(feat.index, 0);
        // The projection of p falls inside, and p - q is along the normal.
        EXPECT_GE(bp.minCoeff(), -tol) << bp.transpose();
        EXPECT_LE((p - q).cross(nrm.normalized()).norm(), 1e-9);
        break;
      case ClosestFeature::Kind::edge: {
        ASSERT_GE(feat.index, 0);
        ASSERT_LE(feat.index, 2);
        // Edge e is opposite vertex e: q has zero weight on that vertex, p - q is normal to the
        // edge, and p is on the outer side of the edge's line within the plane.
        const int e = feat.index;
        const Vec3& e0 = v[(e + 1) % 3];
        const Vec3& e1 = v[(e + 2) % 3];
        const Vec3 bq = barycentric(q, v[0], v[1], v[2]);
        EXPECT_NEAR(bq[e], 0.0, tol);
        EXPECT_GE(bq[(e + 1) % 3], -tol);
        EXPECT_GE(bq[(e + 2) % 3], -tol);
        EXPECT_NEAR((p - q).dot((e1 - e0).normalized()), 0.0, 1e-9);
        EXPECT_LE(bp[e], tol) << "edge " << e << " but p projects inside: " << bp.transpose();
        break;
      }
      case ClosestFeature::Kind::vertex: {
        ASSERT_GE(feat.index, 0);
        ASSERT_LE(feat.index, 2);
        const int k = feat.index;
        EXPECT_EQ(q, v[k]);
        // p lies in the vertex's Voronoi region: behind both edges leaving the vertex.
        EXPECT_LE((p - v[k]).dot(v[(k + 1) % 3] - v[k]), tol);
        EXPECT_LE((p - v[k]).dot(v[(k + 2) % 3] - v[k]), tol);
        break;
      }
    }
  }
}

TEST(ClosestPointOnTriangle, PointsBuiltInEachRegionGiveThatFeature) {
  std::mt19937_64 rng(4242);
  std::uniform_real_distribution<double> u(0.05, 1.0), s(-1.0, 1.0);
  int tested = 0;
  while (tested < 300) {
    const Vec3 v[3] = {random_vec(rng, -1, 1), random_vec(rng, -1, 1), random_vec(rng, -1, 1)};
    Vec3 n = (v[1] - v[0]).cross(v[2] - v[0]);
    if (n.norm() < 0.2) continue;
    n.normalize();
    ++tested;
    // In-plane outward normal of edge e (opposite vertex e).
    auto out = [&](int e) {
      const Vec3 d = v[(e + 2) % 3] - v[(e + 1) % 3];
      Vec3 m = d.cross(n).normalized();
      if (m.dot(v[e] - v[(e + 1) % 3]) > 0) m = -m;
      return m;
    };
    ClosestFeature f;
    // Face: above or below an interior point.
    {
      double w0 = u(rng), w1 = u(rng), w2 = u(rng);
      const double sum = w0 + w1 + w2;
      const Vec3 q0 = (w0 * v[0] + w1 * v[1] + w2 * v[2]) / sum;
      const Vec3 p = q0 + s(rng) * n;
      const Vec3 q = wetsep::closest_point_on_triangle(p, v[0], v[1], v[2], f);
      EXPECT_EQ(f.kind, ClosestFeature::Kind::face);
      EXPECT_LE((q - q0).norm(), 1e-12);
      // A point on the triangle is its own closest point.
      const Vec3 q2 = wetsep::closest_point_on_triangle(q0, v[0], v[1], v[2], f);
      EXPECT_EQ(f.kind, ClosestFeature::Kind::face);
      EXPECT_LE((q2 - q0).norm(), 1e-12);
    }
    // Edges: an interior point of the edge pushed outward (and off the plane).
    for (int e = 0; e < 3; ++e) {
      const double t = 0.05 + 0.9 * (u(rng) - 0.05) / 0.95;
      const Vec3 q0 = v[(e + 1) % 3] + t * (v[(e + 2) % 3] - v[(e + 1) % 3]);
      const Vec3 p = q0 + u(rng) * out(e) + s(rng) * n;
      const Vec3 q = wetsep::closest_point_on_triangle(p, v[0], v[1], v[2], f);
      EXPECT_EQ(f.kind, ClosestFeature::Kind::edge) << "edge " << e;
      EXPECT_EQ(f.index, e);
      EXPECT_LE((q - q0).norm(), 1e-9);
    }
    // Vertices: inside the cone of the two adjacent edge normals.
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = v[k] + u(rng) * out((k + 1) % 3) + u(rng) * out((k + 2) % 3) + s(rng) * n;
      const Vec3 q = wetsep::closest_point_on_triangle(p, v[0], v[1], v[2], f);
      EXPECT_EQ(f.kind, ClosestFeature::Kind::vertex) << "vertex " << k;
      EXPECT_EQ(f.index, k);
      EXPECT_EQ(q, v[k]);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// MeshTree

namespace {

void check_tree_against_brute_force(const TriMesh& mesh, const std::vector<Vec3>& points) {
  const MeshTree tree(mesh);
  const int nt = static_cast<int>(mesh.triangles.size());
  for (const Vec3& p : points) {
    double best = std::numeric_limits<double>::infinity();
    for (int t = 0; t < nt; ++t)
      best = std::min(best, reference_sq_distance(p, corner(mesh, t, 0), corner(mesh, t, 1),
                                                  corner(mesh, t, 2)));
    const double tol = 1e-12 * (1.0 + best);
    EXPECT_NEAR(tree.squared_distance(p), best, tol) << "p = " << p.transpose();
    int tri = -1;
    const Vec3 q = tree.closest_point(p, &tri);
    ASSERT_GE(tri, 0);
    ASSERT_LT(tri, nt);
    EXPECT_NEAR((q - p).squaredNorm(), best, tol) << "p = " << p.transpose();
    // The point lies on the triangle reported, and that triangle is (one of) the closest.
    const Vec3 a = corner(mesh, tri, 0), b = corner(mesh, tri, 1), c = corner(mesh, tri, 2);
    EXPECT_LE(reference_sq_distance(q, a, b, c), 1e-20);
    EXPECT_NEAR(reference_sq_distance(p, a, b, c), best, tol);
    // Without the triangle output.
    EXPECT_LE((tree.closest_point(p) - q).norm(), 1e-12);
  }
}

std::vector<Vec3> points_near_and_far(const TriMesh& mesh, std::mt19937_64& rng, int n) {
  const auto box = mesh.bounds();
  const Vec3 c = 0.5 * (box.min + box.max);
  const double r = 0.5 * (box.max - box.min).norm();
  std::vector<Vec3> pts;
  std::uniform_real_distribution<double> near(-0.02, 0.02), far(1.5, 20.0), frac(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(mesh.triangles.size()) - 1);
  for (int i = 0; i < n; ++i) {
    // Near: a random surface point displaced by a little along a random direction.
    const int t = pick(rng);
    double w0 = frac(rng), w1 = frac(rng);
    if (w0 + w1 > 1) w0 = 1 - w0, w1 = 1 - w1;
    const Vec3 s = corner(mesh, t, 0) + w0 * (corner(mesh, t, 1) - corner(mesh, t, 0)) +
                   w1 * (corner(mesh, t, 2) - corner(mesh, t, 0));
    pts.push_back(s + near(rng) * r * random_unit(rng));
  }
  for (int i = 0; i < n; ++i) pts.push_back(c + far(rng) * r * random_unit(rng));         // far
  for (int i = 0; i < n; ++i) pts.push_back(c + frac(rng) * 0.9 * r * random_unit(rng));  // mixed
  for (int i = 0; i < 12 && i < static_cast<int>(mesh.vertices.size()); ++i)
    pts.push_back(mesh.vertices[i]);  // on the surface exactly
  return pts;
}

}  // namespace

TEST(MeshTree, SphereQueriesMatchBruteForce) {
  const TriMesh sphere = icosphere(2, 0.7, Vec3(0.3, -0.2, 0.1));
  ASSERT_EQ(sphere.triangles.size(), 320u);
  // Outward and closed: the enclosed volume is a little below the sphere's.
  EXPECT_GT(volume(sphere), 0.9 * 4.0 / 3.0 * kPi * 0.343);
  EXPECT_LT(volume(sphere), 4.0 / 3.0 * kPi * 0.343);
  std::mt19937_64 rng(99);
  check_tree_against_brute_force(sphere, points_near_and_far(sphere, rng, 300));
}

TEST(MeshTree, GridBoxQueriesMatchBruteForce) {
  const TriMesh box = grid_box(Vec3(-1.0, 0.0, 2.0), Vec3(0.5, 2.0, 2.5), 6);
  ASSERT_EQ(box.triangles.size(), 432u);
  ASSERT_NEAR(volume(box), 1.5 * 2.0 * 0.5, 1e-12);
  std::mt19937_64 rng(7);
  check_tree_against_brute_force(box, points_near_and_far(box, rng, 300));
  // Inside the box the distance is that to the nearest face.
  const MeshTree tree(box);
  const Vec3 p(-0.9, 1.0, 2.3);  // 0.1 from x = -1
  EXPECT_NEAR(tree.squared_distance(p), 0.01, 1e-14);
  int tri = -1;
  EXPECT_LE((tree.closest_point(p, &tri) - Vec3(-1.0, 1.0, 2.3)).norm(), 1e-12);
  EXPECT_NEAR(box.normal(tri).dot(Vec3(-1, 0, 0)), 1.0, 1e-12);
}

TEST(MeshTree, RejectsAnEmptyMesh) {
  TriMesh empty;
  empty.name = "nothing";
  EXPECT_THROW(MeshTree{empty}, wetsep::Error);
}

TEST(MeshTree, MovedTreeStillAnswers) {
  const TriMesh sphere = icosphere(1, 1.0, Vec3::Zero());
  MeshTree a(sphere);
  MeshTree b(std::move(a));
  const double d = b.squared_distance(Vec3(3, 0, 0));
  EXPECT_GE(d, 4.0);  // the polyhedron lies inside the unit sphere
  EXPECT_LT(d, 4.5);
  MeshTree c(box_mesh(Vec3::Zero(), Vec3::Ones()));
  c = std::move(b);
  EXPECT_DOUBLE_EQ(c.squared_distance(Vec3(3, 0, 0)), d);
}

namespace {

bool aabb_overlaps(const TriMesh& m, int t, const Vec3& lo, const Vec3& hi, double eps) {
  Vec3 tlo = corner(m, t, 0), thi = tlo;
  for (int k = 1; k < 3; ++k) {
    tlo = tlo.cwiseMin(corner(m, t, k));
    thi = thi.cwiseMax(corner(m, t, k));
  }
  for (int d = 0; d < 3; ++d)
    if (tlo[d] > hi[d] + eps || thi[d] < lo[d] - eps) return false;
  return true;
}

}  // namespace

TEST(MeshTree, TrianglesInBoxIsASupersetOfTrianglesWithinHalfSize) {
  const TriMesh sphere = icosphere(2, 1.0, Vec3(0.1, 0.2, -0.3));
  const TriMesh box = grid_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), 7);
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> half(0.01, 0.5);
  for (const TriMesh* mesh : {&sphere, &box}) {
    const MeshTree tree(*mesh);
    const int nt = static_cast<int>(mesh->triangles.size());
    long total = 0;
    for (int q = 0; q < 400; ++q) {
      const Vec3 c = random_vec(rng, -1.3, 1.3);
      const double h = half(rng);
      const Vec3 lo = c - Vec3::Constant(h), hi = c + Vec3::Constant(h);
      std::vector<int> out = {-7};  // appended to, not cleared
      tree.triangles_in_box(lo, hi, out);
      ASSERT_FALSE(out.empty());
      EXPECT_EQ(out.front(), -7);
      const std::set<int> got(out.begin() + 1, out.end());
      EXPECT_EQ(got.size(), out.size() - 1) << "duplicates";
      for (int t : got) {
        ASSERT_GE(t, 0);
        ASSERT_LT(t, nt);
        // Nothing whose bounding box is clear of the box.
        EXPECT_TRUE(aabb_overlaps(*mesh, t, lo, hi, 1e-6)) << "triangle " << t;
      }
      for (int t = 0; t < nt; ++t) {
        const double d2 =
            reference_sq_distance(c, corner(*mesh, t, 0), corner(*mesh, t, 1), corner(*mesh, t, 2));
        if (d2 <= h * h) {
          EXPECT_TRUE(got.count(t))
              << "triangle " << t << " at " << std::sqrt(d2) << " from the centre, half size " << h;
        }
      }
      total += static_cast<long>(got.size());
    }
    EXPECT_GT(total, 0);
  }
}

TEST(MeshTree, TrianglesInBoxTouchingAFlatPlateFindsIt) {
  // Boxes whose face lies exactly in the plate's plane (or is flat) must still find it.
  TriMesh plate;
  plate.vertices = {Vec3(-1, -1, 0), Vec3(1, -1, 0), Vec3(1, 1, 0), Vec3(-1, 1, 0)};
  plate.triangles = {{0, 1, 2}, {0, 2, 3}};
  const MeshTree tree(plate);
  std::vector<int> out;
  tree.triangles_in_box(Vec3(0.5, 0.1, 0.0), Vec3(0.7, 0.3, 1.0), out);  // over triangle 0 only
  EXPECT_EQ(std::count(out.begin(), out.end(), 0), 1);
  out.clear();
  tree.triangles_in_box(Vec3(-0.4, -0.5, -1.0), Vec3(0.4, 0.5, 0.0), out);
  EXPECT_EQ(out.size(), 2u);
  out.clear();
  tree.triangles_in_box(Vec3(0.5, 0.5, 0.0), Vec3(0.5, 0.5, 0.0), out);  // a point box
  EXPECT_GE(out.size(), 1u);
  out.clear();
  tree.triangles_in_box(Vec3(-0.5, -0.5, 0.01), Vec3(0.5, 0.5, 1.0), out);  // clear above
  EXPECT_TRUE(out.empty());
}

// ---------------------------------------------------------------------------------------------
// MeshWall rigid motion

namespace {

Mat3 rotation(const Vec3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

double ramp_integral(double t, double ramp) {
  t = std::max(t, 0.0);
  if (ramp > 0 && t < ramp) return 0.5 * t * t / ramp;
  return t - 0.5 * ramp;
}

double ramp_fraction(double t, double ramp) {
  t = std::max(t, 0.0);
  if (ramp > 0 && t < ramp) return t / ramp;
  return 1.0;
}

}  // namespace

TEST(MeshWallMotion, FixedWallIsTheIdentity) {
  const MeshWall wall("w", box_mesh(Vec3::Zero(), Vec3::Ones()), 3, WallMotion{});
  EXPECT_FALSE(wall.moving());
  EXPECT_EQ(wall.material(), 3);
  EXPECT_EQ(wall.name(), "w");
  const WallPose pose = wall.pose(5.0);
  const Vec3 p(0.3, -2.0, 7.0);
  EXPECT_EQ(pose.to_world(p), p);
  EXPECT_EQ(pose.to_reference(p), p);
  EXPECT_EQ(pose.velocity_at(p), Vec3::Zero());
  EXPECT_EQ(pose.max_speed(10.0), 0.0);
}

TEST(MeshWallMotion, RotationWithRampFollowsTheAnalyticAngle) {
  WallMotion motion;
  motion.kind = WallMotion::Kind::rotation;
  motion.axis = Vec3(0.0, 0.0, 1.0);
  motion.center = Vec3(1.0, 2.0, 3.0);
  motion.omega = 3.0;
  motion.ramp_time = 0.5;
  const MeshWall wall("drum", icosphere(1, 0.5, Vec3(1.2, 2.0, 3.0)), 0, motion);
  EXPECT_TRUE(wall.moving());
  const Vec3 c = motion.center;
  unsigned seed = 1;
  for (double t : {-0.1, 0.0, 0.1, 0.25, 0.4999, 0.5, 0.75, 2.0, 10.0}) {
    SCOPED_TRACE(t);
    const WallPose pose = wall.pose(t);
    const double tc = std::max(t, 0.0);
    const double angle = tc < 0.5 ? 3.0 * tc * tc / (2 * 0.5) : 3.0 * (tc - 0.25);
    const double rate = tc < 0.5 ? 3.0 * tc / 0.5 : 3.0;
    // The angle from how a reference direction is carried (axis z).
    const Vec3 e = pose.to_world(c + Vec3::UnitX()) - c;
    EXPECT_NEAR(std::remainder(std::atan2(e.y(), e.x()) - angle, 2 * kPi), 0.0, 1e-12);
    EXPECT_NEAR(e.z(), 0.0, 1e-12);
    EXPECT_NEAR(e.norm(), 1.0, 1e-12);
    // Points on the axis do not move.
    EXPECT_LE((pose.to_world(c + 0.7 * Vec3::UnitZ()) - (c + 0.7 * Vec3::UnitZ())).norm(), 1e-12);
    EXPECT_LE((pose.angular_velocity() - rate * Vec3::UnitZ()).norm(), 1e-12);
    std::mt19937_64 rng(seed++);
    for (int i = 0; i < 20; ++i) {
      const Vec3 p = random_vec(rng, -3.0, 3.0);
      const Vec3 w = pose.to_world(p);
      EXPECT_LE((w - (c + rotation(Vec3::UnitZ(), angle) * (p - c))).norm(), 1e-12);
      EXPECT_LE((pose.to_reference(w) - p).norm(), 1e-12);
      EXPECT_LE((pose.to_world(pose.to_reference(p)) - p).norm(), 1e-12);
      EXPECT_LE((pose.velocity_at(p) - (rate * Vec3::UnitZ()).cross(p - c)).norm(), 1e-12);
      const Vec3 d = random_unit(rng);
      EXPECT_LE((pose.direction_to_world(d) - rotation(Vec3::UnitZ(), angle) * d).norm(), 1e-12);
    }
  }
}

TEST(MeshWallMotion, RotationAboutATiltedAxisIsRigidAndConsistentWithItsVelocity) {
  WallMotion motion;
  motion.kind = WallMotion::Kind::rotation;
  motion.axis = Vec3(1.0, -2.0, 0.5);  // not normalised here: the wall must normalise it
  motion.center = Vec3(-0.5, 0.25, 2.0);
  motion.omega = -4.0;
  motion.ramp_time = 0.3;
  const TriMesh ref = icosphere(1, 0.3, Vec3(0.2, 0.1, 1.5));
  const MeshWall wall("tilted", ref, 0, motion);
  const Vec3 axis = motion.axis.normalized();
  std::mt19937_64 rng(31);
  for (double t : {0.05, 0.2, 0.3, 0.31, 1.7}) {
    SCOPED_TRACE(t);
    const WallPose pose = wall.pose(t);
    const double angle = motion.omega * ramp_integral(t, motion.ramp_time);
    const Vec3 omega = motion.omega * ramp_fraction(t, motion.ramp_time) * axis;
    EXPECT_LE((pose.angular_velocity() - omega).norm(), 1e-12);
    for (int i = 0; i < 20; ++i) {
      const Vec3 p = random_vec(rng, -2.0, 2.0);
      const Vec3 expected = motion.center + rotation(axis, angle) * (p - motion.center);
      EXPECT_LE((pose.to_world(p) - expected).norm(), 1e-12);
      EXPECT_LE((pose.to_reference(pose.to_world(p)) - p).norm(), 1e-12);
      EXPECT_LE((pose.velocity_at(p) - omega.cross(p - motion.center)).norm(), 1e-12);
    }
    // The velocity of a material point is the time derivative of its world position.
    const Vec3 p_ref = ref.vertices[3];
    const double dt = 1e-6;
    const Vec3 ahead = wall.pose(t + dt).to_world(p_ref);
    const Vec3 behind = wall.pose(t - dt).to_world(p_ref);
    const Vec3 numeric = (ahead - behind) / (2 * dt);
    EXPECT_LE((numeric - pose.velocity_at(pose.to_world(p_ref))).norm(), 1e-5);
    // Bounds follow the mesh; max_speed bounds the speed of every point within the radius.
    const auto world = wall.world_mesh(t);
    ASSERT_EQ(world.vertices.size(), ref.vertices.size());
    double fastest = 0.0, radius = 0.0;
    for (std::size_t v = 0; v < world.vertices.size(); ++v) {
      EXPECT_LE((world.vertices[v] - pose.to_world(ref.vertices[v])).norm(), 0.0);
      fastest = std::max(fastest, pose.velocity_at(world.vertices[v]).norm());
      radius = std::max(radius, (world.vertices[v] - motion.center).norm());
    }
    EXPECT_LE(fastest, pose.max_speed(radius) + 1e-12);
    const auto wb = wall.world_bounds(t), mb = world.bounds();
    EXPECT_EQ(wb.min, mb.min);
    EXPECT_EQ(wb.max, mb.max);
  }
}

TEST(MeshWallMotion, RotationWithoutRampStartsAtFullRate) {
  WallMotion motion;
  motion.kind = WallMotion::Kind::rotation;
  motion.axis = Vec3::UnitY();
  motion.omega = 2.0;
  const MeshWall wall("w", box_mesh(Vec3::Zero(), Vec3::Ones()), 0, motion);
  EXPECT_LE((wall.pose(0.0).angular_velocity() - 2.0 * Vec3::UnitY()).norm(), 1e-15);
  const WallPose pose = wall.pose(0.4);
  const Vec3 e = pose.to_world(Vec3::UnitZ());
  // About +y: z -> (sin a, 0, cos a).
  EXPECT_NEAR(e.x(), std::sin(0.8), 1e-12);
  EXPECT_NEAR(e.z(), std::cos(0.8), 1e-12);
}

TEST(MeshWallMotion, TranslationWithRampFollowsTheAnalyticShift) {
  WallMotion motion;
  motion.kind = WallMotion::Kind::translation;
  motion.velocity = Vec3(1.0, -2.0, 0.5);
  motion.ramp_time = 0.2;
  const TriMesh ref = box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const MeshWall wall("piston", ref, 0, motion);
  std::mt19937_64 rng(5);
  for (double t : {-1.0, 0.0, 0.05, 0.1999, 0.2, 0.6, 3.0}) {
    SCOPED_TRACE(t);
    const WallPose pose = wall.pose(t);
    const Vec3 shift = motion.velocity * ramp_integral(t, motion.ramp_time);
    const Vec3 vel = motion.velocity * ramp_fraction(t, motion.ramp_time);
    if (t >= 0 && t < 0.2) {
      EXPECT_LE((shift - motion.velocity * (t * t / (2 * 0.2))).norm(), 1e-15);
    } else if (t >= 0.2) {
      EXPECT_LE((shift - motion.velocity * (t - 0.1)).norm(), 1e-15);
    }
    EXPECT_LE(pose.angular_velocity().norm(), 0.0);
    EXPECT_NEAR(pose.max_speed(100.0), vel.norm(), 1e-12);
    for (int i = 0; i < 10; ++i) {
      const Vec3 p = random_vec(rng, -2.0, 2.0);
      EXPECT_LE((pose.to_world(p) - (p + shift)).norm(), 1e-12);
      EXPECT_LE((pose.to_reference(pose.to_world(p)) - p).norm(), 1e-12);
      EXPECT_LE((pose.velocity_at(p) - vel).norm(), 1e-12);
      const Vec3 d = random_unit(rng);
      EXPECT_LE((pose.direction_to_world(d) - d).norm(), 1e-15);
    }
    const auto b = wall.world_bounds(t);
    EXPECT_LE((b.min - shift).norm(), 1e-12);
    EXPECT_LE((b.max - (Vec3::Ones() + shift)).norm(), 1e-12);
    // Queries are made in the reference frame: the distance to the moved wall.
    const Vec3 q = Vec3(0.5, 0.5, 3.0) + shift;
    EXPECT_NEAR(wall.tree().squared_distance(pose.to_reference(q)), 4.0, 1e-12);
  }
  // Velocity is the derivative of the shift across the end of the ramp.
  for (double t : {0.1, 0.2, 0.5}) {
    const double dt = 1e-6;
    const Vec3 numeric =
        (wall.pose(t + dt).to_world(Vec3::Zero()) - wall.pose(t - dt).to_world(Vec3::Zero())) /
        (2 * dt);
    const WallPose now = wall.pose(t);
    EXPECT_LE((numeric - now.velocity_at(now.to_world(Vec3::Zero()))).norm(), 1e-5) << t;
  }
}

// A wall holds no time: its pose is a function of the time asked for alone, so the solids and
// the fluid may each place it at their own time without disturbing the other.
TEST(MeshWallMotion, APoseDependsOnTheTimeAlone) {
  WallMotion motion;
  motion.kind = WallMotion::Kind::rotation;
  motion.axis = Vec3(0.3, 1.0, -0.2);
  motion.center = Vec3(0.1, 0.0, 0.4);
  motion.omega = 1.5;
  motion.ramp_time = 0.25;
  const MeshWall wall("drum", icosphere(1, 0.5, Vec3::Zero()), 0, motion);
  const WallPose first = wall.pose(0.1);
  const WallPose other = wall.pose(7.3);  // another system's time in between
  const WallPose again = wall.pose(0.1);
  EXPECT_EQ(first.rot, again.rot);
  EXPECT_EQ(first.shift, again.shift);
  EXPECT_EQ(first.omega, again.omega);
  EXPECT_GT((other.rot - first.rot).norm(), 0.1) << "the two times must be apart";
  const Vec3 p(0.2, -0.1, 0.3);
  EXPECT_EQ(first.to_world(p), again.to_world(p));
  EXPECT_EQ(first.velocity_at(p), again.velocity_at(p));
}
