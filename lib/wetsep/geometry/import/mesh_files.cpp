#include "wetsep/geometry/import/mesh_files.hpp"

#include <filesystem>

#include "wetsep/core/error.hpp"

namespace wetsep {

TriMesh read_mesh_file_merged(const std::string& path, const MeshReadOptions& options,
                              const std::string& part) {
  auto parts = read_mesh_file(path, options);
  if (!part.empty()) {
    std::string names;
    for (auto& p : parts) {
      if (p.name == part) return std::move(p);
      names += (names.empty() ? "" : ", ") + ("'" + p.name + "'");
    }
    throw InputError(path, 0, 0, "", "no part named '" + part + "'; the file's parts are " + names);
  }
  TriMesh all;
  all.name = parts.size() == 1 ? parts.front().name : std::filesystem::path(path).stem().string();
  for (const auto& p : parts) {
    const int offset = static_cast<int>(all.vertices.size());
    all.vertices.insert(all.vertices.end(), p.vertices.begin(), p.vertices.end());
    for (const auto& t : p.triangles)
      all.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
  const Box b = all.bounds();
  weld_vertices(all, 1e-9 * (b.max - b.min).norm());
  return all;
}

}  // namespace wetsep
