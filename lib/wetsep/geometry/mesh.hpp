// Triangle meshes for walls: plain data and simple helpers (reading and writing mesh and CAD
// files: geometry/import/mesh_files.hpp).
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
  // Enclosed volume by the divergence theorem (positive when a closed surface's normals point
  // out of it; meaningless for an open one).
  double signed_volume() const;
  Vec3 normal(int t) const;  // unit normal by the right-hand rule of the vertex order
};

// A path's extension in lower case, with the dot ("" when it has none).
std::string lower_extension(const std::string& path);
// STEP (.step, .stp) or IGES (.iges, .igs), by extension.
bool is_cad_file(const std::string& path);

// x -> translate + R(axis, angle) * (scale * x)
void transform_mesh(TriMesh& mesh, double scale, const Vec3& axis, double angle,
                    const Vec3& translate);

// Merge vertices closer than `tolerance` (absolute); drops triangles that become degenerate.
void weld_vertices(TriMesh& mesh, double tolerance);

// Binary STL writer (tests, generators). Throws Error when the file cannot be written.
void write_stl(const TriMesh& mesh, const std::string& path);

}  // namespace wetsep
