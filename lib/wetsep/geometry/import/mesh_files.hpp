// Mesh and CAD files: reading (assimp for mesh formats, mesh_import.cpp; OpenCASCADE for STEP
// and IGES, cad.cpp), writing, and the drum generator. The only layer that links assimp and
// OpenCASCADE (wetsep_geometry_import); the physics never does.
#pragma once

#include <string>
#include <vector>

#include "wetsep/geometry/mesh.hpp"

namespace wetsep {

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
  // The lifters as solids of their own that cross the shell (a cylinder), as a CAD assembly
  // exports them, instead of cut out of it: a test of the merge of crossing bodies.
  bool separate_lifters = false;
};
TriMesh make_drum(const DrumSpec& spec, const std::string& step_path,
                  const std::string& iges_path = "");

}  // namespace wetsep
