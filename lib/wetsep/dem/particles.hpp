// Solid particles (spheres), structure of arrays: one contiguous array per field.
#pragma once

#include <cstdint>
#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep {

struct SolidParticles {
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
  std::vector<int> contacts;  // contact count of the last force evaluation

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
    contacts.push_back(0);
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
    compact(id, new_index, n_new);
    compact(cls, new_index, n_new);
    compact(material, new_index, n_new);
    compact(radius, new_index, n_new);
    compact(mass, new_index, n_new);
    compact(inv_mass, new_index, n_new);
    compact(inv_inertia, new_index, n_new);
    compact(x, new_index, n_new);
    compact(v, new_index, n_new);
    compact(omega, new_index, n_new);
    compact(force, new_index, n_new);
    compact(torque, new_index, n_new);
    compact(f_ext, new_index, n_new);
    compact(contacts, new_index, n_new);
  }
};

}  // namespace wetsep
