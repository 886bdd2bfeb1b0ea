// The fluid's state in checkpoints (FluidSystem, fluid_system.hpp): the particles' stored
// fields, whole or in pieces of a run across ranks, and the rest (wall weights, counters, the
// adaptive step's diagnostics).
#include <algorithm>

#include "wetsep/core/error.hpp"
#include "wetsep/core/particle_order.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep::sph {

void FluidSystem::save_state(io::BinaryWriter& w) const {
  save_particles(w, nullptr);
  save_rest(w, wall_particles().wet, removed_, pushed_back_);
}

void FluidSystem::save_particles(io::BinaryWriter& w, const std::vector<char>* only) const {
  p_.for_each_field([&](const char*, const auto& a, FieldUse use) {
    if (!use.stored) return;
    if (!only) return w.put_vector(a);
    std::decay_t<decltype(a)> some;
    for (std::size_t i = 0; i < a.size(); ++i)
      if ((*only)[i]) some.push_back(a[i]);
    w.put_vector(some);
  });
}

void FluidSystem::save_rest(io::BinaryWriter& w, const std::vector<double>& wet, long long removed,
                            long long pushed_back) const {
  w.put_vector(wet);
  w.put(removed);
  w.put(pushed_back);
  w.put(next_id_);
  for (double d : step_diagnostics()) w.put(d);
}

void FluidSystem::load_state(io::BinaryReader& r, double t) {
  p_.for_each_field([&](const char*, auto& a, FieldUse use) {
    if (use.stored) a = r.get_vector<typename std::decay_t<decltype(a)>::value_type>();
  });
  load_rest(r, t);
}

void FluidSystem::load_state(std::vector<io::BinaryReader>& pieces, io::BinaryReader& rest,
                             double t) {
  FluidParticles all;
  for (io::BinaryReader& r : pieces) {
    FluidParticles q;
    q.for_each_field([&](const char*, auto& a, FieldUse use) {
      if (use.stored) a = r.get_vector<typename std::decay_t<decltype(a)>::value_type>();
    });
    const std::size_t n = q.id.size();
    bool same = true;
    q.for_each_field([&](const char*, const auto& a, FieldUse use) {
      same = same && (!use.stored || a.size() == n);
    });
    if (!same) throw Error(r.name() + ": inconsistent fluid arrays (corrupt checkpoint piece)");
    all.for_each_field_with(q, [&](const char*, auto& to, const auto& from, FieldUse use) {
      if (use.stored) to.insert(to.end(), from.begin(), from.end());
    });
  }
  // The order of the particles (order_cell, id), however many pieces hold them.
  const std::size_t n = all.id.size();
  const std::vector<int> perm = particle_order(all.order_cell, all.id);
  std::vector<std::uint64_t> ids = all.id;
  std::sort(ids.begin(), ids.end());
  for (std::size_t i = 1; i < n; ++i)
    if (ids[i] == ids[i - 1])
      throw Error("fluid particle " + std::to_string(ids[i]) +
                  " is in two checkpoint pieces (corrupt checkpoint)");
  p_ = FluidParticles{};
  p_.for_each_field_with(all, [&](const char*, auto& to, const auto& from, FieldUse use) {
    if (!use.stored) return;
    to.resize(n);
    for (std::size_t i = 0; i < n; ++i) to[i] = from[perm[i]];
  });
  load_rest(rest, t);
}

void FluidSystem::replace_particles(FluidParticles&& q) {
  p_ = std::move(q);
  p_.p.assign(p_.size(), 0.0);
  margin_.clear();
  if (!a_ext_.empty()) a_ext_.assign(p_.size(), Vec3::Zero());
  wall_selected_ = false;  // (the fluid may now lie elsewhere: its wall particles chosen anew)
}

void FluidSystem::load_rest(io::BinaryReader& r, double t) {
  const std::vector<double> wet = r.get_vector<double>();
  const std::size_t n = p_.id.size();
  p_.p.assign(n, 0.0);
  p_.owner.clear();
  bool same = true;
  p_.for_each_field([&](const char*, const auto& a, FieldUse use) {
    same = same && (a.size() == n || (!use.stored && a.empty()));
  });
  if (!same || wet.size() != all_w_.size())
    throw Error("inconsistent fluid arrays (corrupt checkpoint)");
  removed_ = r.get<long long>();
  pushed_back_ = r.get<long long>();
  next_id_ = r.get<std::uint64_t>();
  std::array<double, 3> d;
  for (double& v : d) v = r.get<double>();
  set_step_diagnostics(d);
  // What the coupling reads from the last evaluation, which saw the predicted state.
  const std::vector<Vec3> a_p = p_.a_p;
  refresh_after_restart(t);
  p_.a_p = a_p;
  for (std::size_t k = 0; k < wall_index_.size(); ++k) w_.wet[k] = wet[wall_index_[k]];
  (void)wall_particles();  // (the inactive ones' weights: dry, as stored)
}

}  // namespace wetsep::sph
