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
  if (i + 1 < static_cast<int>(cl_.nbr_start.size())) {
    int a = cl_.nbr_start[i];
    const int a_end = cl_.nbr_start[i + 1];
    for (int b = s0; b < static_cast<int>(js.size()) && a < a_end; ++b) {
      while (a < a_end && cl_.nbr_j[a] < js[b]) ++a;
      if (a < a_end && cl_.nbr_j[a] == js[b]) xis[b] = cl_.nbr_xi[a];
    }
  }
}

void SolidSystem::search_rows(int tid, int team, SpinBarrier& barrier) {
  const double t0 = now();
  if (tid == 0) {
    grid_.build(p_.x);
    cl_.row_parts.resize(team);
    cl_.rows_by_team = true;
  }
  barrier.wait(team);
  ContactLists::RowPart& part = cl_.row_parts[tid];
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
  cl_.new_start.assign(n + 1, 0);
  cl_.new_j.clear();
  cl_.new_xi.clear();
  if (cl_.rows_by_team) {  // the rows searched by the team (search_rows()), in order
    cl_.rows_by_team = false;
    int i = 0;
    for (ContactLists::RowPart& part : cl_.row_parts) {
      if (part.error) std::rethrow_exception(part.error);
      const int offset = static_cast<int>(cl_.new_j.size());
      for (const int s : part.start) cl_.new_start[i++] = offset + s;
      cl_.new_j.insert(cl_.new_j.end(), part.j.begin(), part.j.end());
      cl_.new_xi.insert(cl_.new_xi.end(), part.xi.begin(), part.xi.end());
    }
    if (i != n) throw Error("DEM: the neighbour search did not cover every particle");
  } else {
    grid_.build(p_.x);
    for (int i = 0; i < n; ++i) {
      cl_.new_start[i] = static_cast<int>(cl_.new_j.size());
      search_row(i, cl_.new_j, cl_.new_xi);
    }
  }
  cl_.new_start[n] = static_cast<int>(cl_.new_j.size());
  cl_.adopt_new_rows();
  if (mirrors)
    cl_.make_mirrors();
  else
    cl_.mirrors_stale = true;
  if (!pending_history_.empty()) {  // (particles put in by replace_particles())
    if (!mirrors) cl_.make_mirrors();
    apply_pair_history(pending_history_);
    pending_history_.clear();
  }
  cl_.x_at_build = p_.x;
  cl_.need_rebuild = false;
  one_particle_material_ = true;
  for (int i = 1; i < n; ++i) one_particle_material_ &= p_.material[i] == p_.material[0];
  ++timings_.neighbor_builds;
  timings_.neighbor += now() - t0;
}

Box SolidSystem::particle_cloud() const {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Box cloud{Vec3::Constant(inf), Vec3::Constant(-inf)};
  for (const Vec3& x : p_.x) {
    cloud.min = cloud.min.cwiseMin(x);
    cloud.max = cloud.max.cwiseMax(x);
  }
  return cloud;
}

void SolidSystem::sort_by_cell(const Box* whole_cloud) {
  const int n = static_cast<int>(p_.size());
  if (n < 1) return;
  if (cl_.need_rebuild || static_cast<int>(cl_.nbr_start.size()) != n + 1) rebuild_neighbors();
  // Order by cell with the longest extent of the particle cloud as the slowest coordinate: the
  // threads' static index ranges are then slabs across that axis, which share the fewest
  // neighbours (less data crossing between cores). Within a cell, by id (see order_cell).
  const Box cloud = whole_cloud ? *whole_cloud : particle_cloud();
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
  const std::uint64_t* const id = p_.id.data();
  std::sort(perm.begin(), perm.end(),
            [&](int a, int b) { return key[a] != key[b] ? key[a] < key[b] : id[a] < id[b]; });
  for (int i = 0; i < n; ++i) p_.order_cell[i] = key[i];
  std::vector<int> new_index(n);
  bool identity = true;
  for (int k = 0; k < n; ++k) {
    new_index[perm[k]] = k;
    identity = identity && perm[k] == k;
  }
  if (identity) return;
  cl_.renumber(perm, new_index);
  move_particle_data(new_index, n);
}

void SolidSystem::move_particle_data(const std::vector<int>& new_index, std::size_t n_new) {
  wc_.renumber(new_index, n_new);
  p_.compact(new_index, n_new);
}

void SolidSystem::keep_room_after_arrays() {
  p_.for_each_field([](const char*, auto& a, FieldUse) { keep_room_after(a); });
  cl_.keep_room();
  wc_.keep_room();
}

void SolidSystem::build_near_list() {
  const int n = static_cast<int>(cl_.owned_start.size()) - 1;
  cl_.size_near(n);
  build_near_owned(0, n);
  cl_.build_near_partners(0, n, p_.x.data());
  cl_.near_stale = false;
}

void SolidSystem::build_near_owned(int b, int e) {
  // (A shard leaves out the pairs of two ghosts: see ContactLists::build_near_owned().)
  const int own_b = is_shard_ ? split_sums_[0] : 0, own_e = is_shard_ ? split_sums_[1] : 0;
  cl_.build_near_owned(b, e, p_.x.data(), p_.radius.data(), any_periodic_ ? &grid_ : nullptr, own_b,
                       own_e);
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
  // A part of a run across processes also builds where a particle has moved by half the
  // interaction range, however the particles moved: it hands particles over to their new owners
  // at the builds, and its halos are wide enough for that displacement (solver/solid_parts.hpp).
  if (rebuild_asked || !have_build || (b.max_d2 > 0.25 * skin_ * skin_ && moved_apart) ||
      (build_on_move_ && b.max_d2 > kMigrationMove * kMigrationMove * cutoff_ * cutoff_))
    return 2;
  // Since the near list was made, a pair has closed by at most twice the largest displacement:
  // once that may be the near gap, the list is made again from the positions now (a cheap pass
  // over the owned entries).
  const double closed = 2.0 * std::sqrt(b.max_n2);
  return near_stale || !(closed < cl_.near_gap) ? 1 : 0;
}

void SolidSystem::remake_lists(const DriftBounds& own, bool have_build, bool near_by_team) {
  const DriftBounds& b = use_whole_bounds_ ? whole_bounds_ : own;
  const int what = lists_to_remake(b, have_build, cl_.need_rebuild, cl_.near_stale);
  if (what == 2) rebuild_neighbors();  // (which leaves the near list stale)
  if (any_rigid_ || any_periodic_) {   // (their drift is not the usual one)
    cl_.use_near = false;
    cl_.near_stale = true;
    return;
  }
  if (what > 0 && near_by_team) {
    cl_.size_near(static_cast<int>(cl_.owned_start.size()) - 1);  // (the team fills it in)
    cl_.near_stale = false;
  } else if (what > 0) {
    const double tn = now();
    build_near_list();
    cl_.near_team = 0;  // (one piece: right for any split, but made again by the first team)
    timings_.neighbor += now() - tn;  // timed with the builds
  }
  cl_.use_near = true;
}

}  // namespace wetsep
