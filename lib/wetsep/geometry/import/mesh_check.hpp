// Checks of a wall mesh before a run, and the repairs that are unambiguous: what the DEM contact
// and the fluid boundary need from a surface (every edge shared by at most two triangles,
// consistent orientation, no self-intersection), what they tolerate (open borders), and what is
// removed with a warning (degenerate and duplicate triangles). `wetsep mesh-info` prints it.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "wetsep/geometry/mesh.hpp"

namespace wetsep {

struct MeshCheck {
  std::size_t triangles = 0, vertices = 0;  // after the repairs
  Box bounds;
  double area = 0.0;
  double volume = 0.0;         // enclosed volume when closed (positive: normals point out), else 0
  int components = 0;          // edge-connected pieces
  long long border_edges = 0;  // edges of one triangle: the mesh is open
  long long non_manifold_edges = 0;  // edges of three or more triangles
  long long degenerate_removed = 0;  // zero-area triangles dropped
  long long duplicates_removed = 0;  // triangles on the same three vertices as another, dropped
  long long reoriented = 0;          // triangles flipped to agree with their neighbours
  long long self_intersections = 0;  // pairs of triangles that cross (not counting shared edges)
  std::array<int, 2> first_crossing{-1, -1};  // the first such pair (triangle indices)
  Vec3 first_crossing_at = Vec3::Zero();      // the centroid of its first triangle
  bool orientable = true;                     // every component could be oriented consistently
  bool closed() const { return border_edges == 0 && non_manifold_edges == 0; }

  // What makes the mesh unusable for a wall (`fluid`: also as a fluid boundary), and what only
  // deserves a warning. Plain sentences, without the file name.
  std::vector<std::string> errors(bool fluid) const;
  std::vector<std::string> warnings(bool fluid) const;
};

// Check `mesh` and repair it in place: drop degenerate and duplicate triangles, orient each
// component consistently (keeping the orientation of the larger share of its area).
// `self_intersections` = false skips the (slower) crossing test.
MeshCheck check_and_repair(TriMesh& mesh, bool self_intersections = true);

// Pairs of triangles of `mesh` that cross each other (CGAL's exact predicates). Triangles that
// share an edge count only when they fold onto each other; triangles that share a vertex count
// when they meet anywhere else.
long long count_self_intersections(const TriMesh& mesh);
// The same pairs, each as (lower triangle index, higher).
std::vector<std::array<int, 2>> self_intersecting_pairs(const TriMesh& mesh);

// Flip every triangle (normals to the other side).
void flip_normals(TriMesh& mesh);

}  // namespace wetsep
