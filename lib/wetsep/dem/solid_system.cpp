#include "wetsep/dem/solid_system.hpp"

#include "wetsep/core/memory.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>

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

}  // namespace

const std::vector<ContactModelInfo>& contact_model_registry() {
  static const std::vector<ContactModelInfo> registry = {
      {"normal", "hertz",
       "Hertz (1882) elastic force with Tsuji et al. (1992) damping calibrated to the restitution"},
      {"normal", "linear",
       "linear spring-dashpot (Cundall & Strack 1979), damping from restitution"},
      {"tangential", "mindlin",
       "Mindlin & Deresiewicz (1953) no-slip spring k_t = 8 G* a with history, Coulomb limit"},
      {"tangential", "linear", "linear tangential spring k_t = ratio * k_n with history, Coulomb"},
      {"tangential", "none", "frictionless"},
      {"rolling", "none", "no rolling resistance"},
      {"rolling", "constant_torque",
       "constant directional torque mu_r R* F_n (Ai et al. 2011, model A)"},
  };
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
  const NormalLaw law = model.normal == "linear" ? NormalLaw::linear : NormalLaw::hertz;
  if (law == NormalLaw::linear && !(model.linear_stiffness > 0.0))
    throw Error("DEM: the linear contact law needs contact.linear_stiffness > 0");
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

  using F = void (SolidSystem::*)(double, double);
  struct Entry {
    const char *n, *t, *r;
    F f;
  };
  // The contact-law dispatch table: one line per combination of pieces.
  static const Entry table[] = {
      {"hertz", "mindlin", "none", &SolidSystem::forces_impl<HertzTsuji, Mindlin, NoRolling>},
      {"hertz", "mindlin", "constant_torque",
       &SolidSystem::forces_impl<HertzTsuji, Mindlin, RollingConstantTorque>},
      {"hertz", "linear", "none",
       &SolidSystem::forces_impl<HertzTsuji, LinearTangential, NoRolling>},
      {"hertz", "linear", "constant_torque",
       &SolidSystem::forces_impl<HertzTsuji, LinearTangential, RollingConstantTorque>},
      {"hertz", "none", "none", &SolidSystem::forces_impl<HertzTsuji, NoTangential, NoRolling>},
      {"hertz", "none", "constant_torque",
       &SolidSystem::forces_impl<HertzTsuji, NoTangential, RollingConstantTorque>},
      {"linear", "mindlin", "none",
       &SolidSystem::forces_impl<LinearSpringDashpot, Mindlin, NoRolling>},
      {"linear", "mindlin", "constant_torque",
       &SolidSystem::forces_impl<LinearSpringDashpot, Mindlin, RollingConstantTorque>},
      {"linear", "linear", "none",
       &SolidSystem::forces_impl<LinearSpringDashpot, LinearTangential, NoRolling>},
      {"linear", "linear", "constant_torque",
       &SolidSystem::forces_impl<LinearSpringDashpot, LinearTangential, RollingConstantTorque>},
      {"linear", "none", "none",
       &SolidSystem::forces_impl<LinearSpringDashpot, NoTangential, NoRolling>},
      {"linear", "none", "constant_torque",
       &SolidSystem::forces_impl<LinearSpringDashpot, NoTangential, RollingConstantTorque>},
  };
  for (const auto& e : table)
    if (model.normal == e.n && model.tangential == e.t && model.rolling == e.r) forces_ = e.f;
  if (!forces_)
    throw Error("DEM: unknown contact model combination normal='" + model.normal +
                "', tangential='" + model.tangential + "', rolling='" + model.rolling + "'");
}

SolidSystem::~SolidSystem() = default;

void SolidSystem::add_wall(std::shared_ptr<MeshWall> wall) {
  walls_.push_back(std::move(wall));
  wc_ref_.assign(p_.size() * walls_.size(), Vec3::Zero());
  wc_budget_.assign(p_.size() * walls_.size(), -1.0);
  wc_gap_.assign(p_.size() * walls_.size(), -1.0);
  wc_tris_.assign(p_.size() * walls_.size(), {});
  wall_slots_.assign(p_.size() * walls_.size() * kWallSlots,
                     WallSlot{Vec3::Zero(), Vec3::Zero(), 0});
}

void SolidSystem::set_max_diameter(double d) {
  if (d <= max_d_ && grid_.dims()[0] > 0 && cutoff_ > 0.0) return;
  max_d_ = d;
  skin_ = 0.2 * d;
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

void SolidSystem::rebuild_neighbors() {
  const double t0 = now();
  const int n = static_cast<int>(p_.size());
  grid_.build(p_.x);
  new_start_.assign(n + 1, 0);
  new_j_.clear();
  new_xi_.clear();
  const double* r = p_.radius.data();
  for (int i = 0; i < n; ++i) {
    new_start_[i] = static_cast<int>(new_j_.size());
    const Vec3 xi = p_.x[i];
    grid_.for_each_near(xi, [&](int j) {
      if (j == i) return;
      const double reach = r[i] + r[j] + skin_;
      const Vec3 d = any_periodic_ ? grid_.periodic_delta(xi - p_.x[j]) : Vec3(xi - p_.x[j]);
      if (d.squaredNorm() < reach * reach) new_j_.push_back(j);
    });
    std::sort(new_j_.begin() + new_start_[i], new_j_.end());
    // Carry the contact history over (both lists are sorted by j).
    new_xi_.resize(new_j_.size(), Vec3::Zero());
    if (i + 1 < static_cast<int>(nbr_start_.size())) {
      int a = nbr_start_[i];
      const int a_end = nbr_start_[i + 1];
      for (int b = new_start_[i]; b < static_cast<int>(new_j_.size()) && a < a_end; ++b) {
        while (a < a_end && nbr_j_[a] < new_j_[b]) ++a;
        if (a < a_end && nbr_j_[a] == new_j_[b]) new_xi_[b] = nbr_xi_[a];
      }
    }
  }
  new_start_[n] = static_cast<int>(new_j_.size());
  nbr_start_.swap(new_start_);
  nbr_j_.swap(new_j_);
  nbr_xi_.swap(new_xi_);
  compute_mirrors();
  x_at_build_ = p_.x;
  need_rebuild_ = false;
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
  for (std::size_t k = 0; k < nbr_xi_.size(); ++k) slot_on_[k] = nbr_xi_[k].squaredNorm() > 0.0;
  std::vector<Vec3> xb(n);
  for (int i = 0; i < n; ++i) xb[new_index[i]] = x_at_build_[i];
  x_at_build_.swap(xb);
  move_particle_data(new_index, n);
}

void SolidSystem::move_particle_data(const std::vector<int>& new_index, std::size_t n_new) {
  const std::size_t nw = walls_.size();
  if (nw > 0) {
    std::vector<Vec3> ref2(n_new * nw);
    std::vector<double> bud2(n_new * nw), gap2(n_new * nw);
    std::vector<std::vector<int>> tris2(n_new * nw);
    std::vector<WallSlot> slots2(n_new * nw * kWallSlots);
    for (std::size_t i = 0; i < new_index.size(); ++i) {
      if (new_index[i] < 0) continue;
      for (std::size_t w = 0; w < nw; ++w) {
        const std::size_t a = i * nw + w, b = new_index[i] * nw + w;
        ref2[b] = wc_ref_[a];
        bud2[b] = wc_budget_[a];
        gap2[b] = wc_gap_[a];
        tris2[b].swap(wc_tris_[a]);
        for (int s = 0; s < kWallSlots; ++s)
          slots2[b * kWallSlots + s] = wall_slots_[a * kWallSlots + s];
      }
    }
    wc_ref_.swap(ref2);
    wc_budget_.swap(bud2);
    wc_gap_.swap(gap2);
    wc_tris_.swap(tris2);
    wall_slots_.swap(slots2);
  }
  p_.compact(new_index, n_new);
}

void SolidSystem::compute_mirrors() {
  const int n = static_cast<int>(nbr_start_.size()) - 1;
  nbr_mirror_.assign(nbr_j_.size(), -1);
  for (int i = 0; i < n; ++i)
    for (int k = nbr_start_[i]; k < nbr_start_[i + 1]; ++k) {
      const int j = nbr_j_[k];
      const auto b = nbr_j_.begin() + nbr_start_[j], e = nbr_j_.begin() + nbr_start_[j + 1];
      const auto it = std::lower_bound(b, e, i);
      if (it == e || *it != i) throw Error("DEM: neighbour lists are not symmetric");
      nbr_mirror_[k] = static_cast<int>(it - nbr_j_.begin());
    }
  nbr_own_start_.resize(n);
  for (int i = 0; i < n; ++i)
    nbr_own_start_[i] = static_cast<int>(
        std::upper_bound(nbr_j_.begin() + nbr_start_[i], nbr_j_.begin() + nbr_start_[i + 1], i) -
        nbr_j_.begin());
  // A new list starts with every pair "open"; on[] says which had a contact last evaluation.
  slot_on_.assign(nbr_j_.size(), 0);
  for (std::size_t k = 0; k < nbr_xi_.size(); ++k)
    if (nbr_xi_[k].squaredNorm() > 0.0) slot_on_[k] = 1;
  slot_f_.resize(nbr_j_.size());
  slot_c_.resize(nbr_j_.size());
  slot_m_.resize(nbr_j_.size(), Vec3::Zero());
}

void SolidSystem::refresh_wall_cache(int i, int w) {
  const std::size_t k = static_cast<std::size_t>(i) * walls_.size() + w;
  const MeshWall& wall = *walls_[w];
  const Vec3 q = wall.to_reference(p_.x[i]);
  const double r = p_.radius[i];
  const double reach = r + skin_;
  wc_ref_[k] = q;
  wc_tris_[k].clear();
  const double d2 = wall.tree().squared_distance(q);
  if (d2 > reach * reach) {
    // Too far to touch anything until it has moved (relative to the wall) by d - r.
    wc_budget_[k] = std::sqrt(d2) - r;
    wc_gap_[k] = wc_budget_[k];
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
  }
}

int SolidSystem::wall_patches(int i, std::size_t w, const Vec3& q, WallPatch* out) const {
  const MeshWall& wall = *walls_[w];
  const auto& cand = wc_tris_[static_cast<std::size_t>(i) * walls_.size() + w];
  const double r = p_.radius[i];
  // Narrow phase: exact closest points on the candidate triangles.
  WallHit hits[kMaxHits];
  int nh = 0;
  const TriMesh& mesh = wall.reference_mesh();
  const Vec3* pn = wall.plane_normals().data();
  const double* pd = wall.plane_offsets().data();
  for (int t : cand) {
    // A triangle whose plane is at least r away cannot touch the sphere.
    const double sd = pn[t].dot(q) - pd[t];
    if (sd * sd >= r * r) continue;
    const auto& tri = mesh.triangles[t];
    ClosestFeature feat;
    const Vec3 c = closest_point_on_triangle(q, mesh.vertices[tri[0]], mesh.vertices[tri[1]],
                                             mesh.vertices[tri[2]], feat);
    const double d2 = (q - c).squaredNorm();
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
    const double d = std::sqrt(hit.d2);
    const Vec3 nh_ref = d > 1e-12 * r ? Vec3((q - hit.c) / d) : mesh.normal(hit.tri);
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

template <class N, class T, class R>
void SolidSystem::wall_contacts(int i, double dt, Vec3& f, Vec3& torque, int& count) {
  const std::size_t nw = walls_.size();
  const double r = p_.radius[i];
  for (std::size_t w = 0; w < nw; ++w) {
    const MeshWall& wall = *walls_[w];
    const std::size_t k = static_cast<std::size_t>(i) * nw + w;
    const Vec3 q = wall.to_reference(p_.x[i]);
    const double budget = wc_budget_[k];
    if (budget < 0.0 || (q - wc_ref_[k]).squaredNorm() >= budget * budget) {
      const double tr = now();
      refresh_wall_cache(i, static_cast<int>(w));
      const double dtr = now() - tr;
#pragma omp atomic
      ++timings_.wall_cache_refreshes;
#pragma omp atomic
      timings_.wall_cache_time += dtr;
    }
    WallSlot* slots = &wall_slots_[k * kWallSlots];
    const auto& cand = wc_tris_[k];
    const double gap = wc_gap_[k];
    if (cand.empty() || (gap > 0.0 && (q - wc_ref_[k]).squaredNorm() < gap * gap)) {
      // Slots are kept packed: the used ones first.
      for (int s = 0; s < kWallSlots && slots[s].used; ++s) slots[s].used = 0;
      continue;
    }
    WallPatch patches[kWallSlots];
    const int na = wall_patches(i, w, q, patches);
    // Match the contacts with last step's history slots by their normal (same patch).
    WallSlot next[kWallSlots];
    bool taken[kWallSlots] = {};
    for (int a = 0; a < na; ++a) {
      int best = -1;
      double best_dot = 0.5;
      for (int s = 0; s < kWallSlots; ++s)
        if (slots[s].used && !taken[s]) {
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
    const PairMaterial& pm = pair(p_.material[i], wall.material());
    for (int a = 0; a < na; ++a) {
      ContactGeometry g;
      g.n = wall.direction_to_world(patches[a].n_ref);
      g.overlap = r - patches[a].distance;
      const Vec3 cp = wall.to_world(patches[a].c_ref);
      g.v_rel = p_.v[i] - r * p_.omega[i].cross(g.n) - wall.velocity_at(cp);
      g.omega_rel = p_.omega[i] - wall.angular_velocity();
      g.r_eff = r;
      g.m_eff = p_.mass[i];
      const ContactResult res = evaluate_contact<N, T, R>(pm, g, next[a].xi, dt);
      f += res.force;
      const Vec3 ft = res.force - res.fn * g.n;
      torque += (-r * g.n).cross(ft) + res.rolling_torque;
      ++count;
    }
    int used_before = 0;
    while (used_before < kWallSlots && slots[used_before].used) ++used_before;
    for (int s = 0; s < na; ++s) slots[s] = next[s];
    for (int s = na; s < used_before; ++s) slots[s].used = 0;
  }
}

template <class N, class T, class R>
void SolidSystem::forces_impl(double dt, double kick) {
  const int n = static_cast<int>(p_.size());
  const double t0 = now();
  const Vec3* x = p_.x.data();
  const Vec3* v = p_.v.data();
  const Vec3* om = p_.omega.data();
  const double* rad = p_.radius.data();
  const double* mass = p_.mass.data();
  const int* mat = p_.material.data();
  const int* start = nbr_start_.data();
  const int* nj = nbr_j_.data();
  Vec3* hist = nbr_xi_.data();
  const int* mirror = nbr_mirror_.data();
  const int* own_start = nbr_own_start_.data();
  Vec3* sf = slot_f_.data();
  Vec3* sc = slot_c_.data();
  Vec3* sm = slot_m_.data();
  unsigned char* on = slot_on_.data();
  const bool has_walls = !walls_.empty();
  const bool periodic = any_periodic_;
  // The wall part is timed on every kSample-th evaluation only (see below).
  constexpr int kSample = 64;
  const bool sample = has_walls && (++force_calls_ % kSample == 0);
  double t_pairs_done = t0;
  // One parallel region: the pair loop, then (after its barrier) for each particle the sum of
  // its entries, its wall contacts and the second half kick. Every particle stays with the
  // same thread in every loop of the step (static schedule).
#pragma omp parallel if (n > 200)
  {
#pragma omp for schedule(static)
    for (int i = 0; i < n; ++i) {
      const Vec3 xi = x[i];
      const double ri = rad[i];
      // The owner (lower index) evaluates the pair: entries with j > i, a suffix of the sorted
      // list.
      // In chunks of owned entries: first the contact test of each, without branches (a pair
      // is in or out of contact unpredictably), then the contacts only, so that their
      // evaluations follow one another and overlap in the processor.
      constexpr int kChunk = 32;
      for (int k0 = own_start[i]; k0 < start[i + 1]; k0 += kChunk) {
        const int k_end = std::min(start[i + 1], k0 + kChunk);
        int touching[kChunk];
        double touching_d2[kChunk];
        int nt = 0;
        for (int k = k0; k < k_end; ++k) {
          const int j = nj[k];
          const double rs = ri + rad[j];
          const Vec3 dij = periodic ? grid_.periodic_delta(xi - x[j]) : Vec3(xi - x[j]);
          const double dist2 = dij.squaredNorm();
          const bool c = dist2 < rs * rs;
          touching[nt] = k;
          touching_d2[nt] = dist2;  // the evaluation uses this very value (no second rounding)
          nt += c;
          if (!c) hist[k].setZero();  // an open pair has no history
          on[k] = c;
        }
        for (int a = 0; a < nt; ++a) {
          const int k = touching[a];
          const int j = nj[k];
          const Vec3 d = periodic ? grid_.periodic_delta(xi - x[j]) : Vec3(xi - x[j]);
          const double rs = ri + rad[j];
          const double dist2 = touching_d2[a];
          const double inv = 1.0 / std::sqrt(dist2);
          const double dist = dist2 * inv;
          ContactGeometry g;
          g.n = d * inv;
          g.overlap = rs - dist;
          g.v_rel = (v[i] - v[j]) - (ri * om[i] + rad[j] * om[j]).cross(g.n);
          g.omega_rel = om[i] - om[j];
          const double ms = mass[i] + mass[j];
          const double inv_sums = 1.0 / (rs * ms);  // R* and m* from one division
          g.r_eff = ri * rad[j] * ms * inv_sums;
          g.m_eff = mass[i] * mass[j] * rs * inv_sums;
          const ContactResult res = evaluate_contact<N, T, R>(pair(mat[i], mat[j]), g, hist[k], dt);
          // Torques: i's contact point is at -r_i n, j's at +r_j n; both feel r (ft x n).
          // Rolling torques are opposite.
          sf[k] = res.force;
          sc[k] = (res.force - res.fn * g.n).cross(g.n);
          if constexpr (R::active) sm[k] = res.rolling_torque;
        }
      }
    }
    // The sum of each particle's pair entries, then its wall contacts, then the second half
    // kick. Usually one fused loop; on sampled evaluations (every 64th) the wall part runs as
    // a loop of its own so that it can be timed. Both give the same numbers: the wall forces are
    // summed apart and added to the pair sum in either case.
    auto pair_sum = [&](int i, Vec3& f, Vec3& tq, int& count) {
      f = mass[i] * gravity_;
      tq.setZero();
      count = 0;
      const double ri = rad[i];
      for (int k = start[i]; k < start[i + 1]; ++k) {
        const bool own = nj[k] > i;
        const int o = own ? k : mirror[k];  // the owner's entry
        if (!on[o]) continue;
        if (own) {
          f += sf[o];
          tq += ri * sc[o];
          if constexpr (R::active) tq += sm[o];
        } else {
          f -= sf[o];
          tq += ri * sc[o];
          if constexpr (R::active) tq -= sm[o];
        }
        ++count;
      }
    };
    auto walls_and_kick = [&](int i, Vec3 f, Vec3 tq, int count) {
      if (has_walls) {
        Vec3 fw = Vec3::Zero(), tw = Vec3::Zero();
        wall_contacts<N, T, R>(i, dt, fw, tw, count);
        f += fw;
        tq += tw;
      }
      p_.force[i] = f;
      p_.torque[i] = tq;
      p_.contacts[i] = count;
      if (kick > 0.0) {
        p_.v[i] += (kick * p_.inv_mass[i]) * (f + p_.f_ext[i]);
        p_.omega[i] += (kick * p_.inv_inertia[i]) * tq;
      }
    };
    if (!sample) {
#pragma omp for schedule(static)
      for (int i = 0; i < n; ++i) {
        Vec3 f, tq;
        int count;
        pair_sum(i, f, tq, count);
        walls_and_kick(i, f, tq, count);
      }
    } else {
#pragma omp for schedule(static)
      for (int i = 0; i < n; ++i) pair_sum(i, p_.force[i], p_.torque[i], p_.contacts[i]);
#pragma omp master
      t_pairs_done = now();
#pragma omp for schedule(static)
      for (int i = 0; i < n; ++i) walls_and_kick(i, p_.force[i], p_.torque[i], p_.contacts[i]);
    }
  }
  const double t_end = now();
  force_time_ += t_end - t0;
  if (sample) timings_.wall_contacts += kSample * (t_end - t_pairs_done);
  timings_.pair_contacts = std::max(0.0, force_time_ - timings_.wall_contacts);
}

void SolidSystem::compute_forces(double dt) {
  if (need_rebuild_ || nbr_start_.size() != p_.size() + 1) rebuild_neighbors();
  (this->*forces_)(dt, 0.0);
}

void SolidSystem::step(double dt, double time) {
  const double t0 = now();
  const int n = static_cast<int>(p_.size());
  const double h = 0.5 * dt;
  // First half kick and drift; the largest displacement since the last neighbour build decides
  // whether the lists must be rebuilt (Verlet skin).
  const bool have_build = x_at_build_.size() == p_.size();
  double max_d2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : max_d2) if (n > 200)
  for (int i = 0; i < n; ++i) {
    p_.v[i] += (h * p_.inv_mass[i]) * (p_.force[i] + p_.f_ext[i]);
    p_.omega[i] += (h * p_.inv_inertia[i]) * p_.torque[i];
    if (any_rigid_ && rigid_[p_.cls[i]]) continue;  // drifts below, with its class
    p_.x[i] += dt * p_.v[i];
    if (any_periodic_) p_.x[i] = grid_.wrap(p_.x[i]);
    if (have_build) max_d2 = std::max(max_d2, (p_.x[i] - x_at_build_[i]).squaredNorm());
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
  for (auto& w : walls_) w->set_time(time);
  if (need_rebuild_ || !have_build || max_d2 > 0.25 * skin_ * skin_) rebuild_neighbors();
  timings_.integrate += now() - t0;
  (this->*forces_)(dt, h);  // forces, then the second half kick in the same pass
  if (any_rigid_) project_rigid(true);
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
  b += vector_bytes(nbr_start_, nbr_j_, nbr_xi_, nbr_mirror_, nbr_own_start_, slot_f_, slot_c_,
                    slot_m_, slot_on_, x_at_build_, new_start_, new_j_, new_xi_);
  b += vector_bytes(wc_ref_, wc_budget_, wc_gap_, wc_tris_, wall_slots_);
  for (const auto& t : wc_tris_) b += vector_bytes(t);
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
      const int np = wall_patches(i, w, walls_[w]->to_reference(p_.x[i]), patches);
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
      if (nbr_j_[k] == j) nbr_xi_[k] = e.xi;
  }
}

}  // namespace wetsep
