// Closed bodies that cross one another merged into their union (geometry/import/mesh_union.hpp):
// boxes whose union, intersection with a water domain and cavities have exact volumes; a drum
// whose lifters are boxes of their own crossing its shell (the water's domain minus the lifters,
// against the integral of the cut); an open body that crosses another is refused, naming it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/meshes.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/import/mesh_union.hpp"
#include "wetsep/geometry/mesh.hpp"

using namespace wetsep;
using wetsep::test::box_mesh;

namespace {

void append(TriMesh& to, const TriMesh& from, bool flip = false) {
  const int base = static_cast<int>(to.vertices.size());
  to.vertices.insert(to.vertices.end(), from.vertices.begin(), from.vertices.end());
  for (auto t : from.triangles) {
    if (flip) std::swap(t[1], t[2]);
    to.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
}

// The merged mesh is a wall: closed, consistently oriented, no crossing left.
MeshCheck expect_clean(TriMesh& m) {
  const MeshCheck c = check_and_repair(m, true);
  EXPECT_TRUE(c.closed()) << c.border_edges << " border edges, " << c.non_manifold_edges
                          << " non-manifold";
  EXPECT_TRUE(c.orientable);
  EXPECT_EQ(c.self_intersections, 0);
  EXPECT_EQ(c.reoriented, 0) << "the merge left triangles turned against their neighbours";
  return c;
}

}  // namespace

TEST(MeshUnion, CrossingBoxesOfMaterialBecomeTheBoundaryOfTheirUnion) {
  // Three boxes of material in a chain, each crossing the next: 8 + 8 - 4 + 8 - 4 = 16 m^3. The
  // first and the third touch in the plane x = 2 inside the second (three faces through one
  // line), which CGAL does not refine at once: the bodies are merged one by one.
  TriMesh m;
  append(m, box_mesh({0, 0, 0}, {2, 2, 2}));
  append(m, box_mesh({1, 0, 0}, {3, 2, 2}), true);  // (turned inside out: outside turns it back)
  append(m, box_mesh({2, 0, 0}, {4, 2, 2}));
  const BodyMerge found = inspect_bodies(m);
  EXPECT_EQ(found.bodies, 3);
  EXPECT_EQ(found.crossing_bodies, 3);
  EXPECT_GT(found.crossing_pairs, 0);
  const BodyMerge r = merge_crossing_bodies(m, BodyWater::outside);
  ASSERT_TRUE(r.merged) << r.problem;
  EXPECT_EQ(r.reoriented_bodies, 1);
  const MeshCheck c = expect_clean(m);
  std::printf("union of three boxes: volume %.12g m^3 (exact 16), %zu triangles\n", c.volume,
              c.triangles);
  EXPECT_NEAR(c.volume, 16.0, 1e-9);  // normals out of the material
  EXPECT_EQ(c.components, 1);
}

TEST(MeshUnion, InsideTheWaterIsTheLargestBodyLessTheBodiesThatCrossIt) {
  // A tank [0, 4]^3 (the water's domain) and a bar of material through its top, half in it:
  // water 64 - 1 = 63 m^3, normals into the water (negative volume).
  TriMesh m;
  append(m, box_mesh({0, 0, 0}, {4, 4, 4}));
  append(m, box_mesh({1, 1, 3}, {2, 2, 5}));
  const BodyMerge r = merge_crossing_bodies(m, BodyWater::inside);
  ASSERT_TRUE(r.merged) << r.problem;
  const MeshCheck c = expect_clean(m);
  std::printf("tank less a bar: water %.12g m^3 (exact 63)\n", -c.volume);
  EXPECT_NEAR(c.volume, -63.0, 1e-9);
  // The same with the normals given towards the water (the tank's into it, the bar's out).
  TriMesh n;
  append(n, box_mesh({0, 0, 0}, {4, 4, 4}), true);
  append(n, box_mesh({1, 1, 3}, {2, 2, 5}));
  ASSERT_TRUE(merge_crossing_bodies(n, BodyWater::normals).merged);
  EXPECT_NEAR(expect_clean(n).volume, -63.0, 1e-9);
}

TEST(MeshUnion, AHollowShellKeepsItsCavityAndABaffleCrossingIntoItStaysMaterial) {
  // A shell: [0, 4]^3 (given inside out) around a cavity [1, 3]^3 (its skin facing into it),
  // and a baffle [1.5, 2.5]^2 x [0.5, 2] from the shell's floor into the cavity: material
  // 64 - 8 + 1 = 57.
  TriMesh m;
  append(m, box_mesh({0, 0, 0}, {4, 4, 4}), true);
  append(m, box_mesh({1, 1, 1}, {3, 3, 3}), true);
  append(m, box_mesh({1.5, 1.5, 0.5}, {2.5, 2.5, 2}));
  const BodyMerge r = merge_crossing_bodies(m, BodyWater::outside);
  ASSERT_TRUE(r.merged) << r.problem;
  EXPECT_EQ(r.reoriented_bodies, 1);
  const MeshCheck c = expect_clean(m);
  std::printf("shell with a baffle into its cavity: material %.12g m^3 (exact 57), %d components\n",
              c.volume, c.components);
  EXPECT_NEAR(c.volume, 57.0, 1e-9);
  EXPECT_EQ(c.components, 2);  // the outer skin and the cavity's
}

TEST(MeshUnion, ADrumWhoseLiftersAreBodiesOfTheirOwnLosesTheLiftersFromItsWater) {
  // The drum of cases/drum_separation.toml with its 4 lifters (12 x 6 mm) as boxes of their own
  // that cross the shell (make_drum's separate_lifters, as a CAD assembly exports them).
  DrumSpec d;
  d.tolerance = 1e-4;
  DrumSpec plain = d;
  plain.lifters = 0;
  const TriMesh shell = make_drum(plain, "");
  d.separate_lifters = true;
  TriMesh m = make_drum(d, "");
  const BodyMerge found = inspect_bodies(m);
  EXPECT_EQ(found.bodies, 5);
  EXPECT_EQ(found.crossing_bodies, 5);
  const BodyMerge r = merge_crossing_bodies(m, BodyWater::inside);
  ASSERT_TRUE(r.merged) << r.problem;
  const MeshCheck c = expect_clean(m);
  // Each lifter takes from the water the part of its bar inside the circle of radius R:
  // depth * integral over |x| < w/2 of (sqrt(R^2 - x^2) - (R - h)) dx.
  const double R = 0.5 * d.diameter, w = d.lifter_width, h = d.lifter_height;
  const double x = 0.5 * w;
  const double chord = x * std::sqrt(R * R - x * x) + R * R * std::asin(x / R);  // int_-x^x sqrt
  const double lifter = d.depth * (chord - w * (R - h));
  const double expected = shell.signed_volume() - d.lifters * lifter;
  const double water = -c.volume;
  std::printf(
      "drum with separate lifters: water %.9g m^3, expected %.9g (shell %.9g less 4 x "
      "%.6g): off by %.3g %% of the lifters' volume\n",
      water, expected, shell.signed_volume(), lifter,
      100.0 * (water - expected) / (d.lifters * lifter));
  // (The tessellation's chord tolerance of 0.1 mm moves the shell across a lifter's 6 mm width
  // and 50 mm depth by up to 1e-4 x 0.006 x 0.05 = 3e-8 m^3 each, 0.8 % of a lifter's 3.6e-6;
  // the tolerance is twice that.)
  EXPECT_NEAR(water, expected, 0.02 * d.lifters * lifter);
  EXPECT_EQ(c.components, 1);
}

TEST(MeshUnion, AnOpenBodyThatCrossesAnotherIsRefusedWithWhereItIs) {
  TriMesh m;
  append(m, box_mesh({0, 0, 0}, {2, 2, 2}));
  TriMesh open = box_mesh({1, 1, 1}, {3, 3, 3});
  open.triangles.pop_back();  // a hole
  append(m, open);
  const TriMesh before = m;
  const BodyMerge r = merge_crossing_bodies(m, BodyWater::outside);
  EXPECT_FALSE(r.merged);
  EXPECT_NE(r.problem.find("open"), std::string::npos) << r.problem;
  EXPECT_NE(r.problem.find("triangle"), std::string::npos) << r.problem;
  EXPECT_EQ(m.triangles.size(), before.triangles.size()) << "the mesh was changed";
  std::printf("open body: %s\n", r.problem.c_str());
}
