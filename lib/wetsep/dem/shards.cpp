// Runs of steps by shards (two or more threads): each thread steps a SolidSystem of its own with
// the particles it owns and their neighbours of other threads as ghosts (see steps_by_shards()).
#include "wetsep/dem/solid_system.hpp"

#include "wetsep/core/memory.hpp"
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

#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_detail.hpp"
#include "wetsep/geometry/closest_point.hpp"
#include "wetsep/models/damping.hpp"

namespace wetsep {

bool SolidSystem::batch_stops(const StepPart* parts, int n_parts, const BatchStop& stop) {
  int bad = 0;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int t = 0; t < n_parts; ++t) {
    const StepPart& q = parts[t];
    bad += q.n_bad;
    lo = lo.cwiseMin(Vec3(q.lo[0], q.lo[1], q.lo[2]));
    hi = hi.cwiseMax(Vec3(q.hi[0], q.hi[1], q.hi[2]));
  }
  // As the driver decides whether to remove particles (Simulation::apply_removal()).
  bool halt = bad > 0 || !(stop.keep.contains(lo) && stop.keep.contains(hi));
  for (const Box& z : stop.zones)
    halt = halt || ((lo.array() <= z.max.array()).all() && (hi.array() >= z.min.array()).all());
  return halt;
}

SolidSystem::SolidSystem(const SolidSystem& parent, int index)
    : model_(parent.model_),
      gravity_(parent.gravity_),
      domain_(parent.domain_),
      n_mat_(parent.n_mat_),
      pair_(parent.pair_),
      forces_(parent.shard_forces_),
      speed_limit_(parent.speed_limit_),
      walls_(parent.walls_),
      wall_pose_(parent.wall_pose_),
      near_gap_(parent.near_gap_),
      skin_(parent.skin_),
      cutoff_(parent.cutoff_),
      max_d_(parent.max_d_) {
  is_shard_ = true;
  shard_index_ = index;
  threads_ = 1;  // (a shard is one thread's)
}

void SolidSystem::make_shard(SolidSystem& parent, const std::vector<int>& own, double dt,
                             DriftBounds* first_bounds) {
  wall_time_ = parent.wall_time_;  // (the parent's walls, read by every shard alike)
  wall_pose_ = parent.wall_pose_;
  const int n = static_cast<int>(parent.p_.size()), ns = static_cast<int>(own.size()) - 1;
  const int me = shard_index_, ob = own[me], oe = own[me + 1];
  const int* const pj = parent.nbr_j_.data();
  const int* const ps = parent.nbr_start_.data();
  // The particles: those owned, and their neighbours as ghosts, in the parent's order.
  sh_local_.assign(n, -1);
  for (int g = ob; g < oe; ++g) {
    sh_local_[g] = 0;
    for (int k = ps[g]; k < ps[g + 1]; ++k) sh_local_[pj[k]] = 0;
  }
  sh_parent_.clear();
  for (int g = 0; g < n; ++g)
    if (sh_local_[g] == 0) {
      sh_local_[g] = static_cast<int>(sh_parent_.size());
      sh_parent_.push_back(g);
    }
  const int m = static_cast<int>(sh_parent_.size());
  const SolidParticles& q = parent.p_;
  SolidParticles& p = p_;
  auto take = [&](auto& to, const auto& from) {
    to.resize(m);
    for (int l = 0; l < m; ++l) to[l] = from[sh_parent_[l]];
  };
  p.for_each_field_with(q, [&](const char*, auto& to, const auto& from, bool) { take(to, from); });
  take(x_at_build_, parent.x_at_build_);
  take(x_near_, parent.x_near_);  // (the near list is made anew at the first step)
  // The lists: the parent's rows among these particles (an owned particle's row whole).
  nbr_start_.resize(m + 1);
  nbr_j_.clear();
  nbr_xi_.clear();
  sh_entry_.clear();
  for (int l = 0; l < m; ++l) {
    const int g = sh_parent_[l];
    nbr_start_[l] = static_cast<int>(nbr_j_.size());
    for (int k = ps[g]; k < ps[g + 1]; ++k)
      if (const int lj = sh_local_[pj[k]]; lj >= 0) {
        nbr_j_.push_back(lj);
        nbr_xi_.push_back(parent.nbr_xi_[k]);
        sh_entry_.push_back(k);
      }
  }
  nbr_start_[m] = static_cast<int>(nbr_j_.size());
  compute_mirrors();
  one_particle_material_ = parent.one_particle_material_;
  need_rebuild_ = false;
  near_stale_ = true;
  use_near_ = true;
  // The walls' caches and history slots of the owned particles (the ghosts meet no wall here).
  const std::size_t nw = walls_.size();
  wc_ref_.assign(m * nw, Vec3::Zero());
  wc_budget_.assign(m * nw, -1.0);
  wc_gap_.assign(m * nw, -1.0);
  wc_skip2_.assign(m * nw, -1.0);
  wc_plane_.assign(m * nw, -1);
  wc_tris_.resize(m * nw);
  wall_slots_.resize(m * nw * kWallSlots);
  const int lb = sh_local_[ob], le = lb + (oe - ob);
  for (int l = lb; l < le; ++l)
    for (std::size_t w = 0; w < nw; ++w) {
      const std::size_t a = static_cast<std::size_t>(sh_parent_[l]) * nw + w, b = l * nw + w;
      wc_ref_[b] = parent.wc_ref_[a];
      wc_budget_[b] = parent.wc_budget_[a];
      wc_gap_[b] = parent.wc_gap_[a];
      wc_skip2_[b] = parent.wc_skip2_[a];
      wc_plane_[b] = parent.wc_plane_[a];
      wc_tris_[b].swap(parent.wc_tris_[a]);  // (handed back by hand_back())
      for (int k = 0; k < kWallSlots; ++k)
        wall_slots_[b * kWallSlots + k] = parent.wall_slots_[a * kWallSlots + k];
    }
  // The phases' ranges: the owned particles, and for the pairs also the ghosts before them,
  // which own their pairs with the owned ones (the ghosts after them own none of those).
  split_pairs_ = {0, le};
  split_sums_ = {lb, le};
  busy_pairs_.assign(1, 0.0);
  busy_sums_.assign(1, 0.0);
  // What each other shard takes: the owned particles with a neighbour it owns; and what this
  // one takes from it: the ghosts it owns (both in the parent's order).
  sh_send_.resize(ns);
  sh_recv_.resize(ns);
  for (auto& out : sh_out_) out.resize(ns);
  auto owner = [&](int g) {
    int t = 0;
    while (g >= own[t + 1]) ++t;
    return t;
  };
  for (int u = 0; u < ns; ++u) {
    sh_send_[u].clear();
    sh_recv_[u].clear();
  }
  for (int l = 0; l < m; ++l) {
    const int g = sh_parent_[l];
    if (l < lb || l >= le) {
      sh_recv_[owner(g)].push_back(l);
      continue;
    }
    int last = -1;  // (the row is sorted: each shard once)
    for (int k = ps[g]; k < ps[g + 1]; ++k) {
      const int j = pj[k];
      if (j >= ob && j < oe) continue;
      const int u = owner(j);
      if (u != last) {
        if (sh_send_[u].empty() || sh_send_[u].back() != l) sh_send_[u].push_back(l);
        last = u;
      }
    }
  }
  for (auto& out : sh_out_)
    for (int u = 0; u < ns; ++u) out[u].resize(sh_send_[u].size());
  // The bounds of the first drift (its first half kick uses the forces handed over).
  if (first_bounds) {  // (widened, as the bounds that kick_predict_range() finds)
    drift_range<false>(lb, le, 0.5 * dt, dt, *first_bounds);
    DriftBounds& f = *first_bounds;
    constexpr double widen = kShardBoundsWiden, pad = kShardBoundsPad;
    f.max_d2 *= widen;
    f.max_n2 *= widen;
    for (int c = 0; c < 3; ++c) f.lo[c] -= pad, f.hi[c] += pad;
  }
}

void SolidSystem::hand_back(SolidSystem& parent) {
  const int lb = split_sums_[0], le = split_sums_[1];
  SolidParticles& q = parent.p_;
  for (int l = lb; l < le; ++l) {
    const int g = sh_parent_[l];
    q.x[g] = p_.x[l];
    q.v[g] = p_.v[l];
    q.omega[g] = p_.omega[l];
    q.force[g] = p_.force[l];
    q.torque[g] = p_.torque[l];
    q.contacts[g] = p_.contacts[l];
    // The pairs' history (held in the owner's entry: those of the owned pairs are here).
    for (int k = nbr_start_[l]; k < nbr_start_[l + 1]; ++k)
      parent.nbr_xi_[sh_entry_[k]] = nbr_xi_[k];
  }
  const std::size_t nw = walls_.size();
  for (int l = lb; l < le; ++l)
    for (std::size_t w = 0; w < nw; ++w) {
      const std::size_t a = static_cast<std::size_t>(sh_parent_[l]) * nw + w, b = l * nw + w;
      parent.wc_ref_[a] = wc_ref_[b];
      parent.wc_budget_[a] = wc_budget_[b];
      parent.wc_gap_[a] = wc_gap_[b];
      parent.wc_skip2_[a] = wc_skip2_[b];
      parent.wc_plane_[a] = wc_plane_[b];
      parent.wc_tris_[a].swap(wc_tris_[b]);
      for (int k = 0; k < kWallSlots; ++k)
        parent.wall_slots_[a * kWallSlots + k] = wall_slots_[b * kWallSlots + k];
    }
}

void SolidSystem::kick_predict_range(int b, int e, double kick, double dt, double lim2,
                                     StepPart& out, DriftBounds& next) {
  // The next drift moves each particle by dt v', v' = v + kick a, from where this step's drift
  // left it: its displacements are those bounds, widened by dt |v'| (|v'| <= |v| + kick |a|,
  // v and a the largest here), and a little more for the rounding.
  double speeds[2];
  kick_range<true>(b, e, kick, lim2, out, speeds);
  const double step = dt * (std::sqrt(speeds[0]) + kick * std::sqrt(speeds[1]));
  const DriftBounds& d = sh_drift_;
  constexpr double widen = kShardBoundsWiden, pad = kShardBoundsPad;
  const double md = (std::sqrt(d.max_d2) + step) * widen + pad;
  const double mn = (std::sqrt(d.max_n2) + step) * widen + pad;
  next = {md * md, mn * mn, {}, {}};
  for (int c = 0; c < 3; ++c) {
    next.lo[c] = d.lo[c] - step * widen - pad;
    next.hi[c] = d.hi[c] + step * widen + pad;
  }
}

int SolidSystem::shard_step_start(const Drift& drift, int s, double kick, double step_time,
                                  double t_step) {
  const ShardTeam& st = *drift.team;
  const int m = static_cast<int>(p_.size()), lb = split_sums_[0], le = split_sums_[1];
  int what = 1;  // (resumed after a neighbour build: the near list is to be made)
  if (!(st.resume && s == 0)) {
    StepPart unused;
    DriftBounds unused_bounds;
    // The ghosts' forces of the step before, from their owners: asked for first, used after
    // this shard's own drift (while they arrive).
    const int parity = (s + 1) % 2;  // (that of step s - 1)
    auto ghost_forces = [&](int u) {
      return (*st.shards)[u]->sh_out_[parity][shard_index_].data();
    };
    if (s > 0)
      for (int u = 0; u < st.size; ++u) {
        if (u == shard_index_) continue;
        const char* in = reinterpret_cast<const char*>(ghost_forces(u));
        const std::size_t bytes = sh_recv_[u].size() * sizeof(GhostForce);
        for (std::size_t o = 0; o < bytes; o += 64) __builtin_prefetch(in + o);
      }
    // Whether the lists hold, by the bounds every shard predicted for this drift.
    const DriftBounds all = DriftBounds::combined(st.bounds + (s % 2) * st.size, st.size);
    what = lists_to_remake(all, true, false, near_stale_);
    if (st.moving_walls) {       // (the walls move once every shard is done with the last step's)
      set_wall_time(step_time);  // (each shard its own poses)
      st.barrier->wait(shard_index_);
    }
    drift_range<true>(lb, le, kick, drift.dt, sh_drift_);  // (the next bounds start from these)
    // The ghosts: the second half kick of the step before with their owners' forces, and this
    // step's drift, as their owners do theirs.
    if (s > 0) {
      Vec3* const F = p_.force.data();
      Vec3* const T = p_.torque.data();
      for (int u = 0; u < st.size; ++u) {
        if (u == shard_index_) continue;
        const GhostForce* in = ghost_forces(u);
        const std::vector<int>& recv = sh_recv_[u];
        for (std::size_t a = 0; a < recv.size(); ++a) {
          F[recv[a]] = in[a].f;
          T[recv[a]] = in[a].t;
        }
      }
      kick_range<false>(0, lb, kick, 1e300, unused, nullptr);
      kick_range<false>(le, m, kick, 1e300, unused, nullptr);
    }
    drift_range<true>(0, lb, kick, drift.dt, unused_bounds);
    drift_range<true>(le, m, kick, drift.dt, unused_bounds);
    timings_.integrate += now() - t_step;
    if (what == 2) {  // the parent builds; this step goes on after it (resume)
      if (shard_index_ == 0) *st.build_asked = 1;
      return -1;
    }
  }
  if (st.resume && s == 0) sh_drift_ = {};  // (lists made at these positions)
  if (what == 1) {
    const double tn = now();
    build_near_list();
    near_team_ = 0;
    use_near_ = true;
    sh_drift_.max_n2 = 0.0;  // (the near list's positions are these)
    timings_.neighbor += now() - tn;
  }
  return what;
}

bool SolidSystem::shard_step_end(const Drift& drift, int s, const StepPart& part) {
  const ShardTeam& st = *drift.team;
  const int parity = s % 2;
  const Vec3* const F = p_.force.data();
  const Vec3* const T = p_.torque.data();
  for (int u = 0; u < st.size; ++u) {  // the forces that the others' ghosts of ours need
    GhostForce* out = sh_out_[parity][u].data();
    const std::vector<int>& send = sh_send_[u];
    for (std::size_t a = 0; a < send.size(); ++a) out[a] = {F[send[a]], T[send[a]]};
  }
  StepPart* parts = st.parts + parity * st.size;
  parts[shard_index_] = part;
  st.barrier->wait(shard_index_);
  return batch_stops(parts, st.size, *drift.stop);
}

std::vector<SolidSystem::ShardSize> SolidSystem::shard_sizes() const {
  std::vector<ShardSize> out;
  for (const auto& sh : shards_) {
    const int owned = sh->split_sums_.size() == 2 ? sh->split_sums_[1] - sh->split_sums_[0] : 0;
    out.push_back({owned, static_cast<int>(sh->p_.size()) - owned});
  }
  return out;
}

int SolidSystem::steps_by_shards(double dt, long long first, int count, const BatchStop& stop) {
  const int n = static_cast<int>(p_.size()), nt = threads_;
  if (static_cast<int>(shards_.size()) != nt) {
    shards_.clear();
    for (int t = 0; t < nt; ++t)
      shards_.push_back(std::unique_ptr<SolidSystem>(new SolidSystem(*this, t)));
  }
  for (auto& sh : shards_) sh->speed_limit_ = speed_limit_;
  if (static_cast<int>(split_sums_.size()) != nt + 1 || split_sums_.back() != n) {
    even_split(split_sums_, nt, n);
    busy_sums_.assign(nt, 0.0);
    balance_calls_ = 0;
  }
  std::vector<DriftBounds> bounds(2 * nt);  // (two steps' worth: see ShardTeam)
  std::vector<StepPart> parts(2 * nt);
  bool moving_walls = false;
  for (const auto& w : walls_) moving_walls = moving_walls || w->moving();
  SpinBarrier barrier;
  FlagBarrier step_barrier(nt);  // (the steps')
  int build_asked = 0, done = 0, team_size = 0;
  bool resume = false;
  std::exception_ptr error;
#pragma omp parallel num_threads(nt)
  {
    const int tid = omp_get_thread_num(), team = omp_get_num_threads();
    if (tid == 0) team_size = team;
    SolidSystem& sh = *shards_[tid];
    while (team == nt) {
      sh.make_shard(*this, split_sums_, dt, resume ? nullptr : &bounds[tid]);
      barrier.wait(team);
      const ShardTeam st{&step_barrier, team,   bounds.data(), parts.data(),
                         &shards_,      resume, moving_walls,  &build_asked};
      Drift drift{dt, static_cast<double>(first + done + 1) * dt, now()};
      drift.n_steps = count - done;
      drift.first = first + done;
      drift.stop = &stop;
      drift.team = &st;
      (sh.*sh.forces_)(dt, 0.5 * dt, &drift);
      barrier.wait(team);
      sh.hand_back(*this);
      barrier.wait(team);
      if (tid == 0) {
        done += sh.batch_done_;
        wall_time_ = sh.wall_time_;  // (the walls where the shards left them)
        wall_pose_ = sh.wall_pose_;
      }
      if (!build_asked) break;  // (the same in every thread: read after a barrier)
      barrier.wait(team);       // (done is read above)
      // A neighbour build: the search by the team, then the master puts the rows together.
      search_rows(tid, team, barrier);
      if (tid == 0) {
        try {
          rebuild_neighbors(false);  // (the shards make their own lists from the rows)
        } catch (...) {
          error = std::current_exception();
        }
        build_asked = 0;
        resume = true;
      }
      barrier.wait(team);
      if (error) break;
    }
  }
  if (error) std::rethrow_exception(error);
  if (team_size != nt) {  // (a smaller team than asked for: one region for the steps)
    Drift drift{dt, static_cast<double>(first + 1) * dt, now()};
    drift.n_steps = count;
    drift.first = first;
    drift.stop = &stop;
    (this->*forces_)(dt, 0.5 * dt, &drift);
    return batch_done_;
  }
  // This system's lists: every pair in the open state, but for the history handed back, made
  // where this system evaluates forces itself next (as after a build, which fills the contacts
  // in).
  mirrors_stale_ = true;
  near_stale_ = true;
  force_calls_ += done;
  batch_done_ = done;
  summary_.valid = true;
  summary_.n_bad = 0;
  summary_.n = p_.size();
  summary_.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  summary_.hi = -summary_.lo;
  for (auto& sh : shards_) {
    const StepSummary& q = sh->summary_;
    summary_.valid = summary_.valid && q.valid;
    summary_.n_bad += q.n_bad;
    summary_.lo = summary_.lo.cwiseMin(q.lo);
    summary_.hi = summary_.hi.cwiseMax(q.hi);
  }
  // The phases' times: the first shard's (each thread's are much the same).
  SolidSystem& s0 = *shards_[0];
  DemTimings& a = timings_;
  const DemTimings& b = s0.timings_;
  a.wall_contacts += b.wall_contacts;
  a.integrate += b.integrate;
  a.neighbor += b.neighbor;
  a.wall_cache_time += b.wall_cache_time;
  for (auto& sh : shards_) {  // (the counts of all)
    a.wall_cache_refreshes += sh->timings_.wall_cache_refreshes;
    sh->timings_.wall_cache_refreshes = 0;
  }
  force_time_ += s0.force_time_;
  a.pair_contacts = std::max(0.0, force_time_ - a.wall_contacts);
  s0.timings_ = DemTimings{};
  s0.force_time_ = 0.0;
  // Each thread's busy time (the work of its shard's phases, without the waits).
  for (int t = 0; t < nt; ++t) {
    SolidSystem& sh = *shards_[t];
    busy_sums_[t] += sh.busy_pairs_[0] + sh.busy_sums_[0];
  }
  const long long calls_before = balance_calls_;
  balance_calls_ += done;
  if (balance_calls_ / kBalanceEvery > calls_before / kBalanceEvery)
    rebalance(split_sums_, busy_sums_);
  return done;
}

}  // namespace wetsep
