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
// A batch of one solid's fluid partners within the support (pairs::for_each_partner_batch).
struct alignas(64) GatherLanes {
  static constexpr int size = 64;
  int j[size];
  double rx[size], ry[size], rz[size], r2[size];
};

// The pair driver's test for the lanes: every partner within the support.
constexpr auto keep_within = [](int, const Vec3&, int within) { return within; };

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
  kernel_ = piece_index(sph::Kernels{}, params_.kernel);
  support_ = k.support * params_.h_c;
  drag_ = &drag_law(params_.drag);
  // Cells of half the support: a search visits the rows of cells the support reaches
  // (CellGrid::for_each_range_within), about 2.4 candidates per partner against 6.4 in the 27
  // support-sized cells around a point.
  solid_grid_.setup(domain_, 0.5 * support_, params_.periodic, support_);
  fluid_grid_.setup(domain_, 0.5 * support_, params_.periodic, support_);
  wall_grid_.setup(domain_, 0.5 * support_, params_.periodic, support_);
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
  const int ns = static_cast<int>(solids.size());
  // `submerged`: only the submerged part of each sphere displaces water (every solid held:
  // across ranks the ghosts' as well, from the water this rank holds around them).
  submerged_shares(solids, fluid, walls, true, submerged_);
  const bool shares = params_.surface_h > 0.0;
  solid_grid_.build(solids.x);
  // The cells with a solid within 3 cells of half the support (more than a search spans): a
  // fluid particle whose cell has none has no solid partner, without a search.
  solid_grid_.occupied_within(3, near_solids_, near_scratch_);
  fluid_rows_.prepare(solid_grid_, nf, support_);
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
    // The volume each solid displaces (`submerged`: its submerged part).
    displaced_.resize(ns);
    for (int i = 0; i < ns; ++i) {
      const double v = sphere_volume(solids.radius[i]);
      displaced_[i] = shares ? submerged_[i] * v : v;
    }
    const double* const vol = displaced_.data();
    const Vec3* const xs = solids.x.data();
    const double support = support_;
    with_kernel([&](auto kernel) {
      using K = typename decltype(kernel)::type;
      const typename K::Value w(h);
      const auto fraction = [&](int a, Reduced& m) {
        // Across ranks a ghost's comes from its owner (FluidParts::exchange_fraction).
        if (!all && fluid.owner[a] != owner) {
          eps[a] = 1.0;
          return;
        }
        double s = 0.0;
        if (near_solids_[solid_grid_.cell_of(fluid.x[a])]) {
          GatherLanes L;
          const auto evaluate = [&](int nl) {
#pragma omp simd reduction(+ : s)
            for (int q = 0; q < nl; ++q) s += vol[L.j[q]] * w.lane(std::sqrt(L.r2[q]));
          };
          pairs::for_each_partner_batch(solid_grid_, xs, fluid.x[a], support, L, keep_within,
                                        evaluate, &fluid_rows_, a);
        }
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
    });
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
  solid_rows_.prepare(fluid_grid_, ns, support_);
  solid_wall_rows_.prepare(wall_grid_, ns, support_);
  const Vec3 grad_mean = grad_mean_;

  // What the gathers at the solids read of each fluid particle, in one place.
  // (Made once per step by all threads: the gathers then divide no more per pair.)
  at_solids_.resize(nf);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int a = 0; a < nf; ++a)
    at_solids_[a] = {fluid.mass[a] / fluid.rho[a], fluid.v[a],   fluid.eps[a],
                     fluid.rho[a] / fluid.eps[a],  fluid.rho[a], fluid.a_p[a]};
  const FluidAtSolids* const at = at_solids_.data();
  // `completeness`: each wall particle's wet volume.
  wet_vol_.resize(shares ? 0 : nw);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int q = 0; q < static_cast<int>(wet_vol_.size()); ++q) wet_vol_[q] = vol_w * walls.wet[q];
  const double* const wet_vol = wet_vol_.data();
  const bool one_sided = walls.one_sided > 0;
  const Vec3* const xf = fluid.x.data();
  const Vec3* const xs = solids.x.data();
  const double support = support_;
  with_kernel([&](auto kernel) {
    using K = typename decltype(kernel)::type;
    const typename K::Value w(h);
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
      // The fluid partners in batches (the pair driver's lanes), their terms by one loop the
      // compiler vectorises.
      GatherLanes L;  // (on the stack, not initialised)
      double sx = 0.0, sy = 0.0, sz = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
      double s_own = 0.0, jx = 0.0, jy = 0.0, jz = 0.0;  // (`undisturbed`)
      const auto evaluate = [&](int nl) {
#pragma omp simd reduction(+ : s, s_eps, s_rho, sx, sy, sz, gx, gy, gz)
        for (int q = 0; q < nl; ++q) {
          const FluidAtSolids& f = at[L.j[q]];
          const double wv = f.vol * w.lane(std::sqrt(L.r2[q]));
          s += wv;
          sx += wv * f.v.x(), sy += wv * f.v.y(), sz += wv * f.v.z();
          s_eps += wv * f.eps;
          s_rho += wv * f.rho_true;
          // -V_a W grad p (a_p = -grad p / rho_bar: the pressure acceleration)
          const double wr = wv * f.rho;
          gx += wr * f.a_p.x(), gy += wr * f.a_p.y(), gz += wr * f.a_p.z();
        }
        // `undisturbed`: the sphere's own share of each eps_a (V_i W_ai) and the fluid's volume
        // flux eps_a u_a, averaged (a loop of their own: the sums above stay the same bits either
        // way, at the cost of the kernel evaluated twice per pair while it is on).
        if (!P.undisturbed) return;
#pragma omp simd reduction(+ : s_own, jx, jy, jz)
        for (int q = 0; q < nl; ++q) {
          const FluidAtSolids& f = at[L.j[q]];
          const double wk = w.lane(std::sqrt(L.r2[q]));
          const double wv = f.vol * wk;
          s_own += wv * wk;
          const double we = wv * f.eps;
          jx += we * f.v.x(), jy += we * f.v.y(), jz += we * f.v.z();
        }
      };
      pairs::for_each_partner_batch(fluid_grid_, xf, xi, support, L, keep_within, evaluate,
                                    &solid_rows_, i);
      s_u = Vec3(sx, sy, sz);
      s_grad = Vec3(gx, gy, gz);
      if (!shares) {
        // `completeness`: the forces fade with the water around the sphere over the averaging
        // support (fluid plus wet wall particles), min(1, C / 0.95).
        if (nw > 0) {
          const auto evaluate_walls = [&](int nl) {
#pragma omp simd reduction(+ : c)
            for (int q = 0; q < nl; ++q) c += wet_vol[L.j[q]] * w.lane(std::sqrt(L.r2[q]));
          };
          const auto keep_wall = [&](int q, const Vec3& r, int within) {  // not behind a face
            return one_sided && within ? static_cast<int>(!walls.hidden(q, r)) : within;
          };
          pairs::for_each_partner_batch(wall_grid_, walls.x.data(), xi, support, L, keep_wall,
                                        evaluate_walls, &solid_wall_rows_, i);
        }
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
        if (P.undisturbed) {
          // Without the sphere: its own share sigma of the averaged solids fraction (V_i W_ai in
          // every eps_a, Shepard-averaged) and of the volume flux (sigma v_i, which the fluid's
          // return flow balances) taken out: eps' = eps + sigma, u' = (<eps u> + sigma v_i) /
          // (eps + sigma), <eps u> the averaged flux. An isolated sphere so sees eps' = 1 and no
          // return flow of its own (docs/models.md, "The sphere's own disturbance").
          // `submerged`: the sphere displaces its submerged share.
          const double own = (shares ? st.submerged[i] * vol : vol) * s_own / s;
          const Vec3 flux = Vec3(jx, jy, jz) / s;
          in.u_rel = (flux + own * solids.v[i]) / (eps + own) - solids.v[i];
          in.eps = std::min(1.0, eps + own);
        }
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
  solid_grid_.occupied_within(3, near_solids_, near_scratch_);
  fluid_rows_.prepare(solid_grid_, nf, support_);
  const bool react = P.back_reaction && ns > 0;
  // Per solid what each fluid particle near it takes: its drag (and mean-gradient force) over S_i,
  // and its pressure-gradient share (none from a solid without fluid, S_i = 0).
  reaction_.resize(ns);
  for (int i = 0; i < ns; ++i) {
    const bool any = shepard_[i] > 0.0;
    reaction_[i] = {
        any ? shepard_[i] : 1.0,
        any ? Vec3(st.drag[i] - sphere_volume(solids.radius[i]) * grad_mean) : Vec3(Vec3::Zero()),
        any ? share_p_[i] : 0.0};
  }
  const ReactionOfSolid* const re = reaction_.data();
  with_kernel([&](auto kernel) {
    using K = typename decltype(kernel)::type;
    const typename K::Value w(h);
    pairs::for_each_query(nf, {threads_, 64}, [&](int a) {
      if (!owns_fluid(a)) {  // (across ranks a ghost's comes from its owner)
        fluid_accel[a].setZero();
        return;
      }
      const double va = fluid.mass[a] / fluid.rho[a];
      Vec3 f = -va * grad_mean;
      if (react && near_solids_[solid_grid_.cell_of(fluid.x[a])]) {
        Vec3 f_eq5 = Vec3::Zero();
        double share = 0.0;
        double fx = 0.0, fy = 0.0, fz = 0.0;
        GatherLanes L;
        const auto evaluate = [&](int nl) {
#pragma omp simd reduction(+ : fx, fy, fz, share)
          for (int q = 0; q < nl; ++q) {
            const ReactionOfSolid& o = re[L.j[q]];
            const double wv = va * w.lane(std::sqrt(L.r2[q]));
            const double ws = wv / o.shepard;
            fx += ws * o.force.x(), fy += ws * o.force.y(), fz += ws * o.force.z();
            share += o.share * wv;
          }
        };
        pairs::for_each_partner_batch(solid_grid_, xs, fluid.x[a], support, L, keep_within,
                                      evaluate, &fluid_rows_, a);
        f_eq5 = Vec3(fx, fy, fz);
        f -= f_eq5 + (share * fluid.rho[a]) * fluid.a_p[a];
      }
      fluid_accel[a] = f / fluid.mass[a] - residual_accel;
    });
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
  return vector_bytes(shepard_, share_p_, residual_, fluid_accel_, submerged_, displaced_,
                      at_solids_, reaction_, wet_vol_, near_solids_, near_scratch_, q.force, q.drag,
                      q.pressure_force, q.fluid_velocity, q.eps, q.reynolds, q.submerged) +
         solid_grid_.memory_bytes() + fluid_grid_.memory_bytes() + wall_grid_.memory_bytes() +
         fluid_rows_.memory_bytes() + solid_rows_.memory_bytes() + solid_wall_rows_.memory_bytes() +
         surface_fluid_grid_.memory_bytes() + surface_wall_grid_.memory_bytes();
}

}  // namespace wetsep::coupling
