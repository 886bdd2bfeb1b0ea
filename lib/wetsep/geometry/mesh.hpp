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
  // Enclosed volume by the divergence theorem (positive when a closed surface's normals point
  // out of it; meaningless for an open one).
  double signed_volume() const;
  Vec3 normal(int t) const;  // unit normal by the right-hand rule of the vertex order
};

struct MeshReadOptions {
  // STEP / IGES: largest distance of the triangles from the true surface, in metres; 0 = 0.1 % of
  // the shape's size. Mesh formats are read as they are.
  double tolerance = 0.0;
  double angular_tolerance = 0.35;  // rad, largest angle between neighbouring facets (CAD)
};

// The file formats read_mesh_file knows, by extension (lower case, with the dot).
const std::vector<std::string>& mesh_file_extensions();

// Read every part of a mesh or CAD file. Mesh formats go through assimp (STL ascii/binary, OBJ,
// PLY, glTF 2, 3MF, DAE), applying node transforms: a file with several meshes or nodes gives
// several TriMesh, named after the node (or mesh). STEP and IGES go through OpenCASCADE
// (read_cad_file), one part per solid, in metres. Throws InputError naming the file and the problem
// when it is missing, empty, truncated, of an unknown format, holds a non-finite coordinate or
// no triangles.
std::vector<TriMesh> read_mesh_file(const std::string& path, const MeshReadOptions& options = {});

// One part of a file by name (`part` empty: all parts as one surface, vertices welded across
// parts). An unknown part is an InputError that lists the file's parts.
TriMesh read_mesh_file_merged(const std::string& path, const MeshReadOptions& options = {},
                              const std::string& part = "");

// A path's extension in lower case, with the dot ("" when it has none).
std::string lower_extension(const std::string& path);
// STEP (.step, .stp) or IGES (.iges, .igs), by extension.
bool is_cad_file(const std::string& path);
// STEP / IGES through OpenCASCADE (cad.cpp): tessellated to options.tolerance, lengths converted
// from the file's own unit to metres, normals out of each solid.
std::vector<TriMesh> read_cad_file(const std::string& path, const MeshReadOptions& options);

// Write meshes in the format the extension names (stl, obj, ply, gltf, glb, 3mf, dae) through
// assimp, one named node per mesh (STL and PLY hold one surface). Throws Error when the format is
// unknown or the file cannot be written.
void write_mesh_file(const std::vector<TriMesh>& parts, const std::string& path);
inline void write_mesh_file(const TriMesh& mesh, const std::string& path) {
  write_mesh_file(std::vector<TriMesh>{mesh}, path);
}

// A drum with lifters as a CAD solid (cad.cpp): the water's domain inside a cylinder about the y
// axis through the origin (y from -depth/2 to depth/2), with `lifters` bars of height x width
// (radial x tangential) along the wall over the full depth, evenly spaced, the first at the bottom
// (-z). Writes it as STEP (in millimetres) and IGES where the paths are not empty and returns its
// tessellation to `tolerance` (m), normals out of the water.
struct DrumSpec {
  double diameter = 0.2, depth = 0.05;  // m
  int lifters = 4;
  double lifter_height = 0.012, lifter_width = 0.006;  // m
  double tolerance = 1e-4;                             // m, chord deviation of the tessellation
};
TriMesh make_drum(const DrumSpec& spec, const std::string& step_path,
                  const std::string& iges_path = "");

// x -> translate + R(axis, angle) * (scale * x)
void transform_mesh(TriMesh& mesh, double scale, const Vec3& axis, double angle,
                    const Vec3& translate);

// Merge vertices closer than `tolerance` (absolute); drops triangles that become degenerate.
void weld_vertices(TriMesh& mesh, double tolerance);

// Binary STL writer (tests, generators). Throws Error when the file cannot be written.
void write_stl(const TriMesh& mesh, const std::string& path);

}  // namespace wetsep
