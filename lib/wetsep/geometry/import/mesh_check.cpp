#include "wetsep/geometry/import/mesh_check.hpp"

#include <algorithm>
#include <cstdint>
#include <map>
#include <queue>
#include <sstream>
#include <unordered_map>

#include "wetsep/geometry/mesh_tree.hpp"

namespace wetsep {

namespace {

std::uint64_t edge_key(int a, int b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return lo << 32 | hi;
}

// Does triangle t traverse the edge a -> b in this direction?
bool traverses(const std::array<int, 3>& t, int a, int b) {
  for (int k = 0; k < 3; ++k)
    if (t[k] == a && t[(k + 1) % 3] == b) return true;
  return false;
}

}  // namespace

void flip_normals(TriMesh& mesh) {
  for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
}

MeshCheck check_and_repair(TriMesh& mesh, bool self_intersections) {
  MeshCheck c;
  // Degenerate triangles: area below a tiny fraction of the squared size (welding already dropped
  // those with repeated vertices).
  {
    const Box b = mesh.bounds();
    const double size = (b.max - b.min).norm();
    const double tiny = 1e-14 * size * size;
    std::vector<std::array<int, 3>> kept;
    kept.reserve(mesh.triangles.size());
    std::map<std::array<int, 3>, int> seen;
    for (const auto& t : mesh.triangles) {
      const Vec3& a = mesh.vertices[t[0]];
      const double area2 = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
      if (!(area2 > tiny)) {
        ++c.degenerate_removed;
        continue;
      }
      std::array<int, 3> key = t;
      std::sort(key.begin(), key.end());
      if (!seen.emplace(key, 1).second) {
        ++c.duplicates_removed;
        continue;
      }
      kept.push_back(t);
    }
    mesh.triangles = std::move(kept);
  }
  // Drop vertices no triangle uses.
  {
    std::vector<int> remap(mesh.vertices.size(), -1);
    std::vector<Vec3> used;
    for (auto& t : mesh.triangles)
      for (int& v : t) {
        if (remap[v] < 0) {
          remap[v] = static_cast<int>(used.size());
          used.push_back(mesh.vertices[v]);
        }
        v = remap[v];
      }
    mesh.vertices = std::move(used);
  }
  const std::size_t nt = mesh.triangles.size();
  // Edge -> incident triangles.
  std::unordered_map<std::uint64_t, std::vector<int>> edges;
  edges.reserve(3 * nt);
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      edges[edge_key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3])].push_back(
          static_cast<int>(t));
  for (const auto& [key, tris] : edges) {
    if (tris.size() == 1) ++c.border_edges;
    if (tris.size() > 2) ++c.non_manifold_edges;
  }
  // Orient each component by a breadth-first walk over manifold edges: a neighbour must traverse
  // the shared edge the other way. Keep the orientation that most of the component's area has.
  std::vector<int> comp(nt, -1);
  std::vector<char> flip(nt, 0);
  std::vector<double> area(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tr = mesh.triangles[t];
    area[t] = 0.5 * (mesh.vertices[tr[1]] - mesh.vertices[tr[0]])
                        .cross(mesh.vertices[tr[2]] - mesh.vertices[tr[0]])
                        .norm();
  }
  for (std::size_t seed = 0; seed < nt; ++seed) {
    if (comp[seed] >= 0) continue;
    const int id = c.components++;
    std::vector<int> members;
    std::queue<int> q;
    comp[seed] = id;
    q.push(static_cast<int>(seed));
    while (!q.empty()) {
      const int t = q.front();
      q.pop();
      members.push_back(t);
      const auto& tr = mesh.triangles[t];
      for (int k = 0; k < 3; ++k) {
        // The edge as t traverses it after its own flip.
        int a = tr[k], b = tr[(k + 1) % 3];
        if (flip[t]) std::swap(a, b);
        const auto& inc = edges[edge_key(a, b)];
        if (inc.size() != 2) continue;
        const int u = inc[0] == t ? inc[1] : inc[0];
        // u must traverse b -> a (after its flip).
        const bool u_flip = traverses(mesh.triangles[u], a, b);
        if (comp[u] < 0) {
          comp[u] = id;
          flip[u] = u_flip;
          q.push(u);
        } else if (comp[u] == id && static_cast<bool>(flip[u]) != u_flip) {
          c.orientable = false;
        }
      }
    }
    double flipped = 0.0, total = 0.0;
    for (int t : members) {
      total += area[t];
      if (flip[t]) flipped += area[t];
    }
    const bool invert = flipped > 0.5 * total;  // most of it was the other way round
    for (int t : members) {
      const bool f = static_cast<bool>(flip[t]) != invert;
      if (f) {
        std::swap(mesh.triangles[t][1], mesh.triangles[t][2]);
        ++c.reoriented;
      }
    }
  }
  if (!c.orientable) c.reoriented = 0;  // the repair is ambiguous: report, do not count it
  c.triangles = nt;
  c.vertices = mesh.vertices.size();
  c.bounds = mesh.bounds();
  c.area = mesh.area();
  if (c.closed() && c.orientable) c.volume = mesh.signed_volume();
  if (self_intersections && nt > 0) {
    const std::vector<std::array<int, 2>> pairs = self_intersecting_pairs(mesh);
    c.self_intersections = static_cast<long long>(pairs.size());
    if (!pairs.empty()) {
      c.first_crossing = pairs.front();
      const auto& t = mesh.triangles[pairs.front()[0]];
      c.first_crossing_at = (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0;
    }
  }
  return c;
}

std::vector<std::string> MeshCheck::errors(bool fluid) const {
  std::vector<std::string> e;
  if (triangles == 0) e.push_back("no triangles are left after removing degenerate ones");
  if (non_manifold_edges > 0)
    e.push_back(std::to_string(non_manifold_edges) +
                " non-manifold edges (shared by three or more triangles): a wall surface must "
                "have at most two triangles on each edge");
  if (fluid && !orientable)
    e.push_back(
        "the triangles cannot be oriented consistently (a one-sided surface): the fluid "
        "boundary needs to know which side is water");
  if (fluid && self_intersections > 0) {
    std::ostringstream m;
    m << self_intersections << " pairs of triangles cross each other (the first: triangles "
      << first_crossing[0] << " and " << first_crossing[1] << ", at (" << first_crossing_at.x()
      << ", " << first_crossing_at.y() << ", " << first_crossing_at.z()
      << ") m): the fluid boundary cannot tell the water side there";
    e.push_back(m.str());
  }
  return e;
}

std::vector<std::string> MeshCheck::warnings(bool fluid) const {
  std::vector<std::string> w;
  if (degenerate_removed > 0)
    w.push_back(std::to_string(degenerate_removed) + " degenerate (zero-area) triangles removed");
  if (duplicates_removed > 0)
    w.push_back(std::to_string(duplicates_removed) + " duplicate triangles removed");
  if (reoriented > 0)
    w.push_back(std::to_string(reoriented) +
                " triangles flipped to agree with their neighbours' orientation");
  if (!fluid && !orientable) w.push_back("the triangles cannot be oriented consistently");
  if (!fluid && self_intersections > 0)
    w.push_back(std::to_string(self_intersections) + " pairs of triangles cross each other");
  return w;
}

}  // namespace wetsep
