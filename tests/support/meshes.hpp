// Triangle meshes made in code for tests (plain geometry: needs only wetsep/geometry/mesh.hpp).
#pragma once

#include "wetsep/geometry/mesh.hpp"

namespace wetsep::test {

// A square plate in the plane z = z0 with normal +z, split into n x n cells (two triangles each).
inline TriMesh plate(double half, double z0, int n = 1, Vec3 center = Vec3::Zero()) {
  TriMesh m;
  m.name = "plate";
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.vertices.emplace_back(center.x() - half + 2 * half * i / n,
                              center.y() - half + 2 * half * j / n, z0);
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

// Closed axis-aligned box [lo, hi], 12 triangles, normals outward.
inline TriMesh box_mesh(const Vec3& lo, const Vec3& hi) {
  TriMesh m;
  m.name = "box";
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                            (k & 4) ? hi.z() : lo.z());
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

}  // namespace wetsep::test
