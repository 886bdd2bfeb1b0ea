// A small driver for analytic DEM tests: a SolidSystem built directly (no case file), flat or
// meshed walls made in code, and helpers that run one collision.
#pragma once

#include <memory>
#include <vector>

#include "support/meshes.hpp"
#include "wetsep/dem/solid_system.hpp"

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
