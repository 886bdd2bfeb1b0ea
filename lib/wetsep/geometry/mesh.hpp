// Triangle meshes for walls: plain data, import (assimp, mesh_import.cpp) and simple helpers.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep {

// An indexed triangle surface. Vertices shared by triangles are welded on import, so edges and
// vertices are shared by index (the wall contact uses that to count one contact per patch).
struct TriMesh {
  std::string name;
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;

  Box bounds() const;
  double area() const;
  Vec3 normal(int t) const;  // unit normal by the right-hand rule of the vertex order
};

// Read every mesh of a file through assimp (STL ascii/binary, OBJ, PLY, glTF 2, 3MF, DAE, ...),
// applying node transforms. A file with several meshes or nodes gives several TriMesh, named
// after the node (or mesh). Throws InputError naming the file when it cannot be read or holds no
// triangles.
std::vector<TriMesh> read_mesh_file(const std::string& path);

// All meshes of a file as one surface (vertices welded across parts).
TriMesh read_mesh_file_merged(const std::string& path);

// x -> translate + R(axis, angle) * (scale * x)
void transform_mesh(TriMesh& mesh, double scale, const Vec3& axis, double angle,
                    const Vec3& translate);

// Merge vertices closer than `tolerance` (absolute); drops triangles that become degenerate.
void weld_vertices(TriMesh& mesh, double tolerance);

// Binary STL writer (tests, generators). Throws Error when the file cannot be written.
void write_stl(const TriMesh& mesh, const std::string& path);

}  // namespace wetsep
