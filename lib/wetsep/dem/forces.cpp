// The DEM force pass (forces_impl): pair contacts in vectorised batches, wall contacts, the
// integrator's half kicks and drift in the same parallel region, and the choice of the compiled
// pass for the model's pieces (select_forces). Its phases are in force_phases.hpp.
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
#include "wetsep/dem/contact_batches.hpp"
#include "wetsep/dem/force_phases.hpp"
#include "wetsep/dem/solid_detail.hpp"
#include "wetsep/geometry/closest_point.hpp"
#include "wetsep/models/damping.hpp"

namespace wetsep {

using namespace dem_detail;  // (the batches of contact_batches.hpp)

template <class Push>
void SolidSystem::wall_contact(int i, std::size_t w, double moved2, Push&& push) {
  const std::size_t nw = walls_.size();
  const double r = p_.radius[i];
  const MeshWall& wall = *walls_[w];
  const WallPose& pose = wall_pose_[w];
  const std::size_t k = static_cast<std::size_t>(i) * nw + w;
  const Vec3 q = pose.to_reference(p_.x[i]);
  const double budget = wc_.budget[k];
  if (budget < 0.0 || moved2 >= budget * budget) {
    const double tr = now();
    wc_.refresh(k, wall, pose, p_.x[i], r, skin_);
    moved2 = 0.0;  // (q - q).squaredNorm()
    const double dtr = now() - tr;
#pragma omp atomic
    ++timings_.wall_cache_refreshes;
#pragma omp atomic
    timings_.wall_cache_time += dtr;
  }
  WallSlot* slots = &wc_.slots[k * kWallSlots];
  if (moved2 < wc_.skip2[k]) {
    // Just refreshed, and out of reach: the contacts (if any) have ended. Slots are kept
    // packed: the used ones first.
    for (int s = 0; s < kWallSlots && slots[s].used; ++s) slots[s].used = 0;
    return;
  }
  const int pm = p_.material[i] * n_mat_ + wall.material();
  // The contact with outward normal n_ref (wall frame) at distance d, closest point c_ref, its
  // history in slot s, waits in the thread's queue.
  auto emit = [&](const Vec3& n_ref, double d, const Vec3& c_ref, WallSlot& s) {
    const Vec3 n = pose.direction_to_world(n_ref);
    if (!wall.moving()) {  // the wall at rest: no wall velocity to subtract
      push(i, &s.xi, n, r - d, Vec3(p_.v[i] - r * p_.omega[i].cross(n)), p_.omega[i], pm);
      return;
    }
    const Vec3 cp = pose.to_world(c_ref);
    const Vec3 v_rel = p_.v[i] - r * p_.omega[i].cross(n) - pose.velocity_at(cp);
    push(i, &s.xi, n, r - d, v_rel, Vec3(p_.omega[i] - pose.angular_velocity()), pm);
  };
  if (const int t = wc_.plane[k]; t >= 0 && !slots[1].used) {
    // A flat region (see plane_contact_triangle) and at most one slot in use: what
    // WallContacts::patches() and the matching below give for one patch, without their arrays.
    const Vec3& pn = wall.plane_normals()[t];
    const double sd = plane_distance(pn, wall.plane_offsets()[t], q);
    if (sd * sd >= r * r) {
      slots[0].used = 0;
      return;
    }
    const Vec3 n_ref = sd >= 0.0 ? pn : Vec3(-pn);
    WallSlot& s0 = slots[0];
    if (!(s0.used && s0.normal_ref.dot(n_ref) > 0.5)) s0.xi = Vec3::Zero();  // a new contact
    s0.normal_ref = n_ref;
    s0.used = 1;
    wc_.skip2[k] = -1.0;   // a slot in use: tested at every step until the refresh
    if (!wall.moving()) {  // (emit() for a wall at rest, without the call)
      push(i, &s0.xi, n_ref, r - std::abs(sd), Vec3(p_.v[i] - r * p_.omega[i].cross(n_ref)),
           p_.omega[i], pm);
      return;
    }
    emit(n_ref, std::abs(sd), plane_foot(q, sd, pn), s0);
    return;
  }
  WallContacts::Patch patches[kWallSlots];
  const int na = wc_.patches(k, wall, q, r, patches);
  // Match the contacts with last step's history slots by their normal (same patch). Slots are
  // packed: the used ones first.
  int used_before = 0;
  while (used_before < kWallSlots && slots[used_before].used) ++used_before;
  WallSlot next[kWallSlots];
  bool taken[kWallSlots] = {};
  for (int a = 0; a < na; ++a) {
    int best = -1;
    double best_dot = 0.5;
    for (int s = 0; s < used_before; ++s)
      if (!taken[s]) {
        const double dd = slots[s].normal_ref.dot(patches[a].n_ref);
        if (dd > best_dot) best_dot = dd, best = s;
      }
    next[a].normal_ref = patches[a].n_ref;
    next[a].used = 1;
    next[a].xi = Vec3::Zero();
    if (best >= 0) {
      taken[best] = true;
      next[a].xi = slots[best].xi;
    }
  }
  for (int s = 0; s < na; ++s) slots[s] = next[s];
  for (int s = na; s < used_before; ++s) slots[s].used = 0;
  if (na > 0) wc_.skip2[k] = -1.0;  // a slot in use: tested at every step until the refresh
  // The contacts wait in the thread's queue; the slot keeps their history.
  for (int a = 0; a < na; ++a)
    emit(patches[a].n_ref, patches[a].distance, patches[a].c_ref, slots[a]);
}

// The particles' arrays and the owners' sums of a force evaluation (sized for the particles);
// the lists follow by load_force_lists().
SolidSystem::ForceLists SolidSystem::force_arrays() {
  const int n = static_cast<int>(p_.size());
  if (cl_.own_f.size() < static_cast<std::size_t>(n)) {
    cl_.own_f.resize(n);
    cl_.own_t.resize(n);
    cl_.own_c.resize(n);
  }
  ForceLists fl;
  fl.n = n;
  fl.n_mat = n_mat_;
  fl.x = p_.x.data();
  fl.v = p_.v.data();
  fl.om = p_.omega.data();
  fl.rad = p_.radius.data();
  fl.mass = p_.mass.data();
  fl.mat = p_.material.data();
  fl.own_f = cl_.own_f.data();
  fl.own_t = cl_.own_t.data();
  fl.own_c = cl_.own_c.data();
  fl.force = p_.force.data();
  fl.torque = p_.torque.data();
  fl.contacts = p_.contacts.data();
  fl.any_pm = &pair_[0];  // the constants common to all pairs
  fl.has_walls = !walls_.empty();
  fl.periodic = any_periodic_;
  return fl;
}

// The lists, as they are now (again after a remake that follows the drift).
void SolidSystem::load_force_lists(ForceLists& fl) {
  fl.hist = cl_.nbr_xi.data();
  // The owned entries to test: all, or the near ones (see build_near_list()).
  fl.owned_start = cl_.use_near ? cl_.near_start.data() : cl_.owned_start.data();
  fl.owned_end = cl_.use_near ? cl_.near_end.data() : cl_.owned_start.data() + 1;
  fl.owned = cl_.use_near ? cl_.near.data() : cl_.owned.data();
  // The partners' entries to sum: all, or those of the near pairs (the others hold zero).
  fl.partner_start = cl_.use_near ? cl_.near_partner_start.data() : cl_.partner_start.data();
  fl.partner_end = cl_.use_near ? cl_.near_partner_end.data() : cl_.partner_start.data() + 1;
  fl.partner_k = cl_.use_near ? cl_.near_partner_k.data() : cl_.partner_k.data();
  fl.sfc = cl_.slot_fc.data();
  fl.sm = cl_.slot_m.data();
  fl.on = cl_.slot_on.data();
  // Do all particles (and all walls) share one material? (Known since the last neighbour
  // build: particles are added and removed only with a rebuild.)
  fl.one_pair_material = one_particle_material_;
  fl.one_wall_material = one_particle_material_;
  for (const auto& w : walls_) fl.one_wall_material &= w->material() == walls_[0]->material();
}

// 0. The usual step's first half kick and drift, each thread on its particles of the second
// phase, with the bounds on the displacements that decide whether the lists still hold; where
// they do not, the lists remade (the search by the whole team, the near list by each thread for
// its particles) and fl loaded again. False when the remake failed (remake_error holds why): the
// team then leaves its loop of steps. Called by every thread of the force pass's team.
template <class Range>
bool SolidSystem::drift_and_remake(const Drift& drift, double kick, double step_time, int team,
                                   int tid, SpinBarrier& barrier, const Range& range,
                                   ForceLists& fl, double t_step, double& t0, double& t_pairs_done,
                                   std::exception_ptr& remake_error, bool& remake_failed) {
  int b = 0, e = 0;
  range(split_sums_, b, e);
  drift_range<true>(b, e, kick, drift.dt, drift_parts_[tid]);
  // (Read before the barrier: after it the master may remake the lists.)
  // (A near list made by a team of another size, or for other splits, is stale.)
  const bool rebuild_asked = cl_.need_rebuild, near_stale = cl_.near_stale || cl_.near_team != team;
  if (tid == 0) set_wall_time(step_time);
  barrier.wait(team);
  // Every thread combines the bounds and decides alike.
  // (A part of a decomposed run decides by the whole's bounds: see use_drift_bounds().)
  const DriftBounds all =
      use_whole_bounds_ ? whole_bounds_ : DriftBounds::combined(drift_parts_.data(), team);
  const int what = lists_to_remake(all, true, rebuild_asked, near_stale);
  const bool remake = what > 0;
  if (tid == 0) timings_.integrate += now() - t_step;  // (a remake: the neighbour phase)
  // A neighbour build: its search, row by row, by the whole team (the master puts the rows
  // together below).
  if (what == 2 && team > 1) search_rows(tid, team, barrier);
#pragma omp master
  {
    if (remake) {
      // An exception cannot leave the team: the team leaves the loop of steps after the
      // barrier below, and it is thrown after the region.
      try {
        if (cl_.near_team != team) cl_.near_stale = true;  // (as every thread decided above)
        remake_lists(all, true, true);                     // (the near list below, by the team)
        keep_room_after_arrays();  // (before load_lists() takes the pointers again)
        cl_.near_team = team;
        load_force_lists(fl);
      } catch (...) {
        remake_error = std::current_exception();
        remake_failed = true;
      }
    }
    t0 = now();
    t_pairs_done = t0;
  }
  if (remake) {
    barrier.wait(team);
    if (remake_failed) return false;  // (the same in every thread, after the barrier)
    // The near list: each thread makes the entries of its particles in the two phases,
    // where it reads them (they stay in its cache).
    const double tn = now();
    int bp = 0, ep = 0, bs = 0, es = 0;
    range(split_pairs_, bp, ep);
    range(split_sums_, bs, es);
    build_near_owned(bp, ep);
    barrier.wait(team);  // (a partner's entry may be another thread's)
    cl_.build_near_partners(bs, es, p_.x.data());
    barrier.wait(team);
    if (tid == 0) {
      t0 = now();  // (the force evaluation starts here)
      t_pairs_done = t0;
      timings_.neighbor += t0 - tn;
    }
  }
  return true;
}

// After the pass's region: the threads' ranges rebalanced every kBalanceEvery evaluations (with
// a full team of two or more), the summary of the last step's kick, the timings.
void SolidSystem::end_force_pass(int steps_done, bool rebalance_threads, bool kicked,
                                 const StepPart& last) {
  const long long calls_before = balance_calls_;
  balance_calls_ += steps_done;
  if (rebalance_threads && balance_calls_ / kBalanceEvery > calls_before / kBalanceEvery) {
    decomp::rebalance(split_pairs_, busy_pairs_);
    decomp::rebalance(split_sums_, busy_sums_);
    cl_.near_stale = true;  // (its pieces are the threads' old ranges)
  }
  if (kicked) {
    summary_.valid = true;
    summary_.n_bad = last.n_bad;
    summary_.lo = Vec3(last.lo[0], last.lo[1], last.lo[2]);
    summary_.hi = Vec3(last.hi[0], last.hi[1], last.hi[2]);
    summary_.n = p_.size();
  } else {
    summary_.valid = false;
  }
  timings_.pair_contacts = std::max(0.0, force_time_ - timings_.wall_contacts);
}

template <class N, class T, class R, bool Shard>
void SolidSystem::forces_impl(double dt, double kick, const Drift* drift) {
  if (!Shard && cl_.mirrors_stale) cl_.make_mirrors();
  const int n = static_cast<int>(p_.size());
  keep_room_after_arrays();        // (before the pointers are taken)
  double t0 = now();               // the start of the force evaluation (after the drift, if any)
  if (drift) cl_.use_near = true;  // (the usual step: see step())
  // The arrays and lists of this evaluation (the phases' functions read them).
  ForceLists fl = force_arrays();
  auto load_lists = [&]() { load_force_lists(fl); };  // (again after a remake)
  load_lists();
  const bool has_walls = fl.has_walls;
  // The wall part is timed on every kSample-th evaluation only (see below).
  constexpr int kSample = 64;
  const long long calls0 = force_calls_;  // the evaluations before this one
  double t_pairs_done = t0;
  // The step summary, gathered in the second half kick.
  int n_bad = 0;
  double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x, lo_z = lo_x;
  double hi_x = -lo_x, hi_y = -lo_x, hi_z = -lo_x;
  const double lim2 = speed_limit_ * speed_limit_;
  // One parallel region in two phases (pairs; then sums, walls and the kick), with a barrier
  // between them. In each phase every thread handles one contiguous range of particles, the
  // same in every loop of the phase, so its loops need no barrier between them where they touch
  // only its own particles. The ranges move between evaluations so that the threads finish a
  // phase together (see decomp::rebalance()); what a particle gets does not depend on which thread
  // computes it.
  // (A shard is one thread's: its ranges are set by make_shard().)
  const int nt = n > 200 && !Shard ? std::max(1, threads_) : 1;
  if (!Shard && (static_cast<int>(split_pairs_.size()) != nt + 1 || split_pairs_.back() != n)) {
    decomp::even_split(split_pairs_, nt, n);
    decomp::even_split(split_sums_, nt, n);
    cl_.near_stale = true;
    busy_pairs_.assign(nt, 0.0);
    busy_sums_.assign(nt, 0.0);
    balance_calls_ = 0;
  }
  bool full_team = true;
  if (drift) drift_parts_.resize(nt);
  std::exception_ptr remake_error;  // from the lists remade after the drift, if any
  bool remake_failed = false;
  SpinBarrier barrier;  // (several times cheaper than libgomp's: see there)
  // A run of steps (drift->n_steps > 1) repeats the region's work once per step, with a barrier
  // at the end of each where a region would end; the step summaries decide alike in every
  // thread whether to go on (see Drift).
  const int n_steps = drift ? drift->n_steps : 1;
  int steps_done = 0;
  if (drift && drift->n_steps > 1 && static_cast<int>(step_parts_.size()) < nt)
    step_parts_.resize(nt);
#pragma omp parallel num_threads(nt) reduction(+ : n_bad) reduction(min : lo_x, lo_y, lo_z) \
    reduction(max : hi_x, hi_y, hi_z)
  {
    const int team = omp_get_num_threads(), tid = omp_get_thread_num();
    double t_step = drift ? drift->t_step : 0.0;  // (the master's clock)
    for (int s = 0; s < n_steps; ++s) {
      double t_start = now();
      const bool sample = has_walls && ((calls0 + s + 1) % kSample == 0);
      const double step_time = s == 0 ? (drift ? drift->time : 0.0)
                                      : static_cast<double>(drift->first + s + 1) * drift->dt;
      // This thread's range in a phase (an even split if the team is smaller than asked for).
      auto range = [&](const std::vector<int>& split, int& b, int& e) {
        if (remake_failed) {  // (nothing more to do in this evaluation: see below)
          b = e = 0;
        } else if (team == nt) {
          b = split[tid];
          e = split[tid + 1];
        } else {
          b = static_cast<int>(static_cast<long long>(n) * tid / team);
          e = static_cast<int>(static_cast<long long>(n) * (tid + 1) / team);
        }
      };
      if (team != nt && tid == 0) full_team = false;
      // 0. The usual step's first half kick and drift, each thread on its particles of the second
      // phase, with the bounds on the displacements that decide whether the lists still hold.
      if constexpr (Shard) {  // (see steps_by_shards())
        const int what = shard_step_start(*drift, s, kick, step_time, t_step);
        if (what < 0) break;  // (a neighbour build: the step goes on after it)
        if (what == 1) load_lists();
        t0 = now();  // (the force evaluation starts here)
        t_pairs_done = t0;
        t_start = t0;
      } else if (drift) {
        if (!drift_and_remake(*drift, kick, step_time, team, tid, barrier, range, fl, t_step, t0,
                              t_pairs_done, remake_error, remake_failed))
          break;  // (the same in every thread, after the barrier)
        t_start = now();
      }
      // 1. The owner (lower index) evaluates each pair: the entries with j > i, a suffix of i's
      // sorted list. First the contact test of every owned entry, without branches (a pair is in
      // or out of contact unpredictably); the touching ones are queued, and each full queue is
      // evaluated by one loop over its lanes that the compiler vectorises. The owner's sums are
      // kept as the results are stored; the force and ft x n go into the partner's entry for the
      // pair (mirror), where the partner's sum reads them in step 2 from its own contiguous
      // entries. A pair not in contact holds zero force and history (zeroed when it opens).
      // The touching entries found by the contact test wait in a queue (entry, owner, distance
      // squared) and are evaluated kLanes at a time. The test loop calls nothing, so that its
      // pointers and counters stay in registers.
      int mine_begin = 0, mine_end = 0;
      range(split_pairs_, mine_begin, mine_end);
      pair_contacts<N, T, R>(fl, mine_begin, mine_end, dt);
      const double t_pairs_end = now();
      busy_pairs_[tid] += t_pairs_end - t_start;
      barrier.wait(team);
      const double t_sums_start = now();
      int sum_begin = 0, sum_end = 0;  // the thread's particles in the second phase
      range(split_sums_, sum_begin, sum_end);
      // 2. Each particle's sum: its pairs, then its wall contacts.
      pair_sums<R>(fl, sum_begin, sum_end);
      if (sample) {  // sampled evaluations (every 64th) time the wall part
        barrier.wait(team);
        if (tid == 0) t_pairs_done = now();
      }
      if (has_walls) wall_contacts<N, T, R>(fl, sum_begin, sum_end, dt);
      // 3. The second half kick, and the step summary of the particles as they leave the step.
      if (kick > 0.0) {
        StepPart q;
        if constexpr (Shard)  // (and the bounds of the next step's drift)
          kick_predict_range(sum_begin, sum_end, kick, drift->dt, lim2, q,
                             drift->team->bounds[((s + 1) % 2) * drift->team->size + shard_index_]);
        else
          kick_range<false>(sum_begin, sum_end, kick, lim2, q, nullptr);
        n_bad = q.n_bad;  // (this step's summary only)
        lo_x = q.lo[0], lo_y = q.lo[1], lo_z = q.lo[2];
        hi_x = q.hi[0], hi_y = q.hi[1], hi_z = q.hi[2];
      }
      // (A sampled evaluation's second phase holds a barrier: not a measure of its work.)
      if (!sample) busy_sums_[tid] += now() - t_sums_start;
      if (tid == 0) {
        const double t_end = now();
        force_time_ += t_end - t0;
        if (sample) timings_.wall_contacts += kSample * (t_end - t_pairs_done);
        t_step = t_end;
        steps_done = s + 1;
      }
      if (s + 1 == n_steps) break;
      // Where the region of a single step would end: every thread's summary of the step, and
      // the decision whether to go on.
      if constexpr (Shard) {  // every shard's summary
        if (shard_step_end(*drift, s, {n_bad, {lo_x, lo_y, lo_z}, {hi_x, hi_y, hi_z}})) break;
        continue;
      }
      step_parts_[tid] = {n_bad, {lo_x, lo_y, lo_z}, {hi_x, hi_y, hi_z}};
      barrier.wait(team);
      if (batch_stops(step_parts_.data(), team, *drift->stop)) break;
    }
  }
  force_calls_ += steps_done;
  batch_done_ = steps_done;
  if (remake_failed) std::rethrow_exception(remake_error);
  end_force_pass(steps_done, full_team && nt > 1, kick > 0.0,
                 {n_bad, {lo_x, lo_y, lo_z}, {hi_x, hi_y, hi_z}});
}

// The force pass of every combination of the pieces (each compiled twice: the evaluation and a
// shard's, see steps_by_shards()), and the one the model names.
void SolidSystem::select_forces(const ContactModel& model, NormalExponents& law,
                                bool& needs_linear_stiffness) {
  for_each_piece(NormalLaws{}, [&](auto n) {
    using N = typename decltype(n)::type;
    if (model.normal != N::name) return;
    law = N::exponents;
    needs_linear_stiffness = N::needs_linear_stiffness;
    for_each_piece(TangentialLaws{}, [&](auto t) {
      using T = typename decltype(t)::type;
      if (model.tangential != T::name) return;
      for_each_piece(RollingLaws{}, [&](auto r) {
        using Rl = typename decltype(r)::type;
        if (model.rolling != Rl::name) return;
        forces_ = &SolidSystem::forces_impl<N, T, Rl>;
        shard_forces_ = &SolidSystem::forces_impl<N, T, Rl, true>;
      });
    });
  });
}

// The drifts and kicks that shards do outside the force pass.

}  // namespace wetsep
