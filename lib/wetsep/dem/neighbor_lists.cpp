// The DEM's neighbour lists: the Verlet list with its contact history and mirrors, the near
// list, the renumbering by cell, and the threads' particle ranges.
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
#include "wetsep/neighbors/pair_driver.hpp"

namespace wetsep {

void SolidSystem::search_row(int i, std::vector<int>& js, std::vector<Vec3>& xis) const {
  const int s0 = static_cast<int>(js.size());
  const double* r = p_.radius.data();
  const auto reach2 = [&](int j) {
    const double reach = r[i] + r[j] + skin_;
    return reach * reach;
  };
  pairs::for_each_partner_reaching(grid_, p_.x.data(), p_.x[i], reach2,
                                   [&](int j, const Vec3&, double) {
                                     if (j != i) js.push_back(j);
                                   });
  std::sort(js.begin() + s0, js.end());
  // Carry the contact history over (both lists are sorted by j).
  xis.resize(js.size(), Vec3::Zero());
  if (i + 1 < static_cast<int>(nbr_start_.size())) {
    int a = nbr_start_[i];
    const int a_end = nbr_start_[i + 1];
    for (int b = s0; b < static_cast<int>(js.size()) && a < a_end; ++b) {
      while (a < a_end && nbr_j_[a] < js[b]) ++a;
      if (a < a_end && nbr_j_[a] == js[b]) xis[b] = nbr_xi_[a];
    }
  }
}

void SolidSystem::search_rows(int tid, int team, SpinBarrier& barrier) {
  const double t0 = now();
  if (tid == 0) {
    grid_.build(p_.x);
    row_parts_.resize(team);
    rows_by_team_ = true;
  }
  barrier.wait(team);
  RowPart& part = row_parts_[tid];
  part.start.clear();
  part.j.clear();
  part.xi.clear();
  part.error = nullptr;
  const int n = static_cast<int>(p_.size());
  const int b = static_cast<int>(static_cast<long long>(n) * tid / team);
  const int e = static_cast<int>(static_cast<long long>(n) * (tid + 1) / team);
  try {  // (an exception cannot leave the team: the master throws it in rebuild_neighbors())
    for (int i = b; i < e; ++i) {
      part.start.push_back(static_cast<int>(part.j.size()));
      search_row(i, part.j, part.xi);
    }
  } catch (...) {
    part.error = std::current_exception();
  }
  barrier.wait(team);
  if (tid == 0) timings_.neighbor += now() - t0;
}

void SolidSystem::rebuild_neighbors(bool mirrors) {
  const double t0 = now();
  const int n = static_cast<int>(p_.size());
  new_start_.assign(n + 1, 0);
  new_j_.clear();
  new_xi_.clear();
  if (rows_by_team_) {  // the rows searched by the team (search_rows()), in order
    rows_by_team_ = false;
    int i = 0;
    for (RowPart& part : row_parts_) {
      if (part.error) std::rethrow_exception(part.error);
      const int offset = static_cast<int>(new_j_.size());
      for (const int s : part.start) new_start_[i++] = offset + s;
      new_j_.insert(new_j_.end(), part.j.begin(), part.j.end());
      new_xi_.insert(new_xi_.end(), part.xi.begin(), part.xi.end());
    }
    if (i != n) throw Error("DEM: the neighbour search did not cover every particle");
  } else {
    grid_.build(p_.x);
    for (int i = 0; i < n; ++i) {
      new_start_[i] = static_cast<int>(new_j_.size());
      search_row(i, new_j_, new_xi_);
    }
  }
  new_start_[n] = static_cast<int>(new_j_.size());
  nbr_start_.swap(new_start_);
  nbr_j_.swap(new_j_);
  nbr_xi_.swap(new_xi_);
  if (mirrors)
    compute_mirrors();
  else
    mirrors_stale_ = true;
  x_at_build_ = p_.x;
  need_rebuild_ = false;
  one_particle_material_ = true;
  for (int i = 1; i < n; ++i) one_particle_material_ &= p_.material[i] == p_.material[0];
  ++timings_.neighbor_builds;
  timings_.neighbor += now() - t0;
}

void SolidSystem::sort_by_cell() {
  const int n = static_cast<int>(p_.size());
  if (n < 2) return;
  if (need_rebuild_ || static_cast<int>(nbr_start_.size()) != n + 1) rebuild_neighbors();
  // Order by cell with the longest extent of the particle cloud as the slowest coordinate: the
  // threads' static index ranges are then slabs across that axis, which share the fewest
  // neighbours (less data crossing between cores).
  Box cloud{p_.x[0], p_.x[0]};
  for (const Vec3& x : p_.x) {
    cloud.min = cloud.min.cwiseMin(x);
    cloud.max = cloud.max.cwiseMax(x);
  }
  int major = 0;
  for (int d = 1; d < 3; ++d)
    if (cloud.size()[d] > cloud.size()[major]) major = d;
  const int mid = (major + 1) % 3, minor = (major + 2) % 3;
  const auto& dims = grid_.dims();
  std::vector<long long> key(n);
  for (int i = 0; i < n; ++i) {
    const auto c = grid_.coords_of(p_.x[i]);
    key[i] = (static_cast<long long>(c[major]) * dims[mid] + c[mid]) * dims[minor] + c[minor];
  }
  std::vector<int> perm(n);  // perm[new] = old
  for (int i = 0; i < n; ++i) perm[i] = i;
  std::stable_sort(perm.begin(), perm.end(), [&](int a, int b) { return key[a] < key[b]; });
  std::vector<int> new_index(n);
  bool identity = true;
  for (int k = 0; k < n; ++k) {
    new_index[perm[k]] = k;
    identity = identity && perm[k] == k;
  }
  if (identity) return;
  // Neighbour lists in the new numbering, sorted by j again.
  std::vector<int> s2(n + 1, 0), j2;
  std::vector<Vec3> xi2;
  j2.reserve(nbr_j_.size());
  xi2.reserve(nbr_j_.size());
  std::vector<std::pair<int, Vec3>> seg;
  for (int i = 0; i < n; ++i) {
    const int o = perm[i];
    s2[i] = static_cast<int>(j2.size());
    seg.clear();
    for (int k = nbr_start_[o]; k < nbr_start_[o + 1]; ++k)
      seg.emplace_back(new_index[nbr_j_[k]], nbr_xi_[k]);
    std::sort(seg.begin(), seg.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& e : seg) {
      j2.push_back(e.first);
      xi2.push_back(e.second);
    }
  }
  s2[n] = static_cast<int>(j2.size());
  nbr_start_.swap(s2);
  nbr_j_.swap(j2);
  nbr_xi_.swap(xi2);
  compute_mirrors();
  // The history lives with the pair's owner (the lower index): move it where ownership changed
  // (xi_ji = -xi_ij exactly).
  for (int i = 0; i < n; ++i)
    for (int k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k)
      if (nbr_j_[k] < i && nbr_xi_[k].squaredNorm() > 0.0) {
        nbr_xi_[nbr_mirror_[k]] = -nbr_xi_[k];
        nbr_xi_[k].setZero();
      }
  mark_contacts_on();
  std::vector<Vec3> xb(n);
  for (int i = 0; i < n; ++i) xb[new_index[i]] = x_at_build_[i];
  x_at_build_.swap(xb);
  move_particle_data(new_index, n);
}

void SolidSystem::move_particle_data(const std::vector<int>& new_index, std::size_t n_new) {
  const std::size_t nw = walls_.size();
  if (nw > 0) {
    std::vector<Vec3> ref2(n_new * nw);
    std::vector<double> bud2(n_new * nw), gap2(n_new * nw), skip2(n_new * nw);
    std::vector<int> plane2(n_new * nw, -1);
    std::vector<std::vector<int>> tris2(n_new * nw);
    std::vector<WallSlot> slots2(n_new * nw * kWallSlots);
    for (std::size_t i = 0; i < new_index.size(); ++i) {
      if (new_index[i] < 0) continue;
      for (std::size_t w = 0; w < nw; ++w) {
        const std::size_t a = i * nw + w, b = new_index[i] * nw + w;
        ref2[b] = wc_ref_[a];
        bud2[b] = wc_budget_[a];
        gap2[b] = wc_gap_[a];
        skip2[b] = wc_skip2_[a];
        plane2[b] = wc_plane_[a];
        tris2[b].swap(wc_tris_[a]);
        for (int s = 0; s < kWallSlots; ++s)
          slots2[b * kWallSlots + s] = wall_slots_[a * kWallSlots + s];
      }
    }
    wc_ref_.swap(ref2);
    wc_budget_.swap(bud2);
    wc_gap_.swap(gap2);
    wc_skip2_.swap(skip2);
    wc_plane_.swap(plane2);
    wc_tris_.swap(tris2);
    wall_slots_.swap(slots2);
  }
  p_.compact(new_index, n_new);
}

void SolidSystem::compute_mirrors() {
  const int n = static_cast<int>(nbr_start_.size()) - 1;
  nbr_mirror_.resize(nbr_j_.size());
  nbr_own_start_.resize(n);
  // The lists are sorted: going through the owners i in order, the entry of i in j's list is
  // the next one not yet taken there (cursor[j]), if the lists are symmetric.
  std::vector<int>& cursor = new_start_;  // (scratch)
  cursor.assign(nbr_start_.begin(), nbr_start_.end() - 1);
  for (int i = 0; i < n; ++i) {
    const int k_end = nbr_start_[i + 1];
    int own = k_end;  // the first entry with j > i
    for (int k = k_end - 1; k >= nbr_start_[i] && nbr_j_[k] > i; --k) own = k;
    nbr_own_start_[i] = own;
    for (int k = nbr_start_[i]; k < k_end; ++k) {
      const int j = nbr_j_[k];
      const int c = cursor[j]++;
      if (c >= nbr_start_[j + 1] || nbr_j_[c] != i)
        throw Error("DEM: neighbour lists are not symmetric");
      nbr_mirror_[k] = c;
    }
  }
  owned_start_.assign(n + 1, 0);
  owned_.clear();
  for (int i = 0; i < n; ++i) {
    owned_start_[i] = static_cast<int>(owned_.size());
    for (int k = nbr_own_start_[i]; k < nbr_start_[i + 1]; ++k)
      owned_.push_back({k, i, nbr_j_[k], nbr_mirror_[k]});
  }
  owned_start_[n] = static_cast<int>(owned_.size());
  partner_start_.resize(n + 1);
  partner_k_.clear();
  for (int i = 0; i < n; ++i) {
    partner_start_[i] = static_cast<int>(partner_k_.size());
    for (int k = nbr_start_[i]; k < nbr_own_start_[i]; ++k) partner_k_.push_back(k);
  }
  partner_start_[n] = static_cast<int>(partner_k_.size());
  near_stale_ = true;  // built from the final state by the next step (build_near_list())
  // A new list starts with every pair "open"; on[] says which had a contact last evaluation.
  slot_on_.assign(nbr_j_.size(), 0);
  mark_contacts_on();
  // An entry holds the pair's force while in contact and zero otherwise (the pair loop's
  // invariant); the next force evaluation fills the contacts in.
  slot_fc_.assign(nbr_j_.size(), SlotForce{Vec3::Zero(), Vec3::Zero()});
  slot_m_.assign(nbr_j_.size(), Vec3::Zero());
  mirrors_stale_ = false;
}

void SolidSystem::mark_contacts_on() {
  // A pair with history (in its owner's entry) was in contact: both entries say so, the
  // partner's for its count (the pair loop updates them only where the contact opens or
  // closes, so a contact that goes on through a new list would otherwise not be counted).
  for (std::size_t k = 0; k < nbr_xi_.size(); ++k) slot_on_[k] = nbr_xi_[k].squaredNorm() > 0.0;
  for (std::size_t k = 0; k < nbr_xi_.size(); ++k)
    if (slot_on_[k]) slot_on_[nbr_mirror_[k]] = 1;
}

void SolidSystem::keep_room_after_arrays() {
  p_.for_each_field([](const char*, auto& a, bool) { keep_room_after(a); });
  keep_room_after(x_at_build_), keep_room_after(x_near_);
  keep_room_after(own_f_), keep_room_after(own_t_), keep_room_after(own_c_);
  keep_room_after(nbr_start_), keep_room_after(nbr_j_), keep_room_after(nbr_xi_);
  keep_room_after(nbr_mirror_), keep_room_after(nbr_own_start_);
  keep_room_after(owned_start_), keep_room_after(owned_);
  keep_room_after(partner_start_), keep_room_after(partner_k_);
  keep_room_after(near_start_), keep_room_after(near_end_), keep_room_after(near_);
  keep_room_after(near_partner_start_), keep_room_after(near_partner_end_);
  keep_room_after(near_partner_k_), keep_room_after(near_flag_);
  keep_room_after(slot_fc_), keep_room_after(slot_m_), keep_room_after(slot_on_);
  keep_room_after(wc_ref_), keep_room_after(wc_budget_), keep_room_after(wc_gap_);
  keep_room_after(wc_skip2_), keep_room_after(wc_plane_), keep_room_after(wall_slots_);
}

void SolidSystem::size_near_list() {
  // Room for every owned entry and every partner entry: a particle's near entries start where
  // its entries start in the full lists (less the ones before it that are not near), so a
  // thread can write those of its particles without knowing how many the others have.
  const int n = static_cast<int>(owned_start_.size()) - 1;
  near_.resize(owned_.size());
  near_partner_k_.resize(partner_k_.size());
  near_start_.resize(n);
  near_end_.resize(n);
  near_partner_start_.resize(n);
  near_partner_end_.resize(n);
  near_flag_.resize(nbr_j_.size());
  x_near_.resize(n);
}

void SolidSystem::build_near_list() {
  size_near_list();
  const int n = static_cast<int>(owned_start_.size()) - 1;
  build_near_owned(0, n);
  build_near_partners(0, n);
  near_stale_ = false;
}

void SolidSystem::build_near_owned(int b, int e) {
  // The owned entries whose pair is within the near gap now, or was in contact at the last
  // evaluation. The others are in the open state (no force, no history, not in contact): they
  // were left out of the last near list as well (or were tested then and found apart), and they
  // stay so until the particles have moved by enough to close the gap: testing them would
  // change nothing. The entries of particles [b, e) follow one another from owned_start_[b] on;
  // the partner's entry of each pair records whether it is near (for build_near_partners()).
  const Vec3* x = p_.x.data();
  const double* r = p_.radius.data();
  const int* on = slot_on_.data();
  int* flag = near_flag_.data();
  OwnedEntry* out = near_.data();
  // Within the gap: |d| - r_i - r_j < gap, tested on the squares with a margin of 1e-9 (so that
  // no rounding can leave out a pair within it; a pair kept in excess is tested and found
  // apart, which changes nothing).
  const double widen = 1.0 + 1e-9;
  // A shard leaves out the pairs of two ghosts (nothing it hands back depends on them): those
  // owned by the ghosts before its own particles (the ghosts after them are never tested). They
  // are left out in this one pass, so that the entries of consecutive particles still follow one
  // another: the contact test runs over them in one flat loop (from the first particle's start to
  // the last one's end), and would test again whatever a gap between two particles held.
  const int own_b = is_shard_ ? split_sums_[0] : 0, own_e = is_shard_ ? split_sums_[1] : 0;
  int m_out = b < e ? owned_start_[b] : 0;
  for (int i = b; i < e; ++i) {
    near_start_[i] = m_out;
    const bool ghost_before = i < own_b;
    for (int m = owned_start_[i]; m < owned_start_[i + 1]; ++m) {
      const OwnedEntry& en = owned_[m];
      const Vec3 d = any_periodic_ ? grid_.periodic_delta(x[i] - x[en.j]) : Vec3(x[i] - x[en.j]);
      const double reach = (r[i] + r[en.j] + near_gap_) * widen;
      const int c = (on[en.k] || d.squaredNorm() < reach * reach) &&
                    !(ghost_before && (en.j < own_b || en.j >= own_e));
      out[m_out] = en;
      m_out += c;
      flag[en.mk] = c;
    }
    near_end_[i] = m_out;
  }
}

void SolidSystem::build_near_partners(int b, int e) {
  // The partners' entries of the near pairs: j's entries of the pairs it does not own (a prefix
  // of its list, in the order of the owners) that the owner found near. Those of particles
  // [b, e) follow one another from partner_start_[b] on.
  const int* flag = near_flag_.data();
  const int* pk = partner_k_.data();
  int* out = near_partner_k_.data();
  int a_out = b < e ? partner_start_[b] : 0;
  for (int j = b; j < e; ++j) {
    near_partner_start_[j] = a_out;
    for (int a = partner_start_[j]; a < partner_start_[j + 1]; ++a) {
      const int k = pk[a];
      out[a_out] = k;
      a_out += flag[k];
    }
    near_partner_end_[j] = a_out;
    x_near_[j] = p_.x[j];
  }
}

int SolidSystem::lists_to_remake(const DriftBounds& b, bool have_build, bool rebuild_asked,
                                 bool near_stale) const {
  // The lists hold every pair closer than r_i + r_j + skin at the build, and a pair has closed
  // by at most |d_i - d_j| since (d: the displacements). That is bounded by twice the largest
  // displacement, and by the diagonal of the displacements' bounding box, which stays near zero
  // while the particles move together (a free fall). The lists hold while either is within the
  // skin.
  const double ex = b.hi[0] - b.lo[0], ey = b.hi[1] - b.lo[1], ez = b.hi[2] - b.lo[2];
  const bool moved_apart = !(ex * ex + ey * ey + ez * ez <= skin_ * skin_);
  if (rebuild_asked || !have_build || (b.max_d2 > 0.25 * skin_ * skin_ && moved_apart)) return 2;
  // Since the near list was made, a pair has closed by at most twice the largest displacement:
  // once that may be the near gap, the list is made again from the positions now (a cheap pass
  // over the owned entries).
  const double closed = 2.0 * std::sqrt(b.max_n2);
  return near_stale || !(closed < near_gap_) ? 1 : 0;
}

void SolidSystem::remake_lists(const DriftBounds& b, bool have_build, bool near_by_team) {
  const int what = lists_to_remake(b, have_build, need_rebuild_, near_stale_);
  if (what == 2) rebuild_neighbors();  // (which leaves the near list stale)
  if (any_rigid_ || any_periodic_) {   // (their drift is not the usual one)
    use_near_ = false;
    near_stale_ = true;
    return;
  }
  if (what > 0 && near_by_team) {
    size_near_list();  // (the team fills it in)
    near_stale_ = false;
  } else if (what > 0) {
    const double tn = now();
    build_near_list();
    near_team_ = 0;  // (one piece: right for any split, but made again by the first team)
    timings_.neighbor += now() - tn;  // timed with the builds
  }
  use_near_ = true;
}

void SolidSystem::even_split(std::vector<int>& split, int nt, int n) {
  split.resize(nt + 1);
  for (int t = 0; t <= nt; ++t) split[t] = static_cast<int>(static_cast<long long>(n) * t / nt);
}

void SolidSystem::rebalance(std::vector<int>& split, std::vector<double>& busy) {
  // Each thread's speed on its range (particles per busy second) over the last evaluations;
  // the ranges move half way towards the sizes at which all would be equally busy. A range
  // keeps at least a tenth of its even share, so that its speed stays measured.
  const int nt = static_cast<int>(busy.size()), n = split[nt];
  std::vector<double> speed(nt);
  double total = 0.0;
  for (int t = 0; t < nt; ++t) {
    speed[t] = (split[t + 1] - split[t]) / std::max(busy[t], 1e-9);
    total += speed[t];
    busy[t] = 0.0;
  }
  if (!(total > 0.0)) return;
  const double floor_size = 0.1 * n / nt;
  std::vector<double> size(nt);
  double sum = 0.0;
  for (int t = 0; t < nt; ++t) {
    const double now_size = split[t + 1] - split[t], target = n * speed[t] / total;
    size[t] = std::max(floor_size, now_size + 0.5 * (target - now_size));
    sum += size[t];
  }
  double acc = 0.0;
  for (int t = 0; t < nt; ++t) {
    split[t] = static_cast<int>(std::lround(n * acc / sum));
    acc += size[t];
  }
  split[nt] = n;
}

}  // namespace wetsep
