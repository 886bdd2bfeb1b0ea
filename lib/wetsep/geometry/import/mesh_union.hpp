// Walls made of several closed bodies that cross one another (a drum exported as its shell and
// each lifter as a solid of its own, an assembly of a CAD system): one surface for the fluid,
// the boundary of their union. The bodies are the mesh's edge-connected closed components
// (a hollow body's cavity is a component nested in it without crossing it); the outermost are
// turned for the side the water is on (those within another keep their orientation: a cavity's
// skin faces into it) and all are merged by CGAL's autorefinement (Polygon Mesh Processing:
// every crossing cut into the triangles, the patches inside another body's material removed, the
// rest stitched along the cuts).
#pragma once

#include <string>
#include <vector>

#include "wetsep/geometry/mesh.hpp"

namespace wetsep {

// Where the water is, for a mesh of several bodies.
enum class BodyWater {
  normals,  // on the side the triangles' normals point to (the material behind every face)
  outside,  // outside every body (the bodies are the material: a shell, baffles, lifters)
  inside,   // inside the largest body (the water's domain), outside the others within it
};

struct BodyMerge {
  int bodies = 0;                // edge-connected components
  int open_bodies = 0;           // of them, those with border or non-manifold edges
  int crossing_bodies = 0;       // those that cross another body
  long long crossing_pairs = 0;  // pairs of triangles of different bodies that cross
  int reoriented_bodies = 0;     // turned inside out for the side of the water
  bool merged = false;           // the mesh is now the boundary of the union
  std::size_t triangles_before = 0, triangles_after = 0;
  // What stopped the merge (empty when it was done or not needed): a sentence naming the body
  // and where it is.
  std::string problem;
};

// How the bodies of `mesh` cross (pairs of triangles of different components), without changing
// it.
BodyMerge inspect_bodies(const TriMesh& mesh);

// Merge the bodies of `mesh` that cross into their union, in place, with the normals towards the
// water (`water`). Nothing is changed where no two bodies cross, or where a crossing body is open
// (merged = false, problem says which). Throws Error if the autorefinement leaves crossings.
BodyMerge merge_crossing_bodies(TriMesh& mesh, BodyWater water);

}  // namespace wetsep
