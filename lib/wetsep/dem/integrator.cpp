// The solids' velocity Verlet integration (integrator.hpp).
#include "wetsep/dem/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "wetsep/dem/solid_detail.hpp"

namespace wetsep::verlet {

template <bool Store>
void drift(SolidParticles& p, const Vec3* x_at_build, const Vec3* x_near, int b, int e, double h,
           double dt, DriftBounds& out) {
  Vec3* const X = p.x.data();
  Vec3* const V = p.v.data();
  Vec3* const W = p.omega.data();
  const Vec3* const F = p.force.data();
  const Vec3* const F_ext = p.f_ext.data();
  const Vec3* const TQ = p.torque.data();
  const Vec3* const X0 = x_at_build;
  const Vec3* const XN = x_near;
  const double* const inv_m = p.inv_mass.data();
  const double* const inv_i = p.inv_inertia.data();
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
void kick(SolidParticles& p, int b, int e, double kick, double lim2, StepPart& out,
          double* speeds) {
  Vec3* const V = p.v.data();
  Vec3* const W = p.omega.data();
  const Vec3* const x = p.x.data();
  const Vec3* const force = p.force.data();
  const Vec3* const torque = p.torque.data();
  const Vec3* const F_ext = p.f_ext.data();
  const double* const inv_m = p.inv_mass.data();
  const double* const inv_i = p.inv_inertia.data();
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

DriftBounds next_drift_bounds(const DriftBounds& d, double dt, double kick, const double* speeds) {
  // The next drift moves each particle by dt v', v' = v + kick a, from where this step's drift
  // left it: its displacements are those bounds, widened by dt |v'| (|v'| <= |v| + kick |a|,
  // v and a the largest here), and a little more for the rounding.
  const double step = dt * (std::sqrt(speeds[0]) + kick * std::sqrt(speeds[1]));
  constexpr double widen = kShardBoundsWiden, pad = kShardBoundsPad;
  const double md = (std::sqrt(d.max_d2) + step) * widen + pad;
  const double mn = (std::sqrt(d.max_n2) + step) * widen + pad;
  DriftBounds next = {md * md, mn * mn, {}, {}};
  for (int c = 0; c < 3; ++c) {
    next.lo[c] = d.lo[c] - step * widen - pad;
    next.hi[c] = d.hi[c] + step * widen + pad;
  }
  return next;
}

void widen_first_bounds(DriftBounds& f) {
  constexpr double widen = kShardBoundsWiden, pad = kShardBoundsPad;
  f.max_d2 *= widen;
  f.max_n2 *= widen;
  for (int c = 0; c < 3; ++c) f.lo[c] -= pad, f.hi[c] += pad;
}

void project_rigid(SolidParticles& p, const std::vector<char>& rigid, bool zero_spin,
                   RigidScratch& scratch, const RigidSums& parts) {
  // After a kick of every particle by its own force, the mass-weighted mean velocity of a class
  // is its common velocity kicked by the class's total force: the rigid translation.
  const std::size_t nc = rigid.size();
  std::vector<ExactSum>& sums = scratch.sums;  // per class: momentum x, y, z and mass
  sums.assign(4 * nc, ExactSum{});
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int c = p.cls[i];
    if (!rigid[c] || (parts.owner && (*parts.owner)[i] != parts.me)) continue;
    for (int k = 0; k < 3; ++k) sums[4 * c + k].add(p.mass[i] * p.v[i][k]);
    sums[4 * c + 3].add(p.mass[i]);
  }
  if (parts.sum) {
    std::vector<long long>& words = scratch.words;
    words.resize(sums.size() * ExactSum::kWords);
    for (std::size_t k = 0; k < sums.size(); ++k) sums[k].to_words(&words[k * ExactSum::kWords]);
    parts.sum(words.data(), static_cast<int>(words.size()));
    for (std::size_t k = 0; k < sums.size(); ++k) sums[k].from_words(&words[k * ExactSum::kWords]);
  }
  std::vector<Vec3>& v = scratch.v;
  v.assign(nc, Vec3::Zero());
  for (std::size_t c = 0; c < nc; ++c) {
    if (!rigid[c]) continue;
    const double m = sums[4 * c + 3].value();
    if (m > 0.0)
      v[c] = Vec3(sums[4 * c].value(), sums[4 * c + 1].value(), sums[4 * c + 2].value()) / m;
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int c = p.cls[i];
    if (!rigid[c]) continue;
    p.v[i] = v[c];
    if (zero_spin) p.omega[i].setZero();
  }
}

template void drift<true>(SolidParticles&, const Vec3*, const Vec3*, int, int, double, double,
                          DriftBounds&);
template void drift<false>(SolidParticles&, const Vec3*, const Vec3*, int, int, double, double,
                           DriftBounds&);
template void kick<true>(SolidParticles&, int, int, double, double, StepPart&, double*);
template void kick<false>(SolidParticles&, int, int, double, double, StepPart&, double*);

}  // namespace wetsep::verlet
