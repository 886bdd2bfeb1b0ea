#include "wetsep/dem/solid_system.hpp"

#include "wetsep/core/memory.hpp"
#include "wetsep/core/particle_order.hpp"
#include "wetsep/core/spin_barrier.hpp"

#include <omp.h>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <type_traits>

#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_detail.hpp"
#include "wetsep/geometry/closest_point.hpp"
#include "wetsep/models/damping.hpp"

namespace wetsep {

SolidSystem::SolidSystem(const ContactModel& model, const std::vector<Material>& materials,
                         const std::vector<PairOverride>& pairs, const Vec3& gravity,
                         const Box& domain)
    : model_(model), gravity_(gravity), domain_(domain) {
  n_mat_ = static_cast<int>(materials.size());
  if (n_mat_ == 0) throw Error("DEM: no materials defined");
  // The pieces the model names: their force pass and the normal law's traits.
  NormalExponents law{0.0, 0.0};
  bool needs_linear_stiffness = false;
  select_forces(model, law, needs_linear_stiffness);
  if (!forces_)
    throw Error("DEM: unknown contact model combination normal='" + model.normal +
                "', tangential='" + model.tangential + "', rolling='" + model.rolling + "'");
  if (needs_linear_stiffness && !(model.linear_stiffness > 0.0))
    throw Error("DEM: the " + model.normal + " contact law needs contact.linear_stiffness > 0");
  pair_.resize(n_mat_ * n_mat_);
  for (int a = 0; a < n_mat_; ++a)
    for (int b = 0; b < n_mat_; ++b) {
      const Material& A = materials[a];
      const Material& B = materials[b];
      PairMaterial pm;
      pm.e_star = 1.0 / ((1.0 - A.poisson_ratio * A.poisson_ratio) / A.young_modulus +
                         (1.0 - B.poisson_ratio * B.poisson_ratio) / B.young_modulus);
      const double ga = A.young_modulus / (2.0 * (1.0 + A.poisson_ratio));
      const double gb = B.young_modulus / (2.0 * (1.0 + B.poisson_ratio));
      pm.g_star = 1.0 / ((2.0 - A.poisson_ratio) / ga + (2.0 - B.poisson_ratio) / gb);
      // Mixed restitution and friction: the common value, or the mean when the two differ,
      // unless [[pairs]] sets them.
      pm.restitution = 0.5 * (A.restitution + B.restitution);
      pm.friction = 0.5 * (A.friction + B.friction);
      pm.rolling_friction = 0.5 * (A.rolling_friction + B.rolling_friction);
      for (const auto& o : pairs) {
        if ((o.material_a == A.name && o.material_b == B.name) ||
            (o.material_a == B.name && o.material_b == A.name)) {
          if (o.restitution) pm.restitution = *o.restitution;
          if (o.friction) pm.friction = *o.friction;
          if (o.rolling_friction) pm.rolling_friction = *o.rolling_friction;
        }
      }
      pm.clip_attractive = model.clip_attractive;
      pm.k_linear = model.linear_stiffness;
      pm.kt_ratio = model.tangential_stiffness_ratio;
      // Reuse the calibration of an identical restitution (it costs a few ms each).
      double alpha = -1.0;
      for (int k = 0; k < a * n_mat_ + b; ++k)
        if (pair_[k].restitution == pm.restitution) alpha = pair_[k].alpha_n;
      pm.alpha_n = alpha >= 0.0
                       ? alpha
                       : normal_damping_for_restitution(pm.restitution, law, model.clip_attractive);
      // Tangential dashpot as in LIGGGHTS: gamma_t = 2 sqrt(5/6) |beta| sqrt(m* k_t).
      pm.beta_t = tsuji_alpha_closed_form(pm.restitution) * std::sqrt(2.0 / 3.0);
      pm.finalize();
      pair_[a * n_mat_ + b] = pm;
    }
}

SolidSystem::~SolidSystem() = default;

void SolidSystem::set_wall_time(double t) {
  wall_time_ = t;
  for (std::size_t w = 0; w < walls_.size(); ++w) wall_pose_[w] = walls_[w]->pose(t);
}

void SolidSystem::add_wall(std::shared_ptr<const MeshWall> wall) {
  wall_pose_.push_back(wall->pose(wall_time_));
  walls_.push_back(std::move(wall));
  wc_.reset(p_.size(), walls_.size());
}

void SolidSystem::set_max_diameter(double d) {
  if (d <= max_d_ && grid_.dims()[0] > 0 && cutoff_ > 0.0) return;
  max_d_ = d;
  skin_ = 0.2 * d;
  cl_.near_gap = 0.125 * skin_;
  cutoff_ = d + skin_;
  grid_.setup(domain_, cutoff_, periodic_);
  cl_.need_rebuild = true;
}

void SolidSystem::set_periodic(std::array<bool, 3> periodic) {
  periodic_ = periodic;
  any_periodic_ = periodic[0] || periodic[1] || periodic[2];
  if (cutoff_ > 0.0) grid_.setup(domain_, cutoff_, periodic_);
  cl_.need_rebuild = true;
}

void SolidSystem::sync_sizes() {
  wc_.resize(p_.size());
  cl_.need_rebuild = true;
}

double SolidSystem::max_displacement2() const {
  const std::size_t n = std::min(p_.size(), cl_.x_at_build.size());
  double m = 0.0;
  for (std::size_t i = 0; i < n; ++i) m = std::max(m, (p_.x[i] - cl_.x_at_build[i]).squaredNorm());
  return m;
}

void SolidSystem::compute_forces(double dt) {
  if (cl_.need_rebuild || cl_.nbr_start.size() != p_.size() + 1) rebuild_neighbors();
  cl_.use_near = false;  // every owned entry
  (this->*forces_)(dt, 0.0, nullptr);
}

int SolidSystem::steps(double dt, long long first, int count, const BatchStop& stop) {
  int done = 0;
  while (done < count) {
    const bool usual = !any_rigid_ && !any_periodic_ && cl_.x_at_build.size() == p_.size() &&
                       cl_.x_near.size() == p_.size();
    const int nt = threads_;
    if (usual && count - done > 1 && nt > 1 && p_.size() > 200 && !cl_.need_rebuild &&
        cl_.nbr_start.size() == p_.size() + 1)
      return done + steps_by_shards(dt, first + done, count - done, stop);
    if (usual && count - done > 1) {  // the rest in one region
      Drift drift{dt, static_cast<double>(first + done + 1) * dt, now()};
      drift.n_steps = count - done;
      drift.first = first + done;
      drift.stop = &stop;
      (this->*forces_)(dt, 0.5 * dt, &drift);
      return done + batch_done_;
    }
    // Otherwise one step, with the same test after it.
    step(dt, static_cast<double>(first + done + 1) * dt);
    ++done;
    const StepSummary& s = summary_;
    if (!s.valid) return done;  // (the caller looks at the particles themselves)
    const StepPart part{s.n_bad, {s.lo.x(), s.lo.y(), s.lo.z()}, {s.hi.x(), s.hi.y(), s.hi.z()}};
    if (batch_stops(&part, 1, stop)) return done;
  }
  return done;
}

void SolidSystem::step(double dt, double time) {
  const double t0 = now();
  const int n = static_cast<int>(p_.size());
  const double h = 0.5 * dt;
  const bool have_build = cl_.x_at_build.size() == p_.size();
  if (!any_rigid_ && !any_periodic_ && have_build && cl_.x_near.size() == p_.size()) {
    // The usual step: the first half kick and the drift in the parallel region of the force
    // evaluation (one region per step), which remakes the lists where needed in between.
    const Drift drift{dt, time, t0};
    (this->*forces_)(dt, h, &drift);
    return;
  }
  // Otherwise: first half kick and drift; the displacements since the last neighbour build
  // decide whether the lists must be rebuilt (Verlet skin, see lists_to_remake()).
  constexpr double inf = std::numeric_limits<double>::infinity();
  double max_d2 = 0.0;
  Vec3* const X = p_.x.data();
  Vec3* const V = p_.v.data();
  Vec3* const W = p_.omega.data();
  const Vec3* const F = p_.force.data();
  const Vec3* const F_ext = p_.f_ext.data();
  const Vec3* const T = p_.torque.data();
  const Vec3* const X0 = cl_.x_at_build.data();
  const double* const inv_m = p_.inv_mass.data();
  const double* const inv_i = p_.inv_inertia.data();
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : max_d2) if (n > 200)
  for (int i = 0; i < n; ++i) {
    V[i] += (h * inv_m[i]) * (F[i] + F_ext[i]);
    W[i] += (h * inv_i[i]) * T[i];
    if (any_rigid_ && rigid_[p_.cls[i]]) continue;  // drifts below, with its class
    X[i] += dt * V[i];
    if (any_periodic_) X[i] = grid_.wrap(X[i]);
    if (have_build) max_d2 = std::max(max_d2, (X[i] - X0[i]).squaredNorm());
  }
  if (any_rigid_) {
    project_rigid(true);
    for (int i = 0; i < n; ++i) {
      if (!rigid_[p_.cls[i]]) continue;
      p_.x[i] += dt * p_.v[i];
      if (any_periodic_) p_.x[i] = grid_.wrap(p_.x[i]);
      if (have_build) max_d2 = std::max(max_d2, (p_.x[i] - cl_.x_at_build[i]).squaredNorm());
    }
  }
  set_wall_time(time);
  timings_.integrate += now() - t0;  // a rebuild is timed as the neighbour phase
  // No bounding box of the displacements here, and the near list's bound is unknown.
  remake_lists({max_d2, inf, {-inf, -inf, -inf}, {inf, inf, inf}}, have_build);
  (this->*forces_)(dt, h, nullptr);  // forces, then the second half kick in the same pass
  if (any_rigid_) {
    project_rigid(true);
    summary_.valid = false;  // the projection changed the velocities after the summary
  }
}

void SolidSystem::set_rigid_classes(const std::vector<char>& rigid) {
  rigid_ = rigid;
  any_rigid_ = std::find(rigid_.begin(), rigid_.end(), 1) != rigid_.end();
}

void SolidSystem::remove(const std::vector<char>& flag) {
  const int n = static_cast<int>(p_.size());
  std::vector<int> idx(n, -1);
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (!flag[i]) idx[i] = m++;
  if (m == n) return;
  // Only particles appended since the lists were made (an insertion across ranks keeps those
  // of its part): the lists and the history of their pairs stay as they are.
  const int listed = static_cast<int>(cl_.nbr_start.size()) - 1;
  int first_removed = n;
  for (int i = 0; i < n && first_removed == n; ++i)
    if (flag[i]) first_removed = i;
  if (listed >= 0 && listed < n && first_removed >= listed) {
    move_particle_data(idx, m);
    return;
  }
  // Neighbour lists: drop the removed, renumber the rest (order by j is preserved).
  if (static_cast<int>(cl_.nbr_start.size()) == n + 1) {
    std::vector<int> s2(m + 1, 0), j2;
    std::vector<Vec3> xi2;
    j2.reserve(cl_.nbr_j.size());
    xi2.reserve(cl_.nbr_j.size());
    for (int i = 0; i < n; ++i) {
      if (idx[i] < 0) continue;
      s2[idx[i]] = static_cast<int>(j2.size());
      for (int k = cl_.nbr_start[i]; k < cl_.nbr_start[i + 1]; ++k)
        if (idx[cl_.nbr_j[k]] >= 0) {
          j2.push_back(idx[cl_.nbr_j[k]]);
          xi2.push_back(cl_.nbr_xi[k]);
        }
    }
    s2[m] = static_cast<int>(j2.size());
    cl_.nbr_start.swap(s2);
    cl_.nbr_j.swap(j2);
    cl_.nbr_xi.swap(xi2);
    cl_.make_mirrors();
    std::vector<Vec3> xb(m);
    for (int i = 0; i < n; ++i)
      if (idx[i] >= 0 && i < static_cast<int>(cl_.x_at_build.size()))
        xb[idx[i]] = cl_.x_at_build[i];
    cl_.x_at_build.swap(xb);
  } else {
    // Stale lists (indices from before): drop them and their history rather than carry it to
    // the wrong pairs.
    cl_.nbr_start.clear();
    cl_.nbr_j.clear();
    cl_.nbr_xi.clear();
    cl_.x_at_build.clear();
    cl_.need_rebuild = true;
  }
  // Wall caches and slots, per particle blocks.
  move_particle_data(idx, m);
}

std::size_t SolidSystem::memory_bytes() const {
  std::size_t b = 0;
  p_.for_each_field([&](const char*, const auto& a, FieldUse) { b += vector_bytes(a); });
  b +=
      vector_bytes(cl_.nbr_start, cl_.nbr_j, cl_.nbr_xi, cl_.nbr_mirror, cl_.nbr_own_start,
                   cl_.owned_start, cl_.owned, cl_.slot_fc, cl_.slot_m, cl_.slot_on, cl_.x_at_build,
                   cl_.new_start, cl_.new_j, cl_.new_xi, cl_.own_f, cl_.own_t, cl_.own_c);
  b += vector_bytes(cl_.near_start, cl_.near, cl_.near_partner_start, cl_.near_partner_k,
                    cl_.partner_start, cl_.partner_k, cl_.x_near);
  b += wc_.memory_bytes();
  for (const auto& sh : shards_)
    b += sh->memory_bytes() + sh->halo_.memory_bytes() + vector_bytes(sh->sh_entry_);
  return b + grid_.memory_bytes();
}

double SolidSystem::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 * p_.mass[i] * p_.v[i].squaredNorm() +
         0.5 / p_.inv_inertia[i] * p_.omega[i].squaredNorm();
  return e;
}

double SolidSystem::potential_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i) e -= p_.mass[i] * gravity_.dot(p_.x[i]);
  return e;
}

double SolidSystem::elastic_energy() const {
  double (*law_energy)(const PairMaterial&, double, double) = nullptr;  // the normal law's
  for_each_piece(NormalLaws{}, [&](auto n) {
    using N = typename decltype(n)::type;
    if (model_.normal == N::name) law_energy = &N::energy;
  });
  auto energy = [&](const PairMaterial& pm, double delta, double r_eff) {
    return law_energy(pm, delta, r_eff);
  };
  double e = 0.0;
  const int n = static_cast<int>(p_.size());
  if (static_cast<int>(cl_.nbr_start.size()) == n + 1) {
    for (int i = 0; i < n; ++i)
      for (int k = cl_.nbr_start[i]; k < cl_.nbr_start[i + 1]; ++k) {
        const int j = cl_.nbr_j[k];
        if (j <= i) continue;
        const double rs = p_.radius[i] + p_.radius[j];
        const double dist = grid_.periodic_delta(p_.x[i] - p_.x[j]).norm();
        if (dist < rs)
          e += energy(pair(p_.material[i], p_.material[j]), rs - dist,
                      p_.radius[i] * p_.radius[j] / rs);
      }
  }
  // Wall contacts: the same patches the force sees.
  for (int i = 0; i < n; ++i)
    for (std::size_t w = 0; w < walls_.size(); ++w) {
      WallContacts::Patch patches[kWallSlots];
      const int np = wc_.patches(wc_.entry(i, w), *walls_[w], wall_pose_[w].to_reference(p_.x[i]),
                                 p_.radius[i], patches);
      for (int a = 0; a < np; ++a)
        e += energy(pair(p_.material[i], walls_[w]->material()), p_.radius[i] - patches[a].distance,
                    p_.radius[i]);
    }
  return e;
}

std::vector<SolidSystem::PairHistory> SolidSystem::pair_history() const {
  std::vector<PairHistory> h;
  const int n = static_cast<int>(p_.size());
  if (static_cast<int>(cl_.nbr_start.size()) != n + 1) return h;
  for (int i = 0; i < n; ++i)
    for (int k = cl_.nbr_start[i]; k < cl_.nbr_start[i + 1]; ++k)
      if (cl_.nbr_xi[k].squaredNorm() > 0.0)
        h.push_back({p_.id[i], p_.id[cl_.nbr_j[k]], cl_.nbr_xi[k]});
  return h;
}

void SolidSystem::set_pair_history(const std::vector<PairHistory>& h) {
  rebuild_neighbors();
  apply_pair_history(h);
}

void SolidSystem::apply_pair_history(const std::vector<PairHistory>& h) {
  std::vector<std::pair<std::uint64_t, int>> by_id(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) by_id[i] = {p_.id[i], static_cast<int>(i)};
  std::sort(by_id.begin(), by_id.end());
  auto find = [&](std::uint64_t id) {
    auto it = std::lower_bound(by_id.begin(), by_id.end(), std::make_pair(id, -1));
    return it != by_id.end() && it->first == id ? it->second : -1;
  };
  for (const auto& e : h) {
    const int i = find(e.id_i), j = find(e.id_j);
    if (i < 0 || j < 0) continue;
    for (int k = cl_.nbr_start[i]; k < cl_.nbr_start[i + 1]; ++k)
      if (cl_.nbr_j[k] == j) {
        cl_.nbr_xi[k] = e.xi;
        // A pair with history was in contact: the pair loop zeroes the history when it opens.
        cl_.slot_on[k] = cl_.slot_on[cl_.nbr_mirror[k]] = e.xi.squaredNorm() > 0.0;
      }
  }
}

void SolidSystem::save_state(io::BinaryWriter& w, const std::vector<char>* only) const {
  const std::size_t n = p_.size();
  auto kept = [&](std::size_t i) { return !only || (*only)[i]; };
  p_.for_each_field([&](const char*, const auto& a, FieldUse use) {
    if (!use.stored) return;
    if (!only) return w.put_vector(a);
    std::decay_t<decltype(a)> b;
    for (std::size_t i = 0; i < n; ++i)
      if (kept(i)) b.push_back(a[i]);
    w.put_vector(b);
  });
  std::vector<PairHistory> h;
  if (cl_.nbr_start.size() == n + 1)
    for (std::size_t i = 0; i < n; ++i) {
      if (!kept(i)) continue;
      for (int k = cl_.nbr_start[i]; k < cl_.nbr_start[i + 1]; ++k)
        if (cl_.nbr_xi[k].squaredNorm() > 0.0)
          h.push_back({p_.id[i], p_.id[cl_.nbr_j[k]], cl_.nbr_xi[k]});
    }
  w.put_vector(h);
  if (!only) return w.put_vector(wc_.slots);
  const std::size_t per = walls_.size() * kWallSlots;
  std::vector<WallSlot> slots;
  for (std::size_t i = 0; i < n; ++i)
    if (kept(i))
      slots.insert(slots.end(), wc_.slots.begin() + i * per, wc_.slots.begin() + (i + 1) * per);
  w.put_vector(slots);
}

void SolidSystem::load_state(io::BinaryReader& r) {
  std::vector<io::BinaryReader> one;
  one.push_back(std::move(r));
  load_state(one);
  r = std::move(one[0]);
}

void SolidSystem::load_state(std::vector<io::BinaryReader>& pieces) {
  SolidParticles all;
  std::vector<PairHistory> history;
  std::vector<WallSlot> slots;
  for (io::BinaryReader& r : pieces) {
    SolidParticles q;
    q.for_each_field([&](const char*, auto& a, FieldUse use) {
      if (use.stored) a = r.get_vector<typename std::decay_t<decltype(a)>::value_type>();
    });
    const std::size_t np = q.id.size();
    // The fields a checkpoint does not hold: the coupling sets them before the next step.
    q.for_each_field([&](const char*, auto& a, FieldUse use) {
      using T = typename std::decay_t<decltype(a)>::value_type;
      if (use.stored) return;
      if constexpr (std::is_same_v<T, Vec3>)  // (Eigen's default leaves a vector uninitialised)
        a.assign(np, Vec3::Zero());
      else
        a.assign(np, T{});
    });
    q.eps_fluid.assign(np, 1.0);
    bool same = true;
    q.for_each_field([&](const char*, const auto& a, FieldUse) { same = same && a.size() == np; });
    if (!same) throw Error("inconsistent particle arrays (corrupt checkpoint)");
    const auto h = r.get_vector<PairHistory>();
    const auto s = r.get_vector<WallSlot>();
    if (s.size() != np * walls_.size() * kWallSlots)
      throw Error(r.name() + ": checkpoint has a different set of walls than the case");
    all.for_each_field_with(q, [&](const char*, auto& to, const auto& from, FieldUse) {
      to.insert(to.end(), from.begin(), from.end());
    });
    history.insert(history.end(), h.begin(), h.end());
    slots.insert(slots.end(), s.begin(), s.end());
  }
  // In the order of the particles (pieces of several ranks: interleaved).
  const std::size_t n = all.id.size();
  const std::vector<int> perm = particle_order(all.order_cell, all.id);
  std::vector<int> new_index(n);
  for (std::size_t k = 0; k < n; ++k) new_index[perm[k]] = static_cast<int>(k);
  all.compact(new_index, n);
  p_ = std::move(all);
  sync_sizes();
  const std::size_t per = walls_.size() * kWallSlots;
  for (std::size_t i = 0; i < n; ++i)
    std::copy(slots.begin() + i * per, slots.begin() + (i + 1) * per,
              wc_.slots.begin() + new_index[i] * per);
  set_pair_history(history);
}

verlet::DriftBounds SolidSystem::predict_drift(double dt) {
  DriftBounds b;
  const int n = static_cast<int>(p_.size());
  if (cl_.x_at_build.size() != p_.size() || cl_.x_near.size() != p_.size()) {
    constexpr double inf = std::numeric_limits<double>::infinity();
    return {inf, inf, {-inf, -inf, -inf}, {inf, inf, inf}};
  }
  drift_range<false>(0, n, 0.5 * dt, dt, b);
  return b;
}

void SolidSystem::pack_particle(int i, decomp::Bytes& out) const {
  p_.for_each_field([&](const char*, const auto& a, FieldUse) { out.put(a[i]); });
  wc_.pack(i, out);
  // The history of its pairs, as its row holds it (both particles' ids).
  std::vector<PairHistory> h;
  row_history(i, h);
  out.put_vector(h);
}

void SolidSystem::row_history(int i, std::vector<PairHistory>& h) const {
  // (The lists hold the particles up to the last build: particles appended since, an insertion,
  // have no row yet, and the rows of the others stand.)
  const std::size_t listed = cl_.nbr_start.empty() ? 0 : cl_.nbr_start.size() - 1;
  if (listed > p_.size() || static_cast<std::size_t>(i) >= listed) return;
  for (int k = cl_.nbr_start[i]; k < cl_.nbr_start[i + 1]; ++k)
    if (cl_.nbr_xi[k].squaredNorm() > 0.0)
      h.push_back({p_.id[i], p_.id[cl_.nbr_j[k]], cl_.nbr_xi[k]});
}

void SolidSystem::replace_particles(const std::vector<ParticleSource>& from) {
  const std::size_t n = from.size();
  SolidParticles q;
  q.for_each_field([&](const char*, auto& a, FieldUse) { a.resize(n); });
  WallContacts w;
  w.reset(n, walls_.size());
  std::vector<PairHistory> history;
  for (std::size_t k = 0; k < n; ++k) {
    const ParticleSource& src = from[k];
    if (src.local >= 0) {  // (held here: its arrays, wall entries and rows as they are)
      const int i = src.local;
      q.for_each_field_with(
          p_, [&](const char*, auto& to, const auto& fr, FieldUse) { to[k] = fr[i]; });
      w.copy_entries(static_cast<int>(k), wc_, i);
      row_history(i, history);
      continue;
    }
    decomp::BytesReader r(src.data, src.size);
    q.for_each_field([&](const char*, auto& a, FieldUse) {
      a[k] = r.get<typename std::decay_t<decltype(a)>::value_type>();
    });
    w.unpack(static_cast<int>(k), r);
    const auto h = r.get_vector<PairHistory>();
    history.insert(history.end(), h.begin(), h.end());
  }
  p_ = std::move(q);
  wc_ = std::move(w);
  pending_history_ = std::move(history);
  // The lists are made anew at the next step, after its drift, as the whole's are (that step
  // goes as the first after an insertion); until then no entry refers to these particles.
  cl_.nbr_start.clear();
  cl_.nbr_j.clear();
  cl_.nbr_xi.clear();
  cl_.x_at_build.clear();
  cl_.x_near.clear();
  cl_.need_rebuild = true;
  cl_.near_stale = true;
}

}  // namespace wetsep
