// `wetsep mesh-info` (what a wall mesh is, and whether it is fit for a run) and
// `wetsep make-drum` (the drum with lifters as STEP, IGES and STL).
#pragma once

#include <string>

namespace wetsep::cli {

struct MeshInfoArgs {
  std::string file, part;
  double scale = 1.0;
  std::string units;       // mm, cm, in, m: sets the scale
  double tolerance = 0.0;  // STEP / IGES tessellation tolerance (m)
  bool fluid = true;       // judge it as a fluid boundary too
  double weld = 0.0;  // vertices closer than this (m) are merged first (a wall's weld_tolerance)
  std::string fluid_side = "normals";  // where the water is (a wall's fluid_side)
  std::string repair;                  // write the repaired wall here
};
// Prints, per part: triangles, vertices, bounding box, area, volume, the checks and the verdict;
// then the file as one wall of a run (every part, or the --part): its bodies, whether they cross
// and what a run does about it (their union for the fluid), with --repair the result written.
// Exit 0 when the wall a run would make is fit for a fluid wall, 1 when not (errors listed); an
// unreadable file is an InputError (exit 2).
int mesh_info(const MeshInfoArgs& args);

struct MakeDrumArgs {
  double diameter = 0.2, depth = 0.05, lifter_height = 0.012, lifter_width = 0.006;
  int lifters = 4;
  double tolerance = 1e-4;
  bool separate_lifters = false;
  std::string step, iges, stl;
};
int make_drum(const MakeDrumArgs& args);

}  // namespace wetsep::cli
