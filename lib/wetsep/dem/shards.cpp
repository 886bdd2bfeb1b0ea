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
      skin_(parent.skin_),
      cutoff_(parent.cutoff_),
      max_d_(parent.max_d_) {
  cl_.near_gap = parent.cl_.near_gap;
  is_shard_ = true;
  shard_index_ = index;
  threads_ = 1;  // (a shard is one thread's)
}

void SolidSystem::make_shard(SolidSystem& parent, const std::vector<int>& own, double dt,
                             DriftBounds* first_bounds) {
  wall_time_ = parent.wall_time_;  // (the parent's walls, read by every shard alike)
  wall_pose_ = parent.wall_pose_;
  const int me = shard_index_;
  const int* const pj = parent.cl_.nbr_j.data();
  const int* const ps = parent.cl_.nbr_start.data();
  // The particles: those owned, and their neighbours as ghosts, in the parent's order.
  halo_.build(own, me, [&](int g, auto&& visit) {
    for (int k = ps[g]; k < ps[g + 1]; ++k) visit(pj[k]);
  });
  const int m = halo_.size();
  const std::vector<int>& local = halo_.local;
  SolidParticles& p = p_;
  p.for_each_field_with(parent.p_, [&](const char*, auto& to, const auto& from, FieldUse) {
    decomp::gather(halo_, to, from);
  });
  decomp::gather(halo_, cl_.x_at_build, parent.cl_.x_at_build);
  decomp::gather(halo_, cl_.x_near,
                 parent.cl_.x_near);  // (the near list is made anew at the first step)
  // The lists: the parent's rows among these particles (an owned particle's row whole).
  cl_.nbr_start.resize(m + 1);
  cl_.nbr_j.clear();
  cl_.nbr_xi.clear();
  sh_entry_.clear();
  for (int l = 0; l < m; ++l) {
    const int g = halo_.global[l];
    cl_.nbr_start[l] = static_cast<int>(cl_.nbr_j.size());
    for (int k = ps[g]; k < ps[g + 1]; ++k)
      if (const int lj = local[pj[k]]; lj >= 0) {
        cl_.nbr_j.push_back(lj);
        cl_.nbr_xi.push_back(parent.cl_.nbr_xi[k]);
        sh_entry_.push_back(k);
      }
  }
  cl_.nbr_start[m] = static_cast<int>(cl_.nbr_j.size());
  cl_.make_mirrors();
  one_particle_material_ = parent.one_particle_material_;
  cl_.need_rebuild = false;
  cl_.near_stale = true;
  cl_.use_near = true;
  // The walls' caches and history slots of the owned particles (the ghosts meet no wall here).
  wc_.take_owned(parent.wc_, halo_);
  const int lb = halo_.owned_begin, le = halo_.owned_end;
  // The phases' ranges: the owned particles, and for the pairs also the ghosts before them,
  // which own their pairs with the owned ones (the ghosts after them own none of those).
  split_pairs_ = {0, le};
  split_sums_ = {lb, le};
  busy_pairs_.assign(1, 0.0);
  busy_sums_.assign(1, 0.0);
  // What each other shard takes (the owned particles with a neighbour it owns) and gives (the
  // ghosts it owns) are the halo's send and receive lists.
  ghost_mail_.size_for(halo_);
  // The bounds of the first drift (its first half kick uses the forces handed over).
  if (first_bounds) {  // (widened, as the bounds that kick_predict_range() finds)
    drift_range<false>(lb, le, 0.5 * dt, dt, *first_bounds);
    verlet::widen_first_bounds(*first_bounds);
  }
}

void SolidSystem::hand_back(SolidSystem& parent) {
  const int lb = split_sums_[0], le = split_sums_[1];
  SolidParticles& q = parent.p_;
  for (int l = lb; l < le; ++l) {
    const int g = halo_.global[l];
    q.x[g] = p_.x[l];
    q.v[g] = p_.v[l];
    q.omega[g] = p_.omega[l];
    q.force[g] = p_.force[l];
    q.torque[g] = p_.torque[l];
    q.contacts[g] = p_.contacts[l];
    // The pairs' history (held in the owner's entry: those of the owned pairs are here).
    for (int k = cl_.nbr_start[l]; k < cl_.nbr_start[l + 1]; ++k)
      parent.cl_.nbr_xi[sh_entry_[k]] = cl_.nbr_xi[k];
  }
  wc_.give_back(parent.wc_, halo_);
}

void SolidSystem::kick_predict_range(int b, int e, double kick, double dt, double lim2,
                                     StepPart& out, DriftBounds& next) {
  double speeds[2];
  kick_range<true>(b, e, kick, lim2, out, speeds);
  next = verlet::next_drift_bounds(sh_drift_, dt, kick, speeds);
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
      return (*st.shards)[u]->ghost_mail_.to(parity, shard_index_);
    };
    if (s > 0)
      for (int u = 0; u < st.size; ++u) {
        if (u == shard_index_) continue;
        const char* in = reinterpret_cast<const char*>(ghost_forces(u));
        const std::size_t bytes = halo_.recv[u].size() * sizeof(GhostForce);
        for (std::size_t o = 0; o < bytes; o += 64) __builtin_prefetch(in + o);
      }
    // Whether the lists hold, by the bounds every shard predicted for this drift.
    const DriftBounds all = DriftBounds::combined(st.bounds + (s % 2) * st.size, st.size);
    what = lists_to_remake(all, true, false, cl_.near_stale);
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
        const std::vector<int>& recv = halo_.recv[u];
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
    cl_.near_team = 0;
    cl_.use_near = true;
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
    GhostForce* out = ghost_mail_.to(parity, u);
    const std::vector<int>& send = halo_.send[u];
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
    decomp::even_split(split_sums_, nt, n);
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
  cl_.mirrors_stale = true;
  cl_.near_stale = true;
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
    decomp::rebalance(split_sums_, busy_sums_);
  return done;
}

}  // namespace wetsep
