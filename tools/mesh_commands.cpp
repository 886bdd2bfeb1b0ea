#include "mesh_commands.hpp"

#include <cstdio>
#include <iostream>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/import/mesh_union.hpp"
#include "wetsep/geometry/mesh.hpp"

namespace wetsep::cli {

int mesh_info(const MeshInfoArgs& a) {
  double scale = a.scale;
  if (!a.units.empty()) {
    if (a.units == "mm")
      scale = 0.001;
    else if (a.units == "cm")
      scale = 0.01;
    else if (a.units == "in")
      scale = 0.0254;
    else if (a.units == "m")
      scale = 1.0;
    else
      throw InputError("", 0, 0, "--units", "expected m, mm, cm or in");
  }
  MeshReadOptions opt;
  opt.tolerance = a.tolerance;
  std::vector<TriMesh> parts = read_mesh_file(a.file, opt);
  if (!a.part.empty()) parts = {read_mesh_file_merged(a.file, opt, a.part)};
  std::printf("%s: %zu part%s%s\n", a.file.c_str(), parts.size(), parts.size() == 1 ? "" : "s",
              is_cad_file(a.file) ? " (CAD, tessellated; lengths converted to metres)" : "");
  // The wall a run makes: every part as one surface (or the one asked for).
  TriMesh whole = parts.size() == 1 ? parts.front() : read_mesh_file_merged(a.file, opt, a.part);
  if (parts.size() > 1) whole.name = "all " + std::to_string(parts.size()) + " parts, as one wall";
  for (TriMesh& m : parts) {
    if (scale != 1.0) transform_mesh(m, scale, Vec3::UnitZ(), 0.0, Vec3::Zero());
    if (a.weld > 0.0) weld_vertices(m, a.weld);
    const std::size_t raw = m.triangles.size();
    const MeshCheck c = check_and_repair(m, true);
    std::printf("\npart '%s'\n", m.name.c_str());
    std::printf("  triangles      %zu (read %zu), vertices %zu, components %d\n", c.triangles, raw,
                c.vertices, c.components);
    std::printf("  bounding box   [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g] m\n", c.bounds.min.x(),
                c.bounds.min.y(), c.bounds.min.z(), c.bounds.max.x(), c.bounds.max.y(),
                c.bounds.max.z());
    const Vec3 size = c.bounds.max - c.bounds.min;
    std::printf("  size           %.6g x %.6g x %.6g m\n", size.x(), size.y(), size.z());
    std::printf("  area           %.6g m^2\n", c.area);
    if (c.closed() && c.orientable)
      std::printf("  volume         %.6g m^3 (normals point %s)\n", std::abs(c.volume),
                  c.volume > 0 ? "out" : "in");
    std::printf("  closed         %s (%lld border edges)\n", c.closed() ? "yes" : "no",
                c.border_edges);
    std::printf("  non-manifold   %lld edges\n", c.non_manifold_edges);
    std::printf("  orientation    %s%s\n", c.orientable ? "consistent" : "inconsistent",
                c.reoriented
                    ? (" after flipping " + std::to_string(c.reoriented) + " triangles").c_str()
                    : "");
    std::printf("  degenerate     %lld removed, duplicates %lld removed\n", c.degenerate_removed,
                c.duplicates_removed);
    std::printf("  self-crossing  %lld pairs of triangles\n", c.self_intersections);
    const auto errors = c.errors(a.fluid);
    for (const auto& w : c.warnings(a.fluid)) std::printf("  warning: %s\n", w.c_str());
    for (const auto& e : errors) std::printf("  error: %s\n", e.c_str());
    std::printf("  verdict        %s\n", errors.empty()
                                             ? "fit for a wall (DEM contact and fluid boundary)"
                                             : "not fit for a wall");
  }
  // As a run's wall: welded, its crossing bodies merged into their union for the fluid.
  if (scale != 1.0) transform_mesh(whole, scale, Vec3::UnitZ(), 0.0, Vec3::Zero());
  if (a.weld > 0.0) weld_vertices(whole, a.weld);
  check_and_repair(whole, false);
  const BodyMerge found = inspect_bodies(whole);
  std::printf(
      "\nas a wall of a run (%s, fluid_side = %s%s)\n",
      parts.size() > 1 ? whole.name.c_str() : "the part", a.fluid_side.c_str(),
      a.weld > 0.0 ? (", vertices welded within " + std::to_string(a.weld) + " m").c_str() : "");
  std::printf(
      "  bodies         %d (%d open), %d of them crossing another (%lld pairs of "
      "triangles)\n",
      found.bodies, found.open_bodies, found.crossing_bodies, found.crossing_pairs);
  TriMesh wall = whole;
  if (found.crossing_pairs > 0) {
    const BodyWater water = a.fluid_side == "inside"    ? BodyWater::inside
                            : a.fluid_side == "outside" ? BodyWater::outside
                                                        : BodyWater::normals;
    const BodyMerge m = merge_crossing_bodies(wall, water);
    if (m.merged)
      std::printf(
          "  repair         the crossing bodies merged into their union for the fluid "
          "(%d turned for the water's side): %zu triangles, was %zu\n",
          m.reoriented_bodies, m.triangles_after, m.triangles_before);
    else
      std::printf("  repair         not possible: %s\n", m.problem.c_str());
  }
  const MeshCheck c = check_and_repair(wall, true);
  if (c.closed() && c.orientable)
    std::printf("  volume         %.6g m^3 (normals point %s), closed, %lld self-crossing pairs\n",
                std::abs(c.volume), c.volume > 0 ? "out" : "in", c.self_intersections);
  else
    std::printf(
        "  closed         no (%lld border edges, %lld non-manifold), %lld self-crossing "
        "pairs\n",
        c.border_edges, c.non_manifold_edges, c.self_intersections);
  const auto errors = c.errors(a.fluid);
  for (const auto& e : errors) std::printf("  error: %s\n", e.c_str());
  std::printf("  verdict        %s\n", errors.empty()
                                           ? "fit for a wall (DEM contact and fluid boundary)"
                                           : "not fit for a wall");
  if (!a.repair.empty()) {
    wall.name = whole.name;
    write_mesh_file(wall, a.repair);
    std::printf("wrote %s (%zu triangles)\n", a.repair.c_str(), wall.triangles.size());
  }
  return errors.empty() ? 0 : 1;
}

int make_drum(const MakeDrumArgs& a) {
  if (a.step.empty() && a.iges.empty() && a.stl.empty())
    throw InputError("", 0, 0, "--step", "give at least one of --step, --iges, --stl");
  DrumSpec d;
  d.diameter = a.diameter;
  d.depth = a.depth;
  d.lifters = a.lifters;
  d.lifter_height = a.lifter_height;
  d.lifter_width = a.lifter_width;
  d.tolerance = a.tolerance;
  d.separate_lifters = a.separate_lifters;
  const TriMesh m = make_drum(d, a.step, a.iges);
  if (!a.stl.empty()) write_stl(m, a.stl);
  std::printf(
      "drum %.4g m x %.4g m deep, %d lifters %.4g x %.4g m: %zu triangles, area %.6g m^2, "
      "volume %.6g m^3\n",
      d.diameter, d.depth, d.lifters, d.lifter_height, d.lifter_width, m.triangles.size(), m.area(),
      m.signed_volume());
  for (const auto* p : {&a.step, &a.iges, &a.stl})
    if (!p->empty()) std::printf("wrote %s\n", p->c_str());
  return 0;
}

}  // namespace wetsep::cli
