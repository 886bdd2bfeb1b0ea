// A small driver for analytic DEM tests: a SolidSystem built directly (no case file), flat or
// meshed walls made in code, and helpers that run one collision.
#pragma once

#include <memory>
#include <vector>

#include "wetsep/dem/solid_system.hpp"
#include "wetsep/geometry/mesh.hpp"

namespace wetsep::test {

inline Material material(const std::string& name, double e_mod, double nu, double e,
                         double mu = 0.0, double mu_r = 0.0) {
  Material m;
  m.name = name;
  m.young_modulus = e_mod;
  m.poisson_ratio = nu;
  m.restitution = e;
  m.friction = mu;
  m.rolling_friction = mu_r;
  return m;
}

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

struct DemSetup {
  ContactModel model;
  std::vector<Material> materials;
  Vec3 gravity = Vec3::Zero();
  Box domain{Vec3::Constant(-1.0), Vec3::Constant(1.0)};
};

inline std::unique_ptr<SolidSystem> make_system(const DemSetup& s) {
  return std::make_unique<SolidSystem>(s.model, s.materials, std::vector<PairOverride>{}, s.gravity,
                                       s.domain);
}

inline void add_wall(SolidSystem& sys, TriMesh mesh, int material,
                     WallMotion motion = WallMotion{}) {
  sys.add_wall(std::make_unique<MeshWall>(mesh.name, std::move(mesh), material, motion));
}

}  // namespace wetsep::test
