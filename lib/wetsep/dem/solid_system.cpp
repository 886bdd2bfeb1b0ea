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
#include "wetsep/dem/damping.hpp"
#include "wetsep/geometry/closest_point.hpp"

namespace wetsep {

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Small fixed-capacity list of wall contacts of one particle with one wall.
struct WallHit {
  double d2;
  int tri;
  ClosestFeature feature;
  Vec3 c;  // closest point, wall reference frame
};
constexpr int kMaxHits = 32;

// The signed distance of q from a triangle's plane and the foot of the perpendicular. Not
// inlined on purpose: the flat-region path and the general path must get the same bits, and one
// compiled copy cannot round differently in two places (inlined, the compiler may contract or
// vectorise each use its own way).
[[gnu::noinline]] double plane_distance(const Vec3& n, double offset, const Vec3& q) {
  return n.dot(q) - offset;
}
[[gnu::noinline]] Vec3 plane_foot(const Vec3& q, double sd, const Vec3& n) {
  return q - sd * n;
}

// Unused room kept after every array the DEM step goes through (capacity beyond the size). Two
// threads share each array, a range each, and a core's hardware prefetchers run on past the end
// of the range it goes through: at the end of an array, into whatever follows it in memory,
// often the first lines of another array, which the other thread writes in the same step. That
// thread must then win those lines back in every loop, at a cache line's round trip between the
// cores each (0.3-0.5 us where the host places them far apart). Measured on the box bench in
// that placement: two threads 2.05 s without the room, 1.96-2.00 s with 4 KiB and 1.95-1.98 s
// with 16 KiB; one thread as fast as without. See docs/performance.md.
// How much wider a shard makes the bounds of a drift it did not do yet (relative, and metres),
// so that no rounding can make a displacement larger (see kick_predict_range()).
constexpr double kShardBoundsWiden = 1.0 + 1e-9, kShardBoundsPad = 1e-12;

template <class T>
void keep_room_after(std::vector<T>& v) {
  constexpr std::size_t room = SolidSystem::kArrayRoomBytes;
  const std::size_t want = v.size() + (room + sizeof(T) - 1) / sizeof(T);
  // An eighth more where it must move anyway: the lists grow from build to build while the
  // spheres settle, and each move is a copy of the array made just before (box bench: 0.029 s
  // of moves without it, 0.006 s with it).
  if (v.capacity() < want) v.reserve(want + v.size() / 8);
}

#if defined(__AVX2__)
// The gathers into the lanes, four contacts at a time: a vector as (x, y, z, 0), and four of them
// (rows) stored as the lanes' x, y and z (columns, 32-byte aligned).
inline __m256d load3(const Vec3& v) {
  return _mm256_maskload_pd(v.data(), _mm256_setr_epi64x(-1, -1, -1, 0));
}
// A product the compiler must round before it is used (no contraction into a fused
// multiply-add), as in the scalar code it stands for.
inline __m256d rounded_product(__m256d a, __m256d b) {
  __m256d p = _mm256_mul_pd(a, b);
  asm("" : "+x"(p));
  return p;
}
inline void store_columns(const __m256d* r, double* cx, double* cy, double* cz) {
  const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]);  // x0 x1 z0 z1
  const __m256d t1 = _mm256_unpackhi_pd(r[0], r[1]);  // y0 y1 0 0
  const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]);  // x2 x3 z2 z3
  const __m256d t3 = _mm256_unpackhi_pd(r[2], r[3]);  // y2 y3 0 0
  _mm256_store_pd(cx, _mm256_permute2f128_pd(t0, t2, 0x20));
  _mm256_store_pd(cy, _mm256_permute2f128_pd(t1, t3, 0x20));
  _mm256_store_pd(cz, _mm256_permute2f128_pd(t0, t2, 0x31));
}
#endif

// The queues of one thread: touching particle pairs and wall contacts waiting for a batched
// evaluation, one array per quantity (lanes).
constexpr int kLanes = 32;
struct LaneMaterials {  // per lane, when the lanes' pair materials differ
  alignas(64) int index[kLanes];
  alignas(64) double e_star[kLanes], g_star[kLanes], friction[kLanes], rolling[kLanes];
  alignas(64) double alpha_n[kLanes], beta_t[kLanes], cn_damp[kLanes], ct_damp[kLanes];
  // The common material when every contact of the step has the same one (decided for the whole
  // step, not per batch, so that a contact is computed the same way in whatever batch it
  // falls); otherwise fills the arrays.
  const PairMaterial* gather(const std::vector<PairMaterial>& pair, bool one_material) {
    if (one_material) return &pair[index[0]];
    for (int a = 0; a < kLanes; ++a) {
      const PairMaterial& pm = pair[index[a]];
      e_star[a] = pm.e_star;
      g_star[a] = pm.g_star;
      friction[a] = pm.friction;
      rolling[a] = pm.rolling_friction;
      alpha_n[a] = pm.alpha_n;
      beta_t[a] = pm.beta_t;
      cn_damp[a] = pm.cn_damp;
      ct_damp[a] = pm.ct_damp;
    }
    return nullptr;
  }
  // Lane a's material, member by member (a copy of the whole struct would not vectorise).
  [[gnu::always_inline]] void lane(int a, const PairMaterial& common, PairMaterial& pm) const {
    pm.clip_attractive = common.clip_attractive;
    pm.k_linear = common.k_linear;
    pm.kt_ratio = common.kt_ratio;
    pm.e_star = e_star[a];
    pm.g_star = g_star[a];
    pm.friction = friction[a];
    pm.rolling_friction = rolling[a];
    pm.alpha_n = alpha_n[a];
    pm.beta_t = beta_t[a];
    pm.cn_damp = cn_damp[a];
    pm.ct_damp = ct_damp[a];
  }
};
struct LaneOutput {
  alignas(64) double fx[kLanes], fy[kLanes], fz[kLanes], cx[kLanes], cy[kLanes], cz[kLanes];
  alignas(64) double mx[kLanes], my[kLanes], mz[kLanes];
  alignas(64) double hx[kLanes], hy[kLanes], hz[kLanes];  // the history, in and out
  [[gnu::always_inline]] void store(int a, const LaneContact& c) {
    fx[a] = c.fx;
    fy[a] = c.fy;
    fz[a] = c.fz;
    cx[a] = c.cx;
    cy[a] = c.cy;
    cz[a] = c.cz;
    mx[a] = c.mx;
    my[a] = c.my;
    mz[a] = c.mz;
  }
};
struct PairBatch {
  int k[kLanes], i[kLanes], mk[kLanes];
  alignas(64) double d2[kLanes], dx[kLanes], dy[kLanes], dz[kLanes], ri[kLanes], rj[kLanes];
  alignas(64) double mi[kLanes], mj[kLanes], dvx[kLanes], dvy[kLanes], dvz[kLanes];
  alignas(64) double wx[kLanes], wy[kLanes], wz[kLanes], ox[kLanes], oy[kLanes], oz[kLanes];
  LaneMaterials mat;
  LaneOutput out;
  void pad(int nb) {  // lanes nb.. as copies of lane 0 (nb > 0)
    for (double* f : {d2,  dx, dy, dz, ri, rj, mi, mj,     dvx,    dvy,
                      dvz, wx, wy, wz, ox, oy, oz, out.hx, out.hy, out.hz})
      for (int a = nb; a < kLanes; ++a) f[a] = f[0];
    for (int a = nb; a < kLanes; ++a) mat.index[a] = mat.index[0];
  }
};
struct WallBatch {
  int i[kLanes];
  Vec3* xi[kLanes];  // the history in the particle's wall slot
  alignas(64) double nx[kLanes], ny[kLanes], nz[kLanes], overlap[kLanes], r[kLanes], m[kLanes];
  alignas(64) double vx[kLanes], vy[kLanes], vz[kLanes], ox[kLanes], oy[kLanes], oz[kLanes];
  LaneMaterials mat;
  LaneOutput out;
  void pad(int nb) {  // lanes nb.. as copies of lane 0 (nb > 0)
    for (double* f : {nx, ny, nz, overlap, r, m, vx, vy, vz, ox, oy, oz, out.hx, out.hy, out.hz})
      for (int a = nb; a < kLanes; ++a) f[a] = f[0];
    for (int a = nb; a < kLanes; ++a) mat.index[a] = mat.index[0];
  }
};

// One vectorised loop over the lanes of a batch: with a common material or each lane's own.
// It always runs over all kLanes lanes (a partly filled batch is padded with copies of its first
// lane), so that every contact is computed by the same vector instructions wherever it falls in
// a batch: the results do not depend on how the contacts were grouped (thread count, neighbour
// list contents), which keeps restarts bit-identical.
template <class N, class T, class R>
void evaluate_pairs(PairBatch& b, const PairMaterial* common, const PairMaterial& any, double dt) {
  if (common) {
    for (int a = 0; a < kLanes; ++a)
      b.out.store(a, evaluate_contact_lane<N, T, R>(
                         *common, b.dx[a], b.dy[a], b.dz[a], b.d2[a], b.ri[a], b.rj[a], b.mi[a],
                         b.mj[a], b.dvx[a], b.dvy[a], b.dvz[a], b.wx[a], b.wy[a], b.wz[a], b.ox[a],
                         b.oy[a], b.oz[a], b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
  } else {
    for (int a = 0; a < kLanes; ++a) {
      PairMaterial pm;
      b.mat.lane(a, any, pm);
      b.out.store(a, evaluate_contact_lane<N, T, R>(
                         pm, b.dx[a], b.dy[a], b.dz[a], b.d2[a], b.ri[a], b.rj[a], b.mi[a], b.mj[a],
                         b.dvx[a], b.dvy[a], b.dvz[a], b.wx[a], b.wy[a], b.wz[a], b.ox[a], b.oy[a],
                         b.oz[a], b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
    }
  }
}
template <class N, class T, class R>
void evaluate_walls(WallBatch& b, const PairMaterial* common, const PairMaterial& any, double dt) {
  if (common) {
    for (int a = 0; a < kLanes; ++a)
      b.out.store(a,
                  contact_lane<N, T, R>(*common, b.nx[a], b.ny[a], b.nz[a], b.overlap[a], b.vx[a],
                                        b.vy[a], b.vz[a], b.ox[a], b.oy[a], b.oz[a], b.r[a], b.m[a],
                                        b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
  } else {
    for (int a = 0; a < kLanes; ++a) {
      PairMaterial pm;
      b.mat.lane(a, any, pm);
      b.out.store(a, contact_lane<N, T, R>(pm, b.nx[a], b.ny[a], b.nz[a], b.overlap[a], b.vx[a],
                                           b.vy[a], b.vz[a], b.ox[a], b.oy[a], b.oz[a], b.r[a],
                                           b.m[a], b.out.hx[a], b.out.hy[a], b.out.hz[a], dt));
    }
  }
}

}  // namespace

const std::vector<ContactModelInfo>& contact_model_registry() {
  static const std::vector<ContactModelInfo> registry = [] {
    std::vector<ContactModelInfo> r;
    auto add = [&](const char* family) {
      return [&r, family](auto piece) {
        using P = typename decltype(piece)::type;
        r.push_back({family, P::name, P::description});
      };
    };
    for_each_piece(NormalLaws{}, add("normal"));
    for_each_piece(TangentialLaws{}, add("tangential"));
    for_each_piece(RollingLaws{}, add("rolling"));
    return r;
  }();
  return registry;
}

double SolidSystem::rayleigh_time(double radius, double density, double young, double poisson) {
  const double g = young / (2.0 * (1.0 + poisson));
  return kPi * radius * std::sqrt(density / g) / (0.1631 * poisson + 0.8766);
}

SolidSystem::SolidSystem(const ContactModel& model, const std::vector<Material>& materials,
                         const std::vector<PairOverride>& pairs, const Vec3& gravity,
                         const Box& domain)
    : model_(model), gravity_(gravity), domain_(domain) {
  n_mat_ = static_cast<int>(materials.size());
  if (n_mat_ == 0) throw Error("DEM: no materials defined");
  // The pieces the model names: their evaluation (every combination is compiled, twice: the
  // evaluation and a shard's, see steps_by_shards()) and the normal law's traits.
  NormalExponents law{0.0, 0.0};
  bool needs_linear_stiffness = false;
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
  wc_ref_.assign(p_.size() * walls_.size(), Vec3::Zero());
  wc_budget_.assign(p_.size() * walls_.size(), -1.0);
  wc_gap_.assign(p_.size() * walls_.size(), -1.0);
  wc_skip2_.assign(p_.size() * walls_.size(), -1.0);
  wc_plane_.assign(p_.size() * walls_.size(), -1);
  wc_tris_.assign(p_.size() * walls_.size(), {});
  wall_slots_.assign(p_.size() * walls_.size() * kWallSlots,
                     WallSlot{Vec3::Zero(), Vec3::Zero(), 0});
}

void SolidSystem::set_max_diameter(double d) {
  if (d <= max_d_ && grid_.dims()[0] > 0 && cutoff_ > 0.0) return;
  max_d_ = d;
  skin_ = 0.2 * d;
  near_gap_ = 0.125 * skin_;
  cutoff_ = d + skin_;
  grid_.setup(domain_, cutoff_, periodic_);
  need_rebuild_ = true;
}

void SolidSystem::set_periodic(std::array<bool, 3> periodic) {
  periodic_ = periodic;
  any_periodic_ = periodic[0] || periodic[1] || periodic[2];
  if (cutoff_ > 0.0) grid_.setup(domain_, cutoff_, periodic_);
  need_rebuild_ = true;
}

void SolidSystem::sync_sizes() {
  const std::size_t n = p_.size(), nw = walls_.size();
  wc_ref_.resize(n * nw, Vec3::Zero());
  wc_budget_.resize(n * nw, -1.0);
  wc_gap_.resize(n * nw, -1.0);
  wc_skip2_.resize(n * nw, -1.0);
  wc_plane_.resize(n * nw, -1);
  wc_tris_.resize(n * nw);
  wall_slots_.resize(n * nw * kWallSlots, WallSlot{Vec3::Zero(), Vec3::Zero(), 0});
  need_rebuild_ = true;
}

double SolidSystem::max_displacement2() const {
  const std::size_t n = std::min(p_.size(), x_at_build_.size());
  double m = 0.0;
  for (std::size_t i = 0; i < n; ++i) m = std::max(m, (p_.x[i] - x_at_build_[i]).squaredNorm());
  return m;
}

void SolidSystem::search_row(int i, std::vector<int>& js, std::vector<Vec3>& xis) const {
  const int s0 = static_cast<int>(js.size());
  const double* r = p_.radius.data();
  const Vec3 xi = p_.x[i];
  grid_.for_each_near(xi, [&](int j) {
    if (j == i) return;
    const double reach = r[i] + r[j] + skin_;
    const Vec3 d = any_periodic_ ? grid_.periodic_delta(xi - p_.x[j]) : Vec3(xi - p_.x[j]);
    if (d.squaredNorm() < reach * reach) js.push_back(j);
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

void SolidSystem::refresh_wall_cache(int i, int w) {
  const std::size_t k = static_cast<std::size_t>(i) * walls_.size() + w;
  const MeshWall& wall = *walls_[w];
  const Vec3 q = wall_pose_[w].to_reference(p_.x[i]);
  const double r = p_.radius[i];
  const double reach = r + skin_;
  wc_ref_[k] = q;
  wc_tris_[k].clear();
  wc_plane_[k] = -1;
  const double d2 = wall.tree().squared_distance(q);
  if (d2 > reach * reach) {
    // Too far to touch anything until it has moved (relative to the wall) by d - r.
    wc_budget_[k] = std::sqrt(d2) - r;
    wc_gap_[k] = wc_budget_[k];
    wc_skip2_[k] = wc_budget_[k] * wc_budget_[k];
  } else {
    auto& tris = wc_tris_[k];
    wall.tree().triangles_in_box(q - Vec3::Constant(reach), q + Vec3::Constant(reach), tris);
    // Keep only the triangles really within reach (the box query returns a superset).
    const TriMesh& mesh = wall.reference_mesh();
    std::size_t kept = 0;
    double min_d2 = reach * reach;
    for (int t : tris) {
      const auto& tri = mesh.triangles[t];
      ClosestFeature feat;
      const Vec3 c = closest_point_on_triangle(q, mesh.vertices[tri[0]], mesh.vertices[tri[1]],
                                               mesh.vertices[tri[2]], feat);
      const double dc2 = (q - c).squaredNorm();
      if (dc2 < reach * reach) {
        tris[kept++] = t;
        min_d2 = std::min(min_d2, dc2);
      }
    }
    // No contact is possible before the particle has moved by this gap (negative: touching).
    wc_gap_[k] = std::sqrt(min_d2) - r;
    tris.resize(kept);
    std::sort(tris.begin(), tris.end());
    wc_budget_[k] = skin_;
    wc_skip2_[k] = wc_gap_[k] > 0.0 ? wc_gap_[k] * wc_gap_[k] : -1.0;
    wc_plane_[k] = plane_contact_triangle(wall, q, tris);
  }
}

int SolidSystem::plane_contact_triangle(const MeshWall& wall, const Vec3& q,
                                        const std::vector<int>& tris) const {
  if (tris.empty()) return -1;
  const Vec3* pn = wall.plane_normals().data();
  const double* pd = wall.plane_offsets().data();
  const TriMesh& mesh = wall.reference_mesh();
  // Every candidate in one plane (the general path would keep one contact of them: the others
  // share its edges or lie in its plane)...
  const int t0 = tris[0];
  const double tol = 1e-9 * std::max(1.0, std::abs(pd[t0]));
  for (int t : tris)
    if ((pn[t] - pn[t0]).squaredNorm() > 1e-18 || std::abs(pd[t] - pd[t0]) > tol) return -1;
  // ... and the foot of the perpendicular inside one of them, at least a skin from its edges:
  // until the next refresh (a move of less than the skin) the closest point of the wall is that
  // foot.
  for (int t : tris) {
    const auto& tri = mesh.triangles[t];
    const Vec3 foot = q - (pn[t].dot(q) - pd[t]) * pn[t];
    bool inside = true;
    for (int e = 0; e < 3 && inside; ++e) {
      const Vec3& a = mesh.vertices[tri[e]];
      const Vec3& b = mesh.vertices[tri[(e + 1) % 3]];
      const Vec3& c = mesh.vertices[tri[(e + 2) % 3]];
      Vec3 m = pn[t].cross(b - a);
      const double len = m.norm();
      if (!(len > 0.0)) return -1;  // a degenerate triangle: the general path
      m /= len;
      if (m.dot(c - a) < 0.0) m = -m;  // towards the inside
      inside = m.dot(foot - a) >= skin_;
    }
    if (inside) return t;
  }
  return -1;
}

int SolidSystem::wall_patches(int i, std::size_t w, const Vec3& q, WallPatch* out) const {
  const MeshWall& wall = *walls_[w];
  const std::size_t kw = static_cast<std::size_t>(i) * walls_.size() + w;
  const auto& cand = wc_tris_[kw];
  const double r = p_.radius[i];
  if (const int t = wc_plane_[kw]; t >= 0) {
    // A flat region (see plane_contact_triangle): the contact is with the plane.
    const Vec3& n = wall.plane_normals()[t];
    const double sd = plane_distance(n, wall.plane_offsets()[t], q);
    if (sd * sd >= r * r) return 0;
    out[0].n_ref = sd >= 0.0 ? n : Vec3(-n);
    out[0].c_ref = plane_foot(q, sd, n);
    out[0].distance = std::abs(sd);
    return 1;
  }
  // Narrow phase: exact closest points on the candidate triangles.
  WallHit hits[kMaxHits];
  int nh = 0;
  const TriMesh& mesh = wall.reference_mesh();
  const Vec3* pn = wall.plane_normals().data();
  const double* pd = wall.plane_offsets().data();
  for (int t : cand) {
    // A triangle whose plane is at least r away cannot touch the sphere.
    const double sd = plane_distance(pn[t], pd[t], q);
    if (sd * sd >= r * r) continue;
    const auto& tri = mesh.triangles[t];
    ClosestFeature feat;
    Vec3 c = closest_point_on_triangle(q, mesh.vertices[tri[0]], mesh.vertices[tri[1]],
                                       mesh.vertices[tri[2]], feat);
    double d2;
    if (feat.kind == ClosestFeature::Kind::face) {
      // The foot of the perpendicular, computed as the flat-region path computes it (the two
      // give the same bits).
      c = plane_foot(q, sd, pn[t]);
      d2 = sd * sd;
    } else {
      d2 = (q - c).squaredNorm();
    }
    if (d2 >= r * r) continue;
    if (nh < kMaxHits) {
      hits[nh++] = {d2, t, feat, c};
    } else {  // keep the closest kMaxHits (a mesh much finer than the contact disc)
      int far = 0;
      for (int h = 1; h < nh; ++h)
        if (hits[h].d2 > hits[far].d2) far = h;
      if (d2 < hits[far].d2) hits[far] = {d2, t, feat, c};
    }
  }
  if (nh == 0) return 0;
  // One contact per surface patch. Closest first; a hit is dropped when its edge or vertex
  // belongs to a triangle already accepted (a sphere across a shared edge or vertex), or when
  // its point lies on or behind the plane of an accepted contact (flat or convex regions).
  for (int a = 1; a < nh; ++a)  // insertion sort: a handful of hits
    for (int b = a; b > 0 && (hits[b].d2 < hits[b - 1].d2 ||
                              (hits[b].d2 == hits[b - 1].d2 && hits[b].tri < hits[b - 1].tri));
         --b)
      std::swap(hits[b], hits[b - 1]);
  int accepted[kWallSlots];
  int na = 0;
  const double tol = 1e-2 * r;
  for (int h = 0; h < nh && na < kWallSlots; ++h) {
    const WallHit& hit = hits[h];
    const auto& tri = mesh.triangles[hit.tri];
    bool keep = true;
    for (int a = 0; a < na && keep; ++a) {
      const WallHit& acc = hits[accepted[a]];
      const auto& at = mesh.triangles[acc.tri];
      auto in_acc = [&](int v) { return v == at[0] || v == at[1] || v == at[2]; };
      if (hit.feature.kind == ClosestFeature::Kind::vertex) {
        if (in_acc(tri[hit.feature.index])) keep = false;
      } else if (hit.feature.kind == ClosestFeature::Kind::edge) {
        const int e = hit.feature.index;
        if (in_acc(tri[(e + 1) % 3]) && in_acc(tri[(e + 2) % 3])) keep = false;
      }
      if (keep && (hit.c - acc.c).dot(out[a].n_ref) <= tol) keep = false;
    }
    if (!keep) continue;
    const double d = std::sqrt(hit.d2);  // a face: sqrt(sd^2) = |sd| exactly
    Vec3 nh_ref;
    if (hit.feature.kind == ClosestFeature::Kind::face)
      nh_ref =
          plane_distance(pn[hit.tri], pd[hit.tri], q) >= 0.0 ? pn[hit.tri] : Vec3(-pn[hit.tri]);
    else
      nh_ref = d > 1e-12 * r ? Vec3((q - hit.c) / d) : mesh.normal(hit.tri);
    // A finely meshed concave fillet: facets whose normals are within 30 degrees of an accepted
    // contact belong to the same patch.
    for (int a = 0; a < na && keep; ++a)
      if (nh_ref.dot(out[a].n_ref) > 0.866) keep = false;
    if (!keep) continue;
    out[na].n_ref = nh_ref;
    out[na].c_ref = hit.c;
    out[na].distance = d;
    accepted[na++] = h;
  }
  return na;
}

template <class Push>
void SolidSystem::wall_contact(int i, std::size_t w, double moved2, Push&& push) {
  const std::size_t nw = walls_.size();
  const double r = p_.radius[i];
  const MeshWall& wall = *walls_[w];
  const WallPose& pose = wall_pose_[w];
  const std::size_t k = static_cast<std::size_t>(i) * nw + w;
  const Vec3 q = pose.to_reference(p_.x[i]);
  const double budget = wc_budget_[k];
  if (budget < 0.0 || moved2 >= budget * budget) {
    const double tr = now();
    refresh_wall_cache(i, static_cast<int>(w));
    moved2 = 0.0;  // (q - q).squaredNorm()
    const double dtr = now() - tr;
#pragma omp atomic
    ++timings_.wall_cache_refreshes;
#pragma omp atomic
    timings_.wall_cache_time += dtr;
  }
  WallSlot* slots = &wall_slots_[k * kWallSlots];
  if (moved2 < wc_skip2_[k]) {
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
  if (const int t = wc_plane_[k]; t >= 0 && !slots[1].used) {
    // A flat region (see plane_contact_triangle) and at most one slot in use: what
    // wall_patches() and the matching below give for one patch, without their arrays.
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
    wc_skip2_[k] = -1.0;   // a slot in use: tested at every step until the refresh
    if (!wall.moving()) {  // (emit() for a wall at rest, without the call)
      push(i, &s0.xi, n_ref, r - std::abs(sd), Vec3(p_.v[i] - r * p_.omega[i].cross(n_ref)),
           p_.omega[i], pm);
      return;
    }
    emit(n_ref, std::abs(sd), plane_foot(q, sd, pn), s0);
    return;
  }
  WallPatch patches[kWallSlots];
  const int na = wall_patches(i, w, q, patches);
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
  if (na > 0) wc_skip2_[k] = -1.0;  // a slot in use: tested at every step until the refresh
  // The contacts wait in the thread's queue; the slot keeps their history.
  for (int a = 0; a < na; ++a)
    emit(patches[a].n_ref, patches[a].distance, patches[a].c_ref, slots[a]);
}

void SolidSystem::keep_room_after_arrays() {
  SolidParticles& p = p_;
  keep_room_after(p.id), keep_room_after(p.cls), keep_room_after(p.material);
  keep_room_after(p.radius), keep_room_after(p.mass), keep_room_after(p.inv_mass);
  keep_room_after(p.inv_inertia), keep_room_after(p.x), keep_room_after(p.v);
  keep_room_after(p.omega), keep_room_after(p.force), keep_room_after(p.torque);
  keep_room_after(p.f_ext), keep_room_after(p.contacts);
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

template <bool Store>
void SolidSystem::drift_range(int b, int e, double h, double dt, DriftBounds& out) {
  Vec3* const X = p_.x.data();
  Vec3* const V = p_.v.data();
  Vec3* const W = p_.omega.data();
  const Vec3* const F = p_.force.data();
  const Vec3* const F_ext = p_.f_ext.data();
  const Vec3* const TQ = p_.torque.data();
  const Vec3* const X0 = x_at_build_.data();
  const Vec3* const XN = x_near_.data();
  const double* const inv_m = p_.inv_mass.data();
  const double* const inv_i = p_.inv_inertia.data();
  constexpr double inf = std::numeric_limits<double>::infinity();
  double max_d2 = 0.0, max_n2 = 0.0;
  double dlo_x = inf, dlo_y = inf, dlo_z = inf, dhi_x = -inf, dhi_y = -inf, dhi_z = -inf;
  for (int i = b; i < e; ++i) {  // without branches
    const Vec3 vi = V[i] + (h * inv_m[i]) * (F[i] + F_ext[i]);
    const Vec3 xi = X[i] + dt * vi;
    if constexpr (Store) {
      V[i] = vi;
      W[i] += (h * inv_i[i]) * TQ[i];
      X[i] = xi;
    }
    const Vec3 d = xi - X0[i];
    max_d2 = std::max(max_d2, d.squaredNorm());
    dlo_x = std::min(dlo_x, d.x());
    dlo_y = std::min(dlo_y, d.y());
    dlo_z = std::min(dlo_z, d.z());
    dhi_x = std::max(dhi_x, d.x());
    dhi_y = std::max(dhi_y, d.y());
    dhi_z = std::max(dhi_z, d.z());
    max_n2 = std::max(max_n2, (xi - XN[i]).squaredNorm());
  }
  out = {max_d2, max_n2, {dlo_x, dlo_y, dlo_z}, {dhi_x, dhi_y, dhi_z}};
}

template <bool Speeds>
void SolidSystem::kick_range(int b, int e, double kick, double lim2, StepPart& out,
                             double* speeds) {
  Vec3* const V = p_.v.data();
  Vec3* const W = p_.omega.data();
  const Vec3* const x = p_.x.data();
  const Vec3* const force = p_.force.data();
  const Vec3* const torque = p_.torque.data();
  const Vec3* const F_ext = p_.f_ext.data();
  const double* const inv_m = p_.inv_mass.data();
  const double* const inv_i = p_.inv_inertia.data();
  int n_bad = 0;
  double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x, lo_z = lo_x;
  double hi_x = -lo_x, hi_y = -lo_x, hi_z = -lo_x;
  double max_v2 = 0.0, max_a2 = 0.0;  // (Speeds)
  for (int i = b; i < e; ++i) {
    const Vec3 vi = V[i] + (kick * inv_m[i]) * (force[i] + F_ext[i]);
    if constexpr (Speeds) {
      max_v2 = std::max(max_v2, vi.squaredNorm());
      max_a2 = std::max(max_a2, (inv_m[i] * (force[i] + F_ext[i])).squaredNorm());
    }
    const Vec3 wi = W[i] + (kick * inv_i[i]) * torque[i];
    V[i] = vi;
    W[i] = wi;
    const Vec3 xi = x[i];
    lo_x = std::min(lo_x, xi.x());
    lo_y = std::min(lo_y, xi.y());
    lo_z = std::min(lo_z, xi.z());
    hi_x = std::max(hi_x, xi.x());
    hi_y = std::max(hi_y, xi.y());
    hi_z = std::max(hi_z, xi.z());
    // Without branches: a sum with a non-finite term is not finite (t - t is then NaN).
    const double t = xi.sum() + vi.sum() + wi.sum();
    n_bad += !(vi.squaredNorm() <= lim2) | !(t - t == 0.0);
  }
  out = {n_bad, {lo_x, lo_y, lo_z}, {hi_x, hi_y, hi_z}};
  if constexpr (Speeds) speeds[0] = max_v2, speeds[1] = max_a2;
}

template <class N, class T, class R, bool Shard>
void SolidSystem::forces_impl(double dt, double kick, const Drift* drift) {
  if (!Shard && mirrors_stale_) compute_mirrors();
  const int n = static_cast<int>(p_.size());
  keep_room_after_arrays();  // (before the pointers are taken)
  double t0 = now();         // the start of the force evaluation (after the drift, if any)
  const Vec3* x = p_.x.data();
  const Vec3* v = p_.v.data();
  const Vec3* om = p_.omega.data();
  const double* rad = p_.radius.data();
  const double* mass = p_.mass.data();
  const int* mat = p_.material.data();
  if (drift) use_near_ = true;  // (the usual step: see step())
  // The lists, as they are now (again after a remake that follows the drift).
  Vec3* hist;
  // (A particle's entries are [start[i], end[i]); those of consecutive particles follow one
  // another within the range of one thread.)
  const int *owned_start, *owned_end, *partner_start, *partner_end, *partner_k;
  const OwnedEntry* owned;
  SlotForce* sfc;
  Vec3* sm;
  int* on;
  bool one_pair_material, one_wall_material;
  auto load_lists = [&]() {
    hist = nbr_xi_.data();
    // The owned entries to test: all, or the near ones (see build_near_list()).
    owned_start = use_near_ ? near_start_.data() : owned_start_.data();
    owned_end = use_near_ ? near_end_.data() : owned_start_.data() + 1;
    owned = use_near_ ? near_.data() : owned_.data();
    // The partners' entries to sum: all, or those of the near pairs (the others hold zero).
    partner_start = use_near_ ? near_partner_start_.data() : partner_start_.data();
    partner_end = use_near_ ? near_partner_end_.data() : partner_start_.data() + 1;
    partner_k = use_near_ ? near_partner_k_.data() : partner_k_.data();
    sfc = slot_fc_.data();
    sm = slot_m_.data();
    on = slot_on_.data();
    // Do all particles (and all walls) share one material? (Known since the last neighbour
    // build: particles are added and removed only with a rebuild.)
    one_pair_material = one_particle_material_;
    one_wall_material = one_particle_material_;
    for (const auto& w : walls_) one_wall_material &= w->material() == walls_[0]->material();
  };
  load_lists();
  if (own_f_.size() < static_cast<std::size_t>(n)) {
    own_f_.resize(n);
    own_t_.resize(n);
    own_c_.resize(n);
  }
  Vec3* own_f = own_f_.data();
  Vec3* own_t = own_t_.data();
  int* own_c = own_c_.data();
  Vec3* force = p_.force.data();
  Vec3* torque = p_.torque.data();
  int* contacts = p_.contacts.data();
  const int n_mat = n_mat_;
  const PairMaterial& any_pm = pair_[0];  // the constants common to all pairs
  const bool has_walls = !walls_.empty();
  const bool periodic = any_periodic_;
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
  // phase together (see rebalance()); what a particle gets does not depend on which thread
  // computes it.
  // (A shard is one thread's: its ranges are set by make_shard().)
  const int nt = n > 200 && !Shard ? std::max(1, threads_) : 1;
  if (!Shard && (static_cast<int>(split_pairs_.size()) != nt + 1 || split_pairs_.back() != n)) {
    even_split(split_pairs_, nt, n);
    even_split(split_sums_, nt, n);
    near_stale_ = true;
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
        int b = 0, e = 0;
        range(split_sums_, b, e);
        drift_range<true>(b, e, kick, drift->dt, drift_parts_[tid]);
        // (Read before the barrier: after it the master may remake the lists.)
        // (A near list made by a team of another size, or for other splits, is stale.)
        const bool rebuild_asked = need_rebuild_, near_stale = near_stale_ || near_team_ != team;
        if (tid == 0) set_wall_time(step_time);
        barrier.wait(team);
        // Every thread combines the bounds and decides alike.
        DriftBounds all = drift_parts_[0];
        for (int t = 1; t < team; ++t) {
          const DriftBounds& p = drift_parts_[t];
          all.max_d2 = std::max(all.max_d2, p.max_d2);
          all.max_n2 = std::max(all.max_n2, p.max_n2);
          for (int c = 0; c < 3; ++c) {
            all.lo[c] = std::min(all.lo[c], p.lo[c]);
            all.hi[c] = std::max(all.hi[c], p.hi[c]);
          }
        }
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
              if (near_team_ != team) near_stale_ = true;  // (as every thread decided above)
              remake_lists(all, true, true);               // (the near list below, by the team)
              keep_room_after_arrays();  // (before load_lists() takes the pointers again)
              near_team_ = team;
              load_lists();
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
          if (remake_failed) break;  // (the same in every thread, after the barrier)
          // The near list: each thread makes the entries of its particles in the two phases,
          // where it reads them (they stay in its cache).
          const double tn = now();
          int bp = 0, ep = 0, bs = 0, es = 0;
          range(split_pairs_, bp, ep);
          range(split_sums_, bs, es);
          build_near_owned(bp, ep);
          barrier.wait(team);  // (a partner's entry may be another thread's)
          build_near_partners(bs, es);
          barrier.wait(team);
          if (tid == 0) {
            t0 = now();  // (the force evaluation starts here)
            t_pairs_done = t0;
            timings_.neighbor += t0 - tn;
          }
        }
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
      constexpr int kQueue = 256;
      OwnedEntry qe[kQueue];
      double qd2[kQueue];
      int nq = 0;
      PairBatch pb;
      // What the lanes hold but no law reads: zero once, not per contact.
      if constexpr (!R::active)
        for (int a = 0; a < kLanes; ++a) pb.ox[a] = pb.oy[a] = pb.oz[a] = 0.0;
      if (one_pair_material && n > 0)  // every lane's material is that of the first particle
        for (int a = 0; a < kLanes; ++a) pb.mat.index[a] = mat[0] * n_mat + mat[0];
      // Evaluate the np queued contacts from position q0 (np <= kLanes).
      auto evaluate_queued = [&](int q0, int np) {
        const Vec3* const X = x;
        const Vec3* const V = v;
        const Vec3* const OM = om;
        int a = 0;
#if defined(__AVX2__)
        if (!periodic)
          for (; a + 4 <= np; a += 4) {  // the vectors four contacts at a time, as columns
            __m256d d[4], dv[4], w[4], h[4];
            for (int l = 0; l < 4; ++l) {
              const OwnedEntry& e = qe[q0 + a + l];
              const int k = e.k, i = e.i, j = e.j;
              pb.k[a + l] = k;
              pb.i[a + l] = i;
              pb.mk[a + l] = e.mk;
              pb.d2[a + l] = qd2[q0 + a + l];
              const double ri = rad[i], rj = rad[j];
              pb.ri[a + l] = ri;
              pb.rj[a + l] = rj;
              pb.mi[a + l] = mass[i];
              pb.mj[a + l] = mass[j];
              d[l] = _mm256_sub_pd(load3(X[i]), load3(X[j]));
              dv[l] = _mm256_sub_pd(load3(V[i]), load3(V[j]));
              w[l] = _mm256_fmadd_pd(_mm256_set1_pd(rj), load3(OM[j]),  // rj wj + (ri wi)
                                     rounded_product(_mm256_set1_pd(ri), load3(OM[i])));
              h[l] = load3(hist[k]);
              if (!one_pair_material) pb.mat.index[a + l] = mat[i] * n_mat + mat[j];
            }
            store_columns(d, pb.dx + a, pb.dy + a, pb.dz + a);
            store_columns(dv, pb.dvx + a, pb.dvy + a, pb.dvz + a);
            store_columns(w, pb.wx + a, pb.wy + a, pb.wz + a);
            store_columns(h, pb.out.hx + a, pb.out.hy + a, pb.out.hz + a);
            if constexpr (R::active)
              for (int l = 0; l < 4; ++l) {
                const OwnedEntry& e = qe[q0 + a + l];
                const Vec3 orel = OM[e.i] - OM[e.j];
                pb.ox[a + l] = orel.x();
                pb.oy[a + l] = orel.y();
                pb.oz[a + l] = orel.z();
              }
          }
#endif
        for (; a < np; ++a) {
          const OwnedEntry& e = qe[q0 + a];
          const int k = e.k, i = e.i, j = e.j;
          pb.k[a] = k;
          pb.i[a] = i;
          pb.mk[a] = e.mk;
          pb.d2[a] = qd2[q0 + a];  // the evaluation uses this very value (no second rounding)
          const Vec3 d = periodic ? grid_.periodic_delta(X[i] - X[j]) : Vec3(X[i] - X[j]);
          pb.dx[a] = d.x();
          pb.dy[a] = d.y();
          pb.dz[a] = d.z();
          const double ri = rad[i], rj = rad[j];
          pb.ri[a] = ri;
          pb.rj[a] = rj;
          pb.mi[a] = mass[i];
          pb.mj[a] = mass[j];
          const Vec3 dv = V[i] - V[j];
#if defined(__AVX2__)
          // As the four-lane path computes it (one rounding fewer in the rj term).
          const Vec3 w(std::fma(rj, OM[j].x(), ri * OM[i].x()),
                       std::fma(rj, OM[j].y(), ri * OM[i].y()),
                       std::fma(rj, OM[j].z(), ri * OM[i].z()));
#else
          const Vec3 w = ri * OM[i] + rj * OM[j];
#endif
          pb.dvx[a] = dv.x();
          pb.dvy[a] = dv.y();
          pb.dvz[a] = dv.z();
          pb.wx[a] = w.x();
          pb.wy[a] = w.y();
          pb.wz[a] = w.z();
          if constexpr (R::active) {  // (without rolling resistance they stay zero, from below)
            const Vec3 orel = OM[i] - OM[j];
            pb.ox[a] = orel.x();
            pb.oy[a] = orel.y();
            pb.oz[a] = orel.z();
          }
          pb.out.hx[a] = hist[k].x();
          pb.out.hy[a] = hist[k].y();
          pb.out.hz[a] = hist[k].z();
          if (!one_pair_material) pb.mat.index[a] = mat[i] * n_mat + mat[j];
        }
        pb.pad(np);
        evaluate_pairs<N, T, R>(pb, pb.mat.gather(pair_, one_pair_material), any_pm, dt);
        Vec3* const H = hist;
        SlotForce* const SFC = sfc;
        Vec3* const OF = own_f;
        Vec3* const OT = own_t;
        for (int a = 0; a < np; ++a) {
          const int k = pb.k[a], i = pb.i[a], mk = pb.mk[a];
          H[k] = Vec3(pb.out.hx[a], pb.out.hy[a], pb.out.hz[a]);
          const Vec3 f(pb.out.fx[a], pb.out.fy[a], pb.out.fz[a]);
          const Vec3 c(pb.out.cx[a], pb.out.cy[a], pb.out.cz[a]);
          SFC[mk] = {f, c};  // in the partner's entry, where its sum reads it
          OF[i] += f;
          OT[i] += pb.ri[a] * c;
          if constexpr (R::active) {
            const Vec3 m(pb.out.mx[a], pb.out.my[a], pb.out.mz[a]);
            sm[mk] = m;
            OT[i] += m;
          }
          ++own_c[i];
        }
      };
      // Evaluate the queue in full batches (all: the rest too, padded); the rest moves to the
      // front.
      auto drain = [&](bool all) {
        int q0 = 0;
        for (; q0 + kLanes <= nq; q0 += kLanes) evaluate_queued(q0, kLanes);
        if (all && q0 < nq) evaluate_queued(q0, nq - q0), q0 = nq;
        for (int a = q0; a < nq; ++a) qe[a - q0] = qe[a], qd2[a - q0] = qd2[a];
        nq -= q0;
      };
      const CellGrid& grid = grid_;
      // The thread's particles in the pair phase: their sums start at zero.
      int mine_begin = 0, mine_end = 0;
      range(split_pairs_, mine_begin, mine_end);
      for (int i = mine_begin; i < mine_end; ++i) {
        own_f[i].setZero();
        own_t[i].setZero();
        own_c[i] = 0;
      }
      // The contact test runs over the owned entries of those particles in one flat loop (owner
      // and entry per owned entry, in the lists' order), without a loop per particle.
      const bool any_mine = mine_begin < mine_end;  // (none after a failed remake)
      const int m_end = any_mine ? owned_end[mine_end - 1] : 0;
      for (int m = any_mine ? owned_start[mine_begin] : 0; m < m_end;) {
        // As many entries as the queue has room for.
        const int chunk_end = std::min(m_end, m + (kQueue - nq));
        int nql = nq;
        // The entry's result: queued if touching; its state updated when it changes.
        auto tested = [&](const OwnedEntry& e, double dist2, int c) {
          qe[nql] = e;
          qd2[nql] = dist2;
          nql += c;
          if (on[e.k] != c) {  // a contact closes or opens (rare, so predictable)
            on[e.k] = c;       // the owner's entry: in contact at this evaluation
            on[e.mk] = c;      // and the partner's, for its count
            if (!c) {          // opens: no force, no history
              hist[e.k].setZero();
              sfc[e.mk].f.setZero();
              sfc[e.mk].c.setZero();
              if constexpr (R::active) sm[e.mk].setZero();
            }
          }
        };
#if defined(__AVX2__)
        if (!periodic)  // four entries at a time, the distances as Eigen's squaredNorm() has them
          for (; m + 4 <= chunk_end; m += 4) {
            const OwnedEntry* e = owned + m;
            __m256d r[4];
            for (int l = 0; l < 4; ++l) r[l] = _mm256_sub_pd(load3(x[e[l].i]), load3(x[e[l].j]));
            const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]), t1 = _mm256_unpackhi_pd(r[0], r[1]);
            const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]), t3 = _mm256_unpackhi_pd(r[2], r[3]);
            const __m256d dx = _mm256_permute2f128_pd(t0, t2, 0x20);
            const __m256d dy = _mm256_permute2f128_pd(t1, t3, 0x20);
            const __m256d dz = _mm256_permute2f128_pd(t0, t2, 0x31);
            const __m256d d2 = _mm256_fmadd_pd(
                dz, dz, _mm256_add_pd(rounded_product(dx, dx), rounded_product(dy, dy)));
            const __m256d rs = _mm256_setr_pd(rad[e[0].i] + rad[e[0].j], rad[e[1].i] + rad[e[1].j],
                                              rad[e[2].i] + rad[e[2].j], rad[e[3].i] + rad[e[3].j]);
            const int touch =
                _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(rs, rs), _CMP_LT_OQ));
            alignas(32) double d2a[4];
            _mm256_store_pd(d2a, d2);
            for (int l = 0; l < 4; ++l) tested(e[l], d2a[l], (touch >> l) & 1);
          }
#endif
        for (; m < chunk_end; ++m) {
          const OwnedEntry e = owned[m];
          const int i = e.i, j = e.j;
          const double rs = rad[i] + rad[j];
          const Vec3 dij = periodic ? grid.periodic_delta(x[i] - x[j]) : Vec3(x[i] - x[j]);
          const double dist2 = dij.squaredNorm();
          tested(e, dist2, dist2 < rs * rs);
        }
        nq = nql;
        if (nq >= kLanes) drain(false);
      }
      drain(true);
      const double t_pairs_end = now();
      busy_pairs_[tid] += t_pairs_end - t_start;
      barrier.wait(team);
      const double t_sums_start = now();
      int sum_begin = 0, sum_end = 0;  // the thread's particles in the second phase
      range(split_sums_, sum_begin, sum_end);
      // 2. Each particle's sum: its own pairs' sums, then the pairs its partners own (the entries
      // with j < i, a prefix of its list), then its wall contacts.
      auto pair_sum = [&](int i) {
        Vec3 f = mass[i] * gravity_ + own_f[i];
        Vec3 tq = own_t[i];
        int count = own_c[i];
        const double ri = rad[i];
        int a = partner_start[i];
        const int a_end = partner_end[i];
        for (; a < a_end; ++a) {
          const int k = partner_k[a];  // stored here by the owner; zero if open
          f -= sfc[k].f;
          tq += ri * sfc[k].c;
          if constexpr (R::active) tq -= sm[k];
          count += on[k];
        }
        force[i] = f;
        torque[i] = tq;
        contacts[i] = count;
      };
      // Wall contacts are queued too and evaluated in batches; their forces are added to the
      // particle's sum.
      WallBatch wb;
      if constexpr (!R::active)
        for (int a = 0; a < kLanes; ++a) wb.ox[a] = wb.oy[a] = wb.oz[a] = 0.0;
      if (one_wall_material && has_walls && n > 0)  // one material for all particles and walls
        for (int a = 0; a < kLanes; ++a) wb.mat.index[a] = mat[0] * n_mat + walls_[0]->material();
      int nwb = 0;
      auto flush_walls = [&]() {
        if (nwb == 0) return;
        wb.pad(nwb);
        evaluate_walls<N, T, R>(wb, wb.mat.gather(pair_, one_wall_material), any_pm, dt);
        for (int a = 0; a < nwb; ++a) {
          const int i = wb.i[a];
          *wb.xi[a] = Vec3(wb.out.hx[a], wb.out.hy[a], wb.out.hz[a]);
          force[i] += Vec3(wb.out.fx[a], wb.out.fy[a], wb.out.fz[a]);
          torque[i] += wb.r[a] * Vec3(wb.out.cx[a], wb.out.cy[a], wb.out.cz[a]);
          if constexpr (R::active) torque[i] += Vec3(wb.out.mx[a], wb.out.my[a], wb.out.mz[a]);
          ++contacts[i];
        }
        nwb = 0;
      };
      auto push = [&](int i, Vec3* xi, const Vec3& nrm, double overlap, const Vec3& v_rel,
                      const Vec3& omega_rel, int pm) {
        wb.i[nwb] = i;
        wb.xi[nwb] = xi;
        wb.nx[nwb] = nrm.x();
        wb.ny[nwb] = nrm.y();
        wb.nz[nwb] = nrm.z();
        wb.overlap[nwb] = overlap;
        wb.r[nwb] = rad[i];
        wb.m[nwb] = mass[i];
        wb.vx[nwb] = v_rel.x();
        wb.vy[nwb] = v_rel.y();
        wb.vz[nwb] = v_rel.z();
        if constexpr (R::active) {
          wb.ox[nwb] = omega_rel.x();
          wb.oy[nwb] = omega_rel.y();
          wb.oz[nwb] = omega_rel.z();
        }
        wb.out.hx[nwb] = xi->x();
        wb.out.hy[nwb] = xi->y();
        wb.out.hz[nwb] = xi->z();
        if (!one_wall_material) wb.mat.index[nwb] = pm;
        if (++nwb == kLanes) flush_walls();
      };
      // The wall broad phase: a particle within the skip radius of its last refresh (see
      // wc_skip2_) can touch nothing. The test runs without branches and queues the others
      // (particle, wall), which wall_contact() then handles one by one: a particle's walls keep
      // their order, so its force sums in the same order.
      constexpr int kWallQueue = 256;
      int wq_i[kWallQueue], wq_w[kWallQueue];
      double wq_m2[kWallQueue];
      int nwq = 0;
      const std::size_t nw = walls_.size();
      auto drain_walls = [&]() {
        for (int a = 0; a < nwq; ++a) wall_contact(wq_i[a], wq_w[a], wq_m2[a], push);
        nwq = 0;
      };
      // The particles [b, e) queued wall by wall: a particle's walls keep their order.
      auto queue_walls = [&](int b, int e) {
        for (std::size_t w = 0; w < nw; ++w) {
          const WallPose& pose = wall_pose_[w];
          const bool moving = walls_[w]->moving();
          const Vec3* const ref = wc_ref_.data();
          const double* const skip2 = wc_skip2_.data();
          for (int i = b; i < e; ++i) {
            const std::size_t k = static_cast<std::size_t>(i) * nw + w;
            const double moved2 =
                ((moving ? pose.to_reference(x[i]) : x[i]) - ref[k]).squaredNorm();
            wq_i[nwq] = i;
            wq_w[nwq] = static_cast<int>(w);
            wq_m2[nwq] = moved2;
            nwq += !(moved2 < skip2[k]);
            if (nwq == kWallQueue) drain_walls();
          }
        }
      };
      for (int i = sum_begin; i < sum_end; ++i) pair_sum(i);
      if (sample) {  // sampled evaluations (every 64th) time the wall part
        barrier.wait(team);
        if (tid == 0) t_pairs_done = now();
      }
      if (has_walls) queue_walls(sum_begin, sum_end);
      drain_walls();
      flush_walls();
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
  const long long calls_before = balance_calls_;
  balance_calls_ += steps_done;
  if (full_team && nt > 1 && balance_calls_ / kBalanceEvery > calls_before / kBalanceEvery) {
    rebalance(split_pairs_, busy_pairs_);
    rebalance(split_sums_, busy_sums_);
    near_stale_ = true;  // (its pieces are the threads' old ranges)
  }
  if (kick > 0.0) {
    summary_.valid = true;
    summary_.n_bad = n_bad;
    summary_.lo = Vec3(lo_x, lo_y, lo_z);
    summary_.hi = Vec3(hi_x, hi_y, hi_z);
    summary_.n = p_.size();
  } else {
    summary_.valid = false;
  }
  timings_.pair_contacts = std::max(0.0, force_time_ - timings_.wall_contacts);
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

void SolidSystem::compute_forces(double dt) {
  if (need_rebuild_ || nbr_start_.size() != p_.size() + 1) rebuild_neighbors();
  use_near_ = false;  // every owned entry
  (this->*forces_)(dt, 0.0, nullptr);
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

int SolidSystem::steps(double dt, long long first, int count, const BatchStop& stop) {
  int done = 0;
  while (done < count) {
    const bool usual = !any_rigid_ && !any_periodic_ && x_at_build_.size() == p_.size() &&
                       x_near_.size() == p_.size();
    const int nt = threads_;
    if (usual && count - done > 1 && nt > 1 && p_.size() > 200 && !need_rebuild_ &&
        nbr_start_.size() == p_.size() + 1)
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
  take(p.id, q.id), take(p.cls, q.cls), take(p.material, q.material);
  take(p.radius, q.radius), take(p.mass, q.mass), take(p.inv_mass, q.inv_mass);
  take(p.inv_inertia, q.inv_inertia), take(p.x, q.x), take(p.v, q.v), take(p.omega, q.omega);
  take(p.force, q.force), take(p.torque, q.torque), take(p.f_ext, q.f_ext);
  take(p.contacts, q.contacts), take(x_at_build_, parent.x_at_build_);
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
    const DriftBounds* bounds = st.bounds + (s % 2) * st.size;
    DriftBounds all = bounds[0];
    for (int t = 1; t < st.size; ++t) {
      const DriftBounds& p = bounds[t];
      all.max_d2 = std::max(all.max_d2, p.max_d2);
      all.max_n2 = std::max(all.max_n2, p.max_n2);
      for (int c = 0; c < 3; ++c) {
        all.lo[c] = std::min(all.lo[c], p.lo[c]);
        all.hi[c] = std::max(all.hi[c], p.hi[c]);
      }
    }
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

void SolidSystem::step(double dt, double time) {
  const double t0 = now();
  const int n = static_cast<int>(p_.size());
  const double h = 0.5 * dt;
  const bool have_build = x_at_build_.size() == p_.size();
  if (!any_rigid_ && !any_periodic_ && have_build && x_near_.size() == p_.size()) {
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
  const Vec3* const X0 = x_at_build_.data();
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
      if (have_build) max_d2 = std::max(max_d2, (p_.x[i] - x_at_build_[i]).squaredNorm());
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

void SolidSystem::project_rigid(bool zero_spin) {
  // After a kick of every particle by its own force, the mass-weighted mean velocity of a class
  // is its common velocity kicked by the class's total force: the rigid translation.
  const std::size_t nc = rigid_.size();
  std::vector<Vec3> mom(nc, Vec3::Zero());
  std::vector<double> mass(nc, 0.0);
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const int c = p_.cls[i];
    if (!rigid_[c]) continue;
    mom[c] += p_.mass[i] * p_.v[i];
    mass[c] += p_.mass[i];
  }
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const int c = p_.cls[i];
    if (!rigid_[c]) continue;
    p_.v[i] = mom[c] / mass[c];
    if (zero_spin) p_.omega[i].setZero();
  }
}

void SolidSystem::remove(const std::vector<char>& flag) {
  const int n = static_cast<int>(p_.size());
  std::vector<int> idx(n, -1);
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (!flag[i]) idx[i] = m++;
  if (m == n) return;
  // Neighbour lists: drop the removed, renumber the rest (order by j is preserved).
  if (static_cast<int>(nbr_start_.size()) == n + 1) {
    std::vector<int> s2(m + 1, 0), j2;
    std::vector<Vec3> xi2;
    j2.reserve(nbr_j_.size());
    xi2.reserve(nbr_j_.size());
    for (int i = 0; i < n; ++i) {
      if (idx[i] < 0) continue;
      s2[idx[i]] = static_cast<int>(j2.size());
      for (int k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k)
        if (idx[nbr_j_[k]] >= 0) {
          j2.push_back(idx[nbr_j_[k]]);
          xi2.push_back(nbr_xi_[k]);
        }
    }
    s2[m] = static_cast<int>(j2.size());
    nbr_start_.swap(s2);
    nbr_j_.swap(j2);
    nbr_xi_.swap(xi2);
    compute_mirrors();
    std::vector<Vec3> xb(m);
    for (int i = 0; i < n; ++i)
      if (idx[i] >= 0 && i < static_cast<int>(x_at_build_.size())) xb[idx[i]] = x_at_build_[i];
    x_at_build_.swap(xb);
  } else {
    // Stale lists (indices from before): drop them and their history rather than carry it to
    // the wrong pairs.
    nbr_start_.clear();
    nbr_j_.clear();
    nbr_xi_.clear();
    x_at_build_.clear();
    need_rebuild_ = true;
  }
  // Wall caches and slots, per particle blocks.
  move_particle_data(idx, m);
}

std::size_t SolidSystem::memory_bytes() const {
  const SolidParticles& q = p_;
  std::size_t b = vector_bytes(q.id, q.cls, q.material, q.radius, q.mass, q.inv_mass, q.inv_inertia,
                               q.x, q.v, q.omega, q.force, q.torque, q.f_ext, q.contacts);
  b += vector_bytes(nbr_start_, nbr_j_, nbr_xi_, nbr_mirror_, nbr_own_start_, owned_start_, owned_,
                    slot_fc_, slot_m_, slot_on_, x_at_build_, new_start_, new_j_, new_xi_, own_f_,
                    own_t_, own_c_);
  b += vector_bytes(near_start_, near_, near_partner_start_, near_partner_k_, partner_start_,
                    partner_k_, x_near_);
  b += vector_bytes(wc_ref_, wc_budget_, wc_gap_, wc_skip2_, wc_plane_, wc_tris_, wall_slots_);
  for (const auto& t : wc_tris_) b += vector_bytes(t);
  for (const auto& sh : shards_)
    b += sh->memory_bytes() + vector_bytes(sh->sh_parent_, sh->sh_entry_, sh->sh_local_);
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
  const bool hertz = model_.normal != "linear";
  auto energy = [&](const PairMaterial& pm, double delta, double r_eff) {
    return hertz ? HertzTsuji::energy(pm, delta, r_eff)
                 : LinearSpringDashpot::energy(pm, delta, r_eff);
  };
  double e = 0.0;
  const int n = static_cast<int>(p_.size());
  if (static_cast<int>(nbr_start_.size()) == n + 1) {
    for (int i = 0; i < n; ++i)
      for (int k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
        const int j = nbr_j_[k];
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
      WallPatch patches[kWallSlots];
      const int np = wall_patches(i, w, wall_pose_[w].to_reference(p_.x[i]), patches);
      for (int a = 0; a < np; ++a)
        e += energy(pair(p_.material[i], walls_[w]->material()), p_.radius[i] - patches[a].distance,
                    p_.radius[i]);
    }
  return e;
}

std::vector<SolidSystem::PairHistory> SolidSystem::pair_history() const {
  std::vector<PairHistory> h;
  const int n = static_cast<int>(p_.size());
  if (static_cast<int>(nbr_start_.size()) != n + 1) return h;
  for (int i = 0; i < n; ++i)
    for (int k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k)
      if (nbr_xi_[k].squaredNorm() > 0.0) h.push_back({p_.id[i], p_.id[nbr_j_[k]], nbr_xi_[k]});
  return h;
}

void SolidSystem::set_pair_history(const std::vector<PairHistory>& h) {
  rebuild_neighbors();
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
    for (int k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k)
      if (nbr_j_[k] == j) {
        nbr_xi_[k] = e.xi;
        // A pair with history was in contact: the pair loop zeroes the history when it opens.
        slot_on_[k] = slot_on_[nbr_mirror_[k]] = e.xi.squaredNorm() > 0.0;
      }
  }
}

void SolidSystem::save_state(io::BinaryWriter& w) const {
  p_.for_each_field([&](const char*, const auto& a, bool stored) {
    if (stored) w.put_vector(a);
  });
  w.put_vector(pair_history());
  w.put_vector(wall_slots_);
}

void SolidSystem::load_state(io::BinaryReader& r) {
  p_.for_each_field([&](const char*, auto& a, bool stored) {
    if (stored) a = r.get_vector<typename std::decay_t<decltype(a)>::value_type>();
  });
  const std::size_t np = p_.id.size();
  p_.f_ext.assign(np, Vec3::Zero());  // the coupling sets it before the next step
  bool same = true;
  p_.for_each_field([&](const char*, const auto& a, bool) { same = same && a.size() == np; });
  if (!same) throw Error("inconsistent particle arrays (corrupt checkpoint)");
  const auto history = r.get_vector<PairHistory>();
  auto slots = r.get_vector<WallSlot>();
  sync_sizes();
  if (slots.size() != wall_slots_.size())
    throw Error(r.name() + ": checkpoint has a different set of walls than the case");
  wall_slots_ = std::move(slots);
  set_pair_history(history);
}

}  // namespace wetsep
