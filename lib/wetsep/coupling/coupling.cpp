#include "wetsep/coupling/coupling.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "wetsep/core/error.hpp"
#include "wetsep/core/memory.hpp"
#include "wetsep/dem/particles.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/neighbors/pair_driver.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep::coupling {

namespace {
// `completeness`: the completeness at which a particle counts as fully submerged.
constexpr double kSubmerged = 0.95;

double sphere_volume(double r) {
  return 4.0 / 3.0 * kPi * r * r * r;
}

// The heights through a sphere at which the free surface is looked for: from its bottom
// (t = -1, in radii from the centre along up) to its top (t = 1).
constexpr int kProbes = 5;
constexpr double kProbeStep = 2.0 / (kProbes - 1);

// The share of a sphere's volume below the height x r above its bottom (a cap, x in [0, 2]).
double cap_share(double x) {
  return x * x * (3.0 - x) / 4.0;
}

// phi from the water's kernel sum at the probes, bottom to top: the surface is the first height
// from below where the sum falls under 1/2.
double share_below_surface(const std::array<double, kProbes>& c) {
  if (!(c[0] >= 0.5)) return 0.0;
  for (int k = 1; k < kProbes; ++k)
    if (c[k] < 0.5) {
      const double x = kProbeStep * ((k - 1) + (c[k - 1] - 0.5) / (c[k - 1] - c[k]));
      return cap_share(x);
    }
  return 1.0;
}
}  // namespace

template <int N>
std::array<double, N> Coupling::sum_over_ranks(const std::array<ExactSum, N>& parts) const {
  std::array<double, N> out{};
  if (!own_.sum) {
    for (int k = 0; k < N; ++k) out[k] = parts[k].value();
    return out;
  }
  std::array<long long, N * ExactSum::kWords> w{};
  for (int k = 0; k < N; ++k) parts[k].to_words(w.data() + k * ExactSum::kWords);
  own_.sum(w.data(), static_cast<int>(w.size()));
  for (int k = 0; k < N; ++k) {
    ExactSum whole;
    whole.from_words(w.data() + k * ExactSum::kWords);
    out[k] = whole.value();
  }
  return out;
}

Coupling::Coupling(const CouplingParams& params, const Box& domain)
    : params_(params), domain_(domain) {
  if (!(params_.h_c > 0.0)) throw Error("coupling: the averaging length must be positive");
  if (!(params_.min_fluid_fraction > 0.0 && params_.min_fluid_fraction < 1.0))
    throw Error("coupling: the minimum fluid fraction must lie in (0, 1)");
  const sph::KernelInfo& k = sph::kernel(params_.kernel);
  w_ = k.w;
  support_ = k.support * params_.h_c;
  drag_ = &drag_law(params_.drag);
  solid_grid_.setup(domain_, support_, params_.periodic);
  fluid_grid_.setup(domain_, support_, params_.periodic);
  wall_grid_.setup(domain_, support_, params_.periodic);
}

void Coupling::submerged_shares(const SolidParticles& solids, const sph::FluidParticles& fluid,
                                const sph::WallParticles& walls, bool all,
                                std::vector<double>& out) {
  const int ns = static_cast<int>(solids.size());
  const double h = params_.surface_h;
  const double g = params_.gravity.norm();
  out.assign(ns, 1.0);
  if (!(h > 0.0) || !(g > 0.0) || ns == 0) return;  // no free surface: every sphere whole
  const Vec3 up = -params_.gravity / g;
  const double reach = sph::kernel(params_.kernel).support * h;  // the fluid's support
  double r_max = 0.0;
  for (int i = 0; i < ns; ++i) r_max = std::max(r_max, solids.radius[i]);
  const double cell = reach + r_max;
  if (cell > surface_cell_ || cell < 0.5 * surface_cell_) {
    surface_fluid_grid_.setup(domain_, cell, params_.periodic);
    surface_wall_grid_.setup(domain_, cell, params_.periodic);
    surface_cell_ = cell;
  }
  surface_fluid_grid_.build(fluid.x);
  const int nw = static_cast<int>(walls.size());
  if (nw > 0) surface_wall_grid_.build(walls.x);
  const double reach2 = reach * reach;
  const double vol_w = params_.wall_volume;
  const std::vector<char>* owned = all ? nullptr : own_.solids;
  pairs::for_each_query(ns, {threads_, 4}, [&](int i) {
    if (owned && !(*owned)[i]) {
      out[i] = 0.0;
      return;
    }
    const double r = solids.radius[i];
    std::array<Vec3, kProbes> off;  // probe k at x_i + off[k]
    for (int k = 0; k < kProbes; ++k) off[k] = (r * (k * kProbeStep - 1.0)) * up;
    std::array<double, kProbes> c{};
    const double around2 = (reach + r) * (reach + r);
    pairs::for_each_partner(surface_fluid_grid_, fluid.x.data(), solids.x[i], around2,
                            [&](int a, const Vec3& rel, double) {
                              const double va = fluid.mass[a] / fluid.rho[a];
                              for (int k = 0; k < kProbes; ++k) {
                                const double d2 = (rel + off[k]).squaredNorm();
                                if (d2 < reach2) c[k] += va * w_(std::sqrt(d2), h);
                              }
                            });
    if (nw > 0)
      pairs::for_each_partner(surface_wall_grid_, walls.x.data(), solids.x[i], around2,
                              [&](int w, const Vec3& rel, double) {
                                if (!(walls.wet[w] > 0.0)) return;
                                for (int k = 0; k < kProbes; ++k) {
                                  const Vec3 d = rel + off[k];  // probe - wall particle
                                  const double d2 = d.squaredNorm();
                                  if (d2 < reach2 && !walls.hidden(w, d))
                                    c[k] += vol_w * walls.wet[w] * w_(std::sqrt(d2), h);
                                }
                              });
    out[i] = share_below_surface(c);
  });
}

void Coupling::update_fluid_fraction(const SolidParticles& solids,
                                     const sph::FluidParticles& fluid) {
  update_fluid_fraction(solids, fluid, sph::WallParticles{});
}

void Coupling::update_fluid_fraction(const SolidParticles& solids, const sph::FluidParticles& fluid,
                                     const sph::WallParticles& walls) {
  const double t0 = omp_get_wtime();
  const int nf = static_cast<int>(fluid.size());
  // `submerged`: only the submerged part of each sphere displaces water (every solid held:
  // across ranks the ghosts' as well, from the water this rank holds around them).
  submerged_shares(solids, fluid, walls, true, submerged_);
  const bool shares = params_.surface_h > 0.0;
  solid_grid_.build(solids.x);
  const double support2 = support_ * support_;
  const double h = params_.h_c;
  const double eps_min = params_.min_fluid_fraction;
  struct Reduced {
    long long clamped = 0;
    double lowest = 1.0;
  } red;
  if (solids.size() == 0) {
    fluid_eps_.assign(nf, 1.0);
  } else {
    fluid_eps_.resize(nf);
    double* const eps = fluid_eps_.data();
    const bool all = own_.fluid_rank < 0 || fluid.owner.size() != fluid.size();
    const auto owner = static_cast<std::uint64_t>(std::max(own_.fluid_rank, 0));
    const auto fraction = [&](int a, Reduced& m) {
      // Across ranks a ghost's comes from its owner (FluidParts::exchange_fraction).
      if (!all && fluid.owner[a] != owner) {
        eps[a] = 1.0;
        return;
      }
      double s = 0.0;
      pairs::for_each_partner(solid_grid_, solids.x.data(), fluid.x[a], support2,
                              [&](int i, const Vec3&, double r2) {
                                const double v = sphere_volume(solids.radius[i]);
                                s += (shares ? submerged_[i] * v : v) * w_(std::sqrt(r2), h);
                              });
      double e = 1.0 - s;
      m.lowest = std::min(m.lowest, e);
      if (e < eps_min) {
        e = eps_min;
        ++m.clamped;
      }
      eps[a] = e;
    };
    const auto join = [](Reduced& t, const Reduced& m) {
      t.clamped += m.clamped, t.lowest = std::min(t.lowest, m.lowest);
    };
    // Dynamic chunks: the work is where the solids are, a band of the fluid particles' order.
    red = pairs::reduce_queries(nf, {threads_, 64}, Reduced{}, fraction, join);
  }
  const long long clamped = red.clamped;
  const double lowest = red.lowest;
  clamped_last_ = clamped;
  clamped_total_ += clamped;
  min_eps_seen_ = std::min(min_eps_seen_, lowest);
  time_spent_ += omp_get_wtime() - t0;
}

void Coupling::compute_forces(const SolidParticles& solids, const sph::FluidParticles& fluid,
                              const sph::WallParticles& walls,
                              const CompleteGhostSolids& complete) {
  std::vector<Vec3>& fluid_accel = fluid_accel_;
  const double t0 = omp_get_wtime();
  const int nf = static_cast<int>(fluid.size());
  const int ns = static_cast<int>(solids.size());
  const double h = params_.h_c;
  const double support2 = support_ * support_;
  const double rho0 = params_.rho_f;
  const int nw = static_cast<int>(walls.size());
  const double vol_w = params_.wall_volume;
  const bool shares = params_.surface_h > 0.0;
  const CouplingParams& P = params_;
  // Across ranks, the sums over the whole take the owned particles (the others' owners add them).
  const bool all_fluid = own_.fluid_rank < 0 || fluid.owner.size() != fluid.size();
  const auto fluid_owner = static_cast<std::uint64_t>(std::max(own_.fluid_rank, 0));
  const auto owns_fluid = [&](int a) { return all_fluid || fluid.owner[a] == fluid_owner; };
  const std::vector<char>* solid_owned = own_.solids;
  if (solid_owned && static_cast<int>(solid_owned->size()) != ns)
    throw Error("coupling: the ownership of " + std::to_string(solid_owned->size()) +
                " solids is given for " + std::to_string(ns));
  const auto owns_solid = [&](int i) { return !solid_owned || (*solid_owned)[i] != 0; };

  // The mean pressure gradient that carries the mixture's weight along periodic axes.
  grad_mean_.setZero();
  if (P.mean_pressure_gradient) {
    std::array<ExactSum, 2> mv;  // mass, volume
    for (int a = 0; a < nf; ++a)
      if (owns_fluid(a)) {
        mv[0].add(fluid.mass[a]);
        mv[1].add(fluid.mass[a] / fluid.rho[a]);
      }
    for (int i = 0; i < ns; ++i)
      if (owns_solid(i)) mv[0].add(solids.mass[i]);
    const std::array<double, 2> whole = sum_over_ranks<2>(mv);
    const double mass = whole[0], volume = whole[1];
    for (int d = 0; d < 3; ++d)
      if (P.periodic[d] && volume > 0.0) grad_mean_[d] = mass * P.gravity[d] / volume;
  }

  SolidCouplingState& st = state_;
  for (auto* v : {&st.force, &st.drag, &st.pressure_force, &st.fluid_velocity, &residual_})
    v->resize(ns);
  for (auto* v : {&st.eps, &st.reynolds, &shepard_, &share_p_}) v->resize(ns);
  // `submerged`: the submerged share of each owned sphere, at the positions of now.
  if (shares) submerged_shares(solids, fluid, walls, false, st.submerged);
  st.submerged.resize(ns);

  fluid_grid_.build(fluid.x);
  if (!shares) wall_grid_.build(walls.x);
  const Vec3 grad_mean = grad_mean_;

  pairs::for_each_query(ns, {threads_, 4}, [&](int i) {
    if (!owns_solid(i)) {  // (its owner's values come with `complete`)
      shepard_[i] = share_p_[i] = 0.0;
      residual_[i].setZero();
      st.force[i].setZero(), st.drag[i].setZero(), st.pressure_force[i].setZero();
      st.fluid_velocity[i].setZero();
      st.eps[i] = 1.0, st.reynolds[i] = 0.0;
      return;
    }
    const Vec3 xi = solids.x[i];
    double s = 0.0, s_eps = 0.0, s_rho = 0.0, c = 0.0;
    Vec3 s_u = Vec3::Zero(), s_grad = Vec3::Zero();
    pairs::for_each_partner(fluid_grid_, fluid.x.data(), xi, support2,
                            [&](int a, const Vec3&, double r2) {
                              const double wv = fluid.mass[a] / fluid.rho[a] * w_(std::sqrt(r2), h);
                              s += wv;
                              s_u += wv * fluid.v[a];
                              s_eps += wv * fluid.eps[a];
                              s_rho += wv * (fluid.rho[a] / fluid.eps[a]);
                              // -V_a W grad p (a_p = -grad p / rho_bar: the pressure accel.)
                              s_grad += (wv * fluid.rho[a]) * fluid.a_p[a];
                            });
    if (!shares) {
      // `completeness`: the forces fade with the water around the sphere over the averaging
      // support (fluid plus wet wall particles), min(1, C / 0.95).
      if (nw > 0)
        pairs::for_each_partner(wall_grid_, walls.x.data(), xi, support2,
                                [&](int w, const Vec3& r, double r2) {
                                  if (walls.hidden(w, r)) return;  // behind a one-sided face
                                  c += vol_w * walls.wet[w] * w_(std::sqrt(r2), h);
                                });
      c += s;
      st.submerged[i] = std::min(1.0, c / kSubmerged);
    }
    const double vol = sphere_volume(solids.radius[i]);
    Vec3 f_drag = Vec3::Zero(), f_p = -vol * grad_mean;
    shepard_[i] = s;
    share_p_[i] = 0.0;
    residual_[i].setZero();
    if (s > 0.0) {
      const Vec3 u = s_u / s;
      const double eps = s_eps / s;
      const double fade = st.submerged[i];
      st.fluid_velocity[i] = u;
      st.eps[i] = eps;
      DragInput in;
      in.diameter = 2.0 * solids.radius[i];
      in.rho_f = rho0;
      in.mu = P.mu;
      in.eps = eps;
      in.u_rel = u - solids.v[i];
      const DragResult d = drag_->fn(in);
      st.reynolds[i] = d.reynolds;
      if (P.drag_force) f_drag = fade * d.force;
      if (P.pressure_gradient_force) {
        // -V grad p, Shepard-interpolated from the fluid particles' SPH pressure forces (walls
        // included), times rho0 / rho: the fluid particles give up V grad p, the sphere gets the
        // buoyancy of water of density rho0 (the difference, a fraction (rho - rho0)/rho of
        // ~0.5 %, is taken from the fluid as a whole, by mass).
        share_p_[i] = vol * fade / s;
        const Vec3 given = share_p_[i] * s_grad;
        const Vec3 got = (rho0 * s / s_rho) * given;
        f_p += got;
        residual_[i] = got - given;  // taken from the fluid as a whole
      }
    } else {
      st.fluid_velocity[i].setZero();
      st.eps[i] = 1.0;
      st.reynolds[i] = 0.0;
    }
    st.drag[i] = f_drag;
    st.pressure_force[i] = f_p;
    st.force[i] = f_drag + f_p;
  });
  // The whole's sums: the interaction on the solids, the residual, the fluid's mass.
  std::array<ExactSum, 7> sums;
  for (int i = 0; i < ns; ++i)
    if (owns_solid(i))
      for (int d = 0; d < 3; ++d) sums[d].add(st.force[i][d]), sums[3 + d].add(residual_[i][d]);
  for (int a = 0; a < nf; ++a)
    if (owns_fluid(a)) sums[6].add(fluid.mass[a]);
  const std::array<double, 7> whole = sum_over_ranks<7>(sums);
  total_solid_ = Vec3(whole[0], whole[1], whole[2]);
  const Vec3 residual(whole[3], whole[4], whole[5]);
  const double fluid_mass = whole[6];
  const Vec3 residual_accel = fluid_mass > 0.0 ? Vec3(residual / fluid_mass) : Vec3::Zero();
  if (complete) complete(shepard_, share_p_, st);

  // Back-reaction, gathered per fluid particle (no two threads write one particle): of the drag
  // and the mean-gradient force by eq. 3, of the pressure-gradient force the very terms the
  // solids received from this particle.
  fluid_accel.assign(nf, Vec3::Zero());
  solid_grid_.build(solids.x);
  const bool react = P.back_reaction && ns > 0;
  pairs::for_each_query(nf, {threads_, 64}, [&](int a) {
    if (!owns_fluid(a)) {  // (across ranks a ghost's comes from its owner)
      fluid_accel[a].setZero();
      return;
    }
    const double va = fluid.mass[a] / fluid.rho[a];
    Vec3 f = -va * grad_mean;
    if (react) {
      Vec3 f_eq5 = Vec3::Zero();
      double share = 0.0;
      const auto gather = [&](int i, const Vec3&, double r2) {
        if (!(shepard_[i] > 0.0)) return;
        const double wv = va * w_(std::sqrt(r2), h);
        f_eq5 += (wv / shepard_[i]) * (st.drag[i] - sphere_volume(solids.radius[i]) * grad_mean);
        share += share_p_[i] * wv;
      };
      pairs::for_each_partner(solid_grid_, solids.x.data(), fluid.x[a], support2, gather);
      f -= f_eq5 + (share * fluid.rho[a]) * fluid.a_p[a];
    }
    fluid_accel[a] = f / fluid.mass[a] - residual_accel;
  });
  std::array<ExactSum, 3> reaction;
  for (int a = 0; a < nf; ++a)
    if (owns_fluid(a))
      for (int d = 0; d < 3; ++d) reaction[d].add(fluid.mass[a] * fluid_accel[a][d]);
  const std::array<double, 3> r = sum_over_ranks<3>(reaction);
  total_fluid_ = Vec3(r[0], r[1], r[2]);
  time_spent_ += omp_get_wtime() - t0;
}

std::size_t Coupling::memory_bytes() const {
  const SolidCouplingState& q = state_;
  return vector_bytes(shepard_, share_p_, residual_, fluid_accel_, submerged_, q.force, q.drag,
                      q.pressure_force, q.fluid_velocity, q.eps, q.reynolds, q.submerged) +
         solid_grid_.memory_bytes() + fluid_grid_.memory_bytes() + wall_grid_.memory_bytes() +
         surface_fluid_grid_.memory_bytes() + surface_wall_grid_.memory_bytes();
}

}  // namespace wetsep::coupling
