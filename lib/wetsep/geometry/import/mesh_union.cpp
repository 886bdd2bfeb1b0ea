// Crossing bodies merged into their union (mesh_union.hpp), by CGAL's autorefinement.
#include "wetsep/geometry/import/mesh_union.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"

namespace wetsep {

namespace {

std::uint64_t edge_of(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

struct Bodies {
  std::vector<int> of;                 // per triangle: its body
  std::vector<std::vector<int>> tris;  // per body: its triangles
  std::vector<char> closed;            // per body: every edge shared by exactly two
  std::vector<double> volume;          // per body: signed enclosed volume (closed ones)
};

Bodies find_bodies(const TriMesh& m) {
  const int nt = static_cast<int>(m.triangles.size());
  std::unordered_map<std::uint64_t, std::vector<int>> edges;
  edges.reserve(3 * static_cast<std::size_t>(nt));
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      edges[edge_of(m.triangles[t][k], m.triangles[t][(k + 1) % 3])].push_back(t);
  std::vector<int> parent(nt);
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](int t) {
    while (parent[t] != t) t = parent[t] = parent[parent[t]];
    return t;
  };
  for (const auto& [key, inc] : edges)
    for (std::size_t k = 1; k < inc.size(); ++k) parent[root(inc[k])] = root(inc[0]);
  Bodies b;
  b.of.assign(nt, -1);
  std::unordered_map<int, int> id;
  for (int t = 0; t < nt; ++t) {
    const auto [it, fresh] = id.emplace(root(t), static_cast<int>(b.tris.size()));
    if (fresh) b.tris.emplace_back();
    b.of[t] = it->second;
    b.tris[it->second].push_back(t);
  }
  const std::size_t nb = b.tris.size();
  b.closed.assign(nb, 1);
  for (const auto& [key, inc] : edges)
    if (inc.size() != 2) b.closed[b.of[inc[0]]] = 0;
  b.volume.assign(nb, 0.0);
  for (std::size_t k = 0; k < nb; ++k)
    for (int t : b.tris[k]) {
      const auto& tr = m.triangles[t];
      b.volume[k] += m.vertices[tr[0]].dot(m.vertices[tr[1]].cross(m.vertices[tr[2]])) / 6.0;
    }
  return b;
}

// The winding number of body `k` about point x (1 inside a body oriented outward, 0 outside):
// the triangles' solid angles (Van Oosterom and Strackee) over 4 pi.
double winding(const TriMesh& m, const std::vector<int>& tris, const Vec3& x) {
  double omega = 0.0;
  for (int t : tris) {
    const auto& tr = m.triangles[t];
    const Vec3 a = m.vertices[tr[0]] - x, b = m.vertices[tr[1]] - x, c = m.vertices[tr[2]] - x;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    omega += 2.0 * std::atan2(num, den);
  }
  return omega / (4.0 * M_PI);
}

std::string where(const TriMesh& m, int t) {
  const auto& tr = m.triangles[t];
  const Vec3 c = (m.vertices[tr[0]] + m.vertices[tr[1]] + m.vertices[tr[2]]) / 3.0;
  std::ostringstream s;
  s << "triangle " << t << " at (" << c.x() << ", " << c.y() << ", " << c.z() << ") m";
  return s.str();
}

// CGAL could not refine the surface at once (its message).
struct StageNeeded : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The autorefinement of `m` in place: every crossing cut in, the patches inside another body's
// material removed, the rest stitched. Throws StageNeeded where CGAL meets a configuration it
// does not handle, Error where crossings are left.
void autorefine(TriMesh& m) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<K::Point_3>;
  Mesh sm;
  std::vector<Mesh::Vertex_index> vid;
  vid.reserve(m.vertices.size());
  for (const Vec3& v : m.vertices) vid.push_back(sm.add_vertex(K::Point_3(v.x(), v.y(), v.z())));
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tr = m.triangles[t];
    if (sm.add_face(vid[tr[0]], vid[tr[1]], vid[tr[2]]) == Mesh::null_face())
      throw Error("merging the bodies: " + where(m, static_cast<int>(t)) +
                  " cannot be added to a manifold surface");
  }
  bool fixed = false;
  try {
    fixed =
        CGAL::Polygon_mesh_processing::experimental::autorefine_and_remove_self_intersections(sm);
  } catch (const std::exception& e) {
    throw StageNeeded(e.what());
  }
  TriMesh out;
  std::vector<int> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (const auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    index[v.idx()] = static_cast<int>(out.vertices.size());
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (const auto f : sm.faces()) {
    std::array<int, 3> tr{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) tr[k] = index[v.idx()];
      ++k;
    }
    if (k == 3) out.triangles.push_back(tr);
  }
  if (!fixed) {
    const std::vector<std::array<int, 2>> left = self_intersecting_pairs(out);
    throw Error("merging the bodies into their union left " + std::to_string(left.size()) +
                " pairs of crossing triangles" +
                (left.empty() ? std::string() : " (the first: " + where(out, left[0][0]) + ")"));
  }
  m = std::move(out);
}

}  // namespace

namespace {

// What inspect_bodies() reports, from the bodies and the crossing pairs found once.
BodyMerge inspect(const TriMesh& mesh, const Bodies& b,
                  const std::vector<std::array<int, 2>>& pairs) {
  BodyMerge r;
  r.bodies = static_cast<int>(b.tris.size());
  for (char c : b.closed) r.open_bodies += c ? 0 : 1;
  r.triangles_before = r.triangles_after = mesh.triangles.size();
  std::vector<char> crosses(b.tris.size(), 0);
  for (const auto& p : pairs) {
    const int x = b.of[p[0]], y = b.of[p[1]];
    if (x == y) continue;
    ++r.crossing_pairs;
    crosses[x] = crosses[y] = 1;
  }
  for (char c : crosses) r.crossing_bodies += c;
  for (std::size_t k = 0; k < b.tris.size(); ++k)
    if (crosses[k] && !b.closed[k] && r.problem.empty())
      r.problem = "body " + std::to_string(k) + " (" + std::to_string(b.tris[k].size()) +
                  " triangles, " + where(mesh, b.tris[k].front()) +
                  ") crosses another body and is open: only closed bodies can be merged into "
                  "their union";
  return r;
}

}  // namespace

BodyMerge inspect_bodies(const TriMesh& mesh) {
  return inspect(mesh, find_bodies(mesh), self_intersecting_pairs(mesh));
}

BodyMerge merge_crossing_bodies(TriMesh& mesh, BodyWater water) {
  const Bodies b = find_bodies(mesh);
  const std::vector<std::array<int, 2>> pairs = self_intersecting_pairs(mesh);
  BodyMerge r = inspect(mesh, b, pairs);
  if (r.crossing_pairs == 0 || !r.problem.empty()) return r;
  const int nb = static_cast<int>(b.tris.size());
  for (int k = 0; k < nb; ++k)
    if (!b.closed[k]) {
      r.problem = "body " + std::to_string(k) + " (" + where(mesh, b.tris[k].front()) +
                  ") is open: the bodies of a mesh that cross can be merged only when every one "
                  "is closed";
      return r;
    }
  // The side of each body's faces that is water. A body within another that it does not cross
  // (a cavity's skin, a body in a cavity) keeps the orientation it has; the others are turned:
  // outside, each of them faces out of its material; inside, the largest (the water's domain)
  // faces into it and the others out of theirs.
  std::vector<std::vector<char>> cross(nb, std::vector<char>(nb, 0));
  for (const auto& p : pairs) {
    const int x = b.of[p[0]], y = b.of[p[1]];
    cross[x][y] = cross[y][x] = 1;
  }
  int largest = 0;
  for (int k = 1; k < nb; ++k)
    if (std::abs(b.volume[k]) > std::abs(b.volume[largest])) largest = k;
  std::vector<char> flip(nb, 0);
  if (water != BodyWater::normals) {
    for (int k = 0; k < nb; ++k) {
      bool out = true;
      if (water == BodyWater::inside && k == largest) {
        out = false;
      } else {
        const Vec3& x = mesh.vertices[mesh.triangles[b.tris[k].front()][0]];
        bool within = false;  // another body, not the water's domain, holds it without crossing
        for (int j = 0; j < nb && !within; ++j) {
          if (j == k || cross[k][j] || (water == BodyWater::inside && j == largest)) continue;
          if (std::abs(b.volume[j]) <= std::abs(b.volume[k])) continue;
          within = std::abs(winding(mesh, b.tris[j], x)) > 0.5;
        }
        if (within) continue;
      }
      flip[k] = (b.volume[k] > 0.0) != out;
      r.reoriented_bodies += flip[k];
    }
  }
  // Each body turned as it must, then the autorefinement of all at once; where CGAL meets
  // three faces through one point (coincident faces of three bodies), body by body instead,
  // the largest first: each stage merges one body into the union of those before it.
  std::vector<TriMesh> body(nb);
  for (int k = 0; k < nb; ++k) {
    std::vector<int> local(mesh.vertices.size(), -1);
    for (int t : b.tris[k]) {
      std::array<int, 3> tr = mesh.triangles[t];
      if (flip[k]) std::swap(tr[1], tr[2]);
      for (int& v : tr) {
        if (local[v] < 0) {
          local[v] = static_cast<int>(body[k].vertices.size());
          body[k].vertices.push_back(mesh.vertices[v]);
        }
        v = local[v];
      }
      body[k].triangles.push_back(tr);
    }
  }
  const auto join = [](TriMesh& to, const TriMesh& from) {
    const int base = static_cast<int>(to.vertices.size());
    to.vertices.insert(to.vertices.end(), from.vertices.begin(), from.vertices.end());
    for (const auto& t : from.triangles)
      to.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  };
  TriMesh out;
  try {
    for (const TriMesh& m : body) join(out, m);
    autorefine(out);
  } catch (const StageNeeded&) {
    std::vector<int> order(nb);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int x, int y) { return std::abs(b.volume[x]) > std::abs(b.volume[y]); });
    out = body[order[0]];
    for (int k = 1; k < nb; ++k) {
      join(out, body[order[k]]);
      try {
        autorefine(out);
      } catch (const StageNeeded& e) {
        throw Error("merging body " + std::to_string(order[k]) + " (" +
                    where(mesh, b.tris[order[k]].front()) + ") into the others: " + e.what() +
                    " (three faces of the bodies meet in one point: move one of them)");
      }
    }
  }
  out.name = mesh.name;
  r.triangles_after = out.triangles.size();
  r.merged = true;
  mesh = std::move(out);
  return r;
}

}  // namespace wetsep
