// Solid particles (spheres), structure of arrays: one contiguous array per field.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "wetsep/core/fields.hpp"
#include "wetsep/core/types.hpp"

namespace wetsep {

struct SolidParticles : ParticleFields<SolidParticles> {
  std::vector<std::uint64_t> id;  // global id, stable for the whole run (restarts included)
  std::vector<int> cls;           // particle class index
  std::vector<int> material;      // material index
  std::vector<double> radius;
  std::vector<double> mass;
  std::vector<double> inv_mass;
  std::vector<double> inv_inertia;  // 1 / (2/5 m r^2)
  std::vector<Vec3> x, v, omega;
  std::vector<Vec3> force, torque;  // from the last force evaluation (needed by the integrator)
  // Held constant over a step, on top of `force` (the fluid's interaction force, set by the
  // coupling before each fluid step; zero in dry scenes).
  std::vector<Vec3> f_ext;
  // The fluid's interaction as the coupling found it with f_ext (for the frames; zero in dry
  // scenes): its drag and pressure-gradient parts, the fluid velocity, fluid fraction and
  // Reynolds number at the particle.
  std::vector<Vec3> f_drag, f_pressure, u_fluid;
  std::vector<double> eps_fluid, re_fluid;
  std::vector<int> contacts;  // contact count of the last force evaluation
  // The particle's place in the order of the particles: they are kept sorted by (order_cell,
  // id), where order_cell is the cell key of the last renumbering by cell
  // (SolidSystem::sort_by_cell()) and kAppended for those added since. The order is then a
  // function of the particles alone, the same for any part of them (a rank's, in a run across
  // processes) as for the whole.
  std::vector<long long> order_cell;
  static constexpr long long kAppended = std::numeric_limits<long long>::max();

  std::size_t size() const { return x.size(); }

  void add(std::uint64_t gid, int klass, int mat, double r, double density, const Vec3& pos,
           const Vec3& vel) {
    const double m = density * 4.0 / 3.0 * kPi * r * r * r;
    id.push_back(gid);
    cls.push_back(klass);
    material.push_back(mat);
    radius.push_back(r);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.4 * m * r * r));
    x.push_back(pos);
    v.push_back(vel);
    omega.push_back(Vec3::Zero());
    force.push_back(Vec3::Zero());
    torque.push_back(Vec3::Zero());
    f_ext.push_back(Vec3::Zero());
    f_drag.push_back(Vec3::Zero());
    f_pressure.push_back(Vec3::Zero());
    u_fluid.push_back(Vec3::Zero());
    eps_fluid.push_back(1.0);
    re_fluid.push_back(0.0);
    contacts.push_back(0);
    order_cell.push_back(kAppended);
  }

  // Keep particle k at position new_index[k] (or drop it when new_index[k] < 0).
  template <class T>
  static void compact(std::vector<T>& a, const std::vector<int>& new_index, std::size_t n_new) {
    std::vector<T> b(n_new);
    for (std::size_t k = 0; k < a.size(); ++k)
      if (new_index[k] >= 0) b[new_index[k]] = a[k];
    a.swap(b);
  }
  void compact(const std::vector<int>& new_index, std::size_t n_new) {
    for_each_field([&](const char*, auto& a, FieldUse) { compact(a, new_index, n_new); });
  }

  // Every per-particle array, once (core/fields.hpp), with its name in the frames; f_ext and the
  // interaction's parts are not stored (the coupling sets them again before each step) and are
  // written only where a fluid is coupled (optional).
  template <class P, class F>
  static void fields(P& p, F& f) {
    f("id", p.id, stored_field("id"));
    f("cls", p.cls, stored_field("class"));
    f("material", p.material, stored_field());
    f("radius", p.radius, stored_field("radius"));
    f("mass", p.mass, stored_field());
    f("inv_mass", p.inv_mass, stored_field());
    f("inv_inertia", p.inv_inertia, stored_field());
    f("x", p.x, stored_field());  // (the frames' points)
    f("v", p.v, stored_field("velocity"));
    f("omega", p.omega, stored_field("angular_velocity"));
    f("force", p.force, stored_field("force"));
    f("torque", p.torque, stored_field());
    f("f_ext", p.f_ext, scratch_field("interaction_force", true));
    f("f_drag", p.f_drag, scratch_field("drag_force", true));
    f("f_pressure", p.f_pressure, scratch_field("pressure_gradient_force", true));
    f("u_fluid", p.u_fluid, scratch_field("fluid_velocity", true));
    f("eps_fluid", p.eps_fluid, scratch_field("fluid_fraction", true));
    f("re_fluid", p.re_fluid, scratch_field("reynolds_number", true));
    f("contacts", p.contacts, stored_field("contacts"));
    f("order_cell", p.order_cell, stored_field());
  }
};

}  // namespace wetsep
