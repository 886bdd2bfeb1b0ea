#include "wetsep/sph/fluid_system.hpp"

#include "wetsep/core/memory.hpp"

#include "wetsep/geometry/wall_sampling.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/neighbors/pair_driver.hpp"
#include "wetsep/sph/pair_terms.hpp"

namespace wetsep::sph {

namespace {

double now() {
  return omp_get_wtime();
}

template <class T>
void permute(std::vector<T>& v, const std::vector<int>& perm, std::vector<T>& tmp) {
  tmp.resize(v.size());
  for (std::size_t i = 0; i < perm.size(); ++i) tmp[i] = v[perm[i]];
  v.swap(tmp);
}

}  // namespace

FluidSystem::FluidSystem(const FluidParams& params, const Vec3& gravity, const Box& domain,
                         std::array<bool, 3> periodic)
    : params_(params), g_(gravity), domain_(domain), periodic_(periodic) {
  if (!(params_.dx > 0.0) || !(params_.h > 0.0))
    throw Error("fluid: spacing and smoothing length must be positive");
  const KernelInfo& k = kernel(params_.kernel);  // throws for unknown names, listing them
  for_each_piece(Kernels{}, [&](auto kernel) {   // the pair loop of the kernel named
    using K = typename decltype(kernel)::type;
    if (params_.kernel == K::name) {
      compute_kernel_ = &FluidSystem::compute_impl<K>;
      profile_kernel_ = &FluidSystem::profile_impl<K>;
    }
  });
  if (!compute_kernel_) throw Error("fluid: kernel '" + params_.kernel + "' has no pair loop");
  diffusion_ = piece_index(Diffusions{}, params_.diffusion);
  if (diffusion_ < 0) {
    std::string known;
    for (const std::string& name : piece_names(Diffusions{})) known += " " + name;
    throw Error("fluid: unknown density diffusion '" + params_.diffusion + "' (known:" + known +
                ")");
  }
  support_ = k.support * params_.h;
  // Cells of half the support: the searches visit the rows of cells the support reaches
  // (CellGrid::for_each_range_within), about a third of the points of 27 support-sized cells.
  grid_.setup(domain_, 0.5 * support_, periodic_, support_);
  wall_grid_.setup(domain_, 0.5 * support_, periodic_, support_);
  // The pair loops' range buffers hold 128: enough while no cell is narrower than half the
  // support. The search pads the radius by 1e-9 for rounding, so a point on a cell boundary spans
  // 6 cells per axis: at most 6 x 6 rows, each at most two ranges (72).
  if (grid_.cell_size() < 0.5 * support_ * (1.0 - 1e-9) ||
      wall_grid_.cell_size() < 0.5 * support_ * (1.0 - 1e-9))
    throw Error("fluid: neighbour cells narrower than half the kernel support");
}

FluidSystem::~FluidSystem() = default;

void FluidSystem::add_particles(const std::vector<Vec3>& x, const std::vector<double>& rho,
                                const std::vector<double>& mass) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    p_.x.push_back(grid_.wrap(x[i]));
    p_.v.push_back(Vec3::Zero());
    p_.a.push_back(Vec3::Zero());
    p_.rho.push_back(rho[i]);
    p_.drho.push_back(0.0);
    p_.p.push_back(params_.eos.pressure(rho[i]));
    p_.mass.push_back(mass[i]);
    p_.eps.push_back(1.0);
    p_.id.push_back(next_id_++);
    p_.order_cell.push_back(0);
  }
}

void FluidSystem::build_grid() {
  grid_.build(p_.x);
}

void FluidSystem::compute(double t) {
  double t0 = now();
  set_wall_time(t);
  build_grid();
  // The wall particles within reach of the fluid: chosen anew once the fluid and the walls may
  // have moved kWallReselect supports towards each other (the result does not depend on when:
  // the others are beyond the reach of any fluid particle, and the active ones keep their order).
  if (!wall_selected_ || wall_drift_ > kWallReselect * support_)
    select_wall_particles();
  else
    place_walls(w_);
  bool moving = false;
  for (const auto& w : walls_) moving = moving || w->moving();
  if (moving || !wall_grid_built_) {
    wall_grid_.build(w_.x);
    // The cells with a wall particle within 3 cells of half the support (more than a search
    // spans): a fluid particle whose cell has none has no wall partner, without a search.
    wall_grid_.occupied_within(3, near_walls_, near_scratch_);
  }
  wall_grid_built_ = true;
  all_dirty_ = true;
  timings_.neighbours += now() - t0;
  (this->*compute_kernel_)();
}

template <class K>
void FluidSystem::compute_impl() {
  double t0 = now();
  equation_of_state();
  timings_.eos += now() - t0;
  wall_particles_from_fluid<K>();
  timings_.boundary += now() - t0;
  t0 = now();
  pair_forces<K>();
  timings_.forces += now() - t0;
}

template <class K>
void FluidSystem::profile_impl(int reps, PassProfile& out) {
  // Round by round, every pass once, each pass's fastest evaluation kept: a burst of the host's
  // other work then spoils one round of one pass, not the differences between the levels.
  const auto best = [&](double& t, auto&& pass) {
    const double t0 = now();
    pass();
    t = std::min(t, now() - t0);
  };
  out.neighbours = out.eos = out.walls = 1e300;
  out.pair_loop.fill(1e300);
  for (int r = 0; r < reps; ++r) {
    best(out.neighbours, [&] {
      build_grid();
      wall_grid_.build(w_.x);
      wall_grid_.occupied_within(3, near_walls_, near_scratch_);
    });
    best(out.eos, [&] { equation_of_state(); });
    best(out.walls, [&] { wall_particles_from_fluid<K>(); });
    best(out.pair_loop[0], [&] { pair_forces<K, terms::kLevels[0]>(); });
    best(out.pair_loop[1], [&] { pair_forces<K, terms::kLevels[1]>(); });
    best(out.pair_loop[2], [&] { pair_forces<K, terms::kLevels[2]>(); });
    best(out.pair_loop[3], [&] { pair_forces<K, terms::kLevels[3]>(); });
    best(out.pair_loop[4], [&] { pair_forces<K, terms::kLevels[4]>(); });
    best(out.pair_loop[5], [&] { pair_forces<K, terms::kLevels[5]>(); });  // (the step's)
  }
}

FluidSystem::PassProfile FluidSystem::profile_passes(int reps) {
  if (reps < 1) throw Error("fluid: the profile needs at least one evaluation per pass");
  PassProfile out;
  out.reps = reps;
  out.particles = static_cast<long long>(p_.size());
  out.wall_particles = static_cast<long long>(w_.size());
  // The passes at the state as it is, in `reps` rounds; the full pair loop last in each, so
  // that the derivatives are left as the step's evaluation made them (every pass is a function
  // of the state alone).
  (this->*profile_kernel_)(reps, out);
  out.fluid_pairs = last_pairs_[0];
  out.wall_pairs = last_pairs_[1];
  return out;
}

void FluidSystem::equation_of_state() {
  const int nf = static_cast<int>(p_.size());
  const Tait eos = params_.eos;
  const bool volume_form = params_.pressure_form == FluidParams::PressureForm::volume;
  // The equation of state at every fluid particle, and the per-particle factors of the pair
  // terms, once per step, so that the pair loops divide once per pair: mass, density and its
  // reciprocal, the pressure term (p / rho^2, or p in the volume form) and the true density
  // rho_bar / eps (the equation of state's, the diffusion's and the wall extrapolation's).
  aux_.resize(nf);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int b = 0; b < nf; ++b) {
    const double rho = p_.rho[b], inv = 1.0 / rho, rho_true = rho / p_.eps[b];
    const double pb = eos.pressure(rho_true);
    p_.p[b] = pb;
    aux_[b] = {p_.mass[b], rho, inv, volume_form ? pb : pb * inv * inv, rho_true};
  }
}

template <class K>
void FluidSystem::wall_particles_from_fluid() {
  const int nw = static_cast<int>(w_.size());
  const double h = params_.h;
  const Tait eos = params_.eos;
  const Vec3 g = g_;
  // Wall particles: pressure and no-slip velocity from the fluid around them (Adami et al.).
  wsum_.resize(nw);
  w_.wet.resize(nw, 1.0);
  const double head = 0.1 * eos.rho0 * g.norm() * h;  // the pressure of 0.1 h of water
  const typename K::Value value_w(h);
  const bool one_sided = w_.one_sided > 0;
  // Cells with fluid within reach of the support (3 half-support cells, more than the search
  // spans): a wall particle whose cell has none finds no fluid and is dry, without a search.
  grid_.occupied_within(3, near_fluid_, near_scratch_);
  wall_rows_.prepare(grid_, nw, support_);
  pairs::for_each_query(nw, {threads_, 256}, [&](int w) {
    const Vec3 xw = w_.x[w];
    if (!near_fluid_[grid_.cell_of(xw)]) {
      wsum_[w] = 0.0;
      w_.wet[w] = head > 0.0 ? 0.0 : 1.0;
      w_.p[w] = 0.0;
      w_.rho[w] = eos.rho0;
      w_.v_ghost[w] = w_.v_wall[w];
      return;
    }
    double sw = 0.0, sp = 0.0;
    Vec3 srho = Vec3::Zero(), su = Vec3::Zero();
    const auto sum = [&](int f, const Vec3& r, double r2) {
      if (one_sided && w_.hidden(w, -r)) return;  // behind a one-sided particle's face
      const double wk = value_w(std::sqrt(r2));
      sw += wk;
      sp += p_.p[f] * wk;
      srho += (aux_[f].rho_true * wk) * r;
      su += wk * p_.v[f];
    };
    pairs::for_each_partner_within(grid_, p_.x.data(), xw, support_, sum, &wall_rows_, w);
    wsum_[w] = sw;
    if (sw > 0.0) {
      // The wall's acceleration there (Adami et al. 2012, eq. 27): the ramps' linear and
      // angular accelerations and the centripetal one (none for a wall at rest).
      const WallPose& pose = wall_pose_[w_.wall[w]];
      const Vec3 a_wall = pose.fixed ? Vec3(Vec3::Zero()) : pose.acceleration_at(xw);
      const double p_raw = (sp + (g - a_wall).dot(srho)) / sw;
      // Clipped at zero: above the free surface the hydrostatic extrapolation turns negative
      // and would pull the water up the wall.
      const double pw = std::max(0.0, p_raw);
      // Dry wall particles, above the free surface (negative extrapolated pressure), border the
      // air, not the water: they leave the fluid's sums, as the air does. The weight falls from
      // 1 at zero pressure to 0 at -head, so a surface moving along a wall changes it smoothly.
      // Without gravity every wall particle is wet.
      w_.wet[w] = head > 0.0 ? std::clamp(1.0 + p_raw / head, 0.0, 1.0) : 1.0;
      w_.p[w] = pw;
      w_.rho[w] = eos.density(std::max(pw, -0.99 * eos.b()));
      w_.v_ghost[w] = 2.0 * w_.v_wall[w] - su / sw;
    } else {
      w_.wet[w] = head > 0.0 ? 0.0 : 1.0;
      w_.p[w] = 0.0;
      w_.rho[w] = eos.rho0;
      w_.v_ghost[w] = w_.v_wall[w];
    }
  });
}

template <class K, unsigned kTerms>
void FluidSystem::pair_forces() {
  const int nf = static_cast<int>(p_.size());
  const int nw = static_cast<int>(w_.size());
  const double h = params_.h;
  const double eta2 = 0.01 * h * h;
  const Tait eos = params_.eos;
  const double nu = params_.viscosity / eos.rho0;
  const double vol0 = params_.dx * params_.dx * params_.dx;
  const Vec3 g = g_;
  const bool volume_form = params_.pressure_form == FluidParams::PressureForm::volume;
  const bool one_sided = w_.one_sided > 0;
  const int diffusion = diffusion_;
  const double diff_coef = 2.0 * params_.delta * h * eos.c0;
  const double alpha_c = params_.alpha * eos.c0 * h;
  // Against the walls: on the no-slip ghost velocity, on the wall's own (free slip) or none.
  const auto wall_av = params_.wall_artificial_viscosity;
  const double alpha_wall = wall_av == FluidParams::WallViscosity::none ? 0.0 : alpha_c;
  const double av_ghost = wall_av == FluidParams::WallViscosity::no_slip ? 1.0 : 0.0;
  const double av_wall = wall_av == FluidParams::WallViscosity::free_slip ? 1.0 : 0.0;
  const double inv_b = 1.0 / eos.b();
  const double inv_gamma = 1.0 / eos.gamma;
  // The hydrostatic part of Fourtakas' diffusion: a periodic axis carries no hydrostatic
  // pressure difference (the pressure is periodic), so gravity along it does not count.
  Vec3 g_hydro = g;
  for (int d = 0; d < 3; ++d)
    if (periodic_[d]) g_hydro[d] = 0.0;
  p_.a_p.resize(nf);
  // Wall particles: wet-weighted mass and volume, reciprocal density and pressure term.
  wall_aux_.resize(nw);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int w = 0; w < nw; ++w) {
    const double rho = w_.rho[w], inv = 1.0 / rho;
    wall_aux_[w] = {rho * vol0 * w_.wet[w], rho, inv, volume_form ? w_.p[w] : w_.p[w] * inv * inv,
                    vol0 * w_.wet[w]};
  }
  const typename K::Gradient grad_f(h);
  const Vec3* const xs = p_.x.data();
  const Vec3* const vs = p_.v.data();
  const PairAux* const ax = aux_.data();
  const Vec3* const wx = w_.x.data();
  const Vec3* const wv = w_.v_wall.data();
  const Vec3* const wg = w_.v_ghost.data();
  const PairAux* const wa = wall_aux_.data();
  const double rho0 = eos.rho0;
  // What the loop reduces over the particles: the largest acceleration and speed (squared) and
  // sound speed, and the force of the walls on the fluid.
  struct Reduced {
    double amax = 0.0, vmax = 0.0, cmax = 0.0;
    double fwx = 0.0, fwy = 0.0, fwz = 0.0;
    long long fluid_pairs = 0, wall_pairs = 0;  // partners within the support
  };
  const auto join = [](Reduced& t, const Reduced& e) {
    t.amax = std::max(t.amax, e.amax), t.vmax = std::max(t.vmax, e.vmax);
    t.cmax = std::max(t.cmax, e.cmax);
    t.fwx += e.fwx, t.fwy += e.fwy, t.fwz += e.fwz;
    t.fluid_pairs += e.fluid_pairs, t.wall_pairs += e.wall_pairs;
  };
  // The particles evaluated: all, or in a run across ranks the owned ones.
  const bool all = p_.owner.empty();
  if (!all) {
    active_.clear();
    for (int i = 0; i < nf; ++i)
      if (p_.owner[i] == rank_u()) active_.push_back(i);
  }
  const int* const active = active_.data();
  fluid_rows_.prepare(grid_, nf, support_);
  fluid_wall_rows_.prepare(wall_grid_, nf, support_);
  const bool ext = a_ext_.size() == p_.size();  // (the coupling's reaction, for the time step)
  const auto particle = [&](int k, Reduced& e) {
    const int a = all ? k : active[k];
    FluidLanes L;  // (on the stack, not initialised)
    const Vec3 xa = xs[a], va = vs[a];
    const double rhoa = ax[a].rho, inv_rhoa = ax[a].inv_rho, epsa = p_.eps[a];
    const double pa = p_.p[a], pa_term = ax[a].pterm, rho_true_a = ax[a].rho_true;
    const PairConstants c{rhoa,      inv_rhoa, pa,         pa_term,   rho_true_a, epsa,
                          eta2,      nu,       alpha_c,    diff_coef, rho0,       inv_b,
                          inv_gamma, g_hydro,  alpha_wall, av_ghost,  av_wall};
    PairSums sums, wall_sums;     // over the fluid and over the wall particles
    int n_fluid = 0, n_wall = 0;  // partners within the support
    // The fluid neighbours in batches: the driver gathers the candidates within the support
    // into lanes, kept by a test without branches; their data are gathered here, the pair terms
    // computed by one loop that the compiler vectorises, and summed in the candidates' order.
    const auto evaluate = [&](int nl) {
      for (int q = 0; q < nl; ++q) {
        const int j = L.j[q];
        const PairAux& b = ax[j];
        L.m[q] = b.m;
        L.rho[q] = b.rho;
        L.inv_rho[q] = b.inv_rho;
        L.pterm[q] = b.pterm;
        L.rho_true[q] = b.rho_true;
        const Vec3 uab = va - vs[j];
        L.ux[q] = uab.x();
        L.uy[q] = uab.y();
        L.uz[q] = uab.z();
      }
      n_fluid += nl;
      if constexpr ((kTerms & terms::kDiffusion) != 0u) {
        with_piece(Diffusions{}, diffusion, [&](auto piece) {  // the diffusion named
          using D = typename decltype(piece)::type;
          if (volume_form)
            pair_terms<false, true, D, kTerms>(L, nl, grad_f, c, sums);
          else
            pair_terms<false, false, D, kTerms>(L, nl, grad_f, c, sums);
        });
      } else if (volume_form) {
        pair_terms<false, true, NoDiffusion, kTerms>(L, nl, grad_f, c, sums);
      } else {
        pair_terms<false, false, NoDiffusion, kTerms>(L, nl, grad_f, c, sums);
      }
    };
    const auto keep = [a](int j, const Vec3&, int within) { return within & (j != a); };
    pairs::for_each_partner_batch(grid_, xs, xa, support_, L, keep, evaluate, &fluid_rows_, a);
    // The wall particles the same way (their lanes: the wet-weighted mass and volume, the
    // velocity against the wall's and against the no-slip ghost velocity).
    const auto evaluate_walls = [&](int nl) {
      for (int q = 0; q < nl; ++q) {
        const int w = L.j[q];
        const PairAux& b = wa[w];  // m: wet-weighted mass; rho_true: wet-weighted volume
        L.m[q] = b.m;
        L.rho[q] = b.rho;
        L.inv_rho[q] = b.inv_rho;
        L.pterm[q] = b.pterm;
        L.rho_true[q] = b.rho_true;
        const Vec3 uw = va - wv[w], ug = va - wg[w];
        L.wx[q] = uw.x();
        L.wy[q] = uw.y();
        L.wz[q] = uw.z();
        L.ux[q] = ug.x();
        L.uy[q] = ug.y();
        L.uz[q] = ug.z();
      }
      n_wall += nl;
      if (volume_form)
        pair_terms<true, true, NoDiffusion, kTerms>(L, nl, grad_f, c, wall_sums);
      else
        pair_terms<true, false, NoDiffusion, kTerms>(L, nl, grad_f, c, wall_sums);
    };
    const auto keep_wall = [&](int w, const Vec3& r, int within) {  // not behind a face
      return one_sided && within ? static_cast<int>(!w_.hidden(w, r)) : within;
    };
    if (near_walls_[wall_grid_.cell_of(xa)])
      pairs::for_each_partner_batch(wall_grid_, wx, xa, support_, L, keep_wall, evaluate_walls,
                                    &fluid_wall_rows_, a);
    const Vec3 acc_w(wall_sums.ax, wall_sums.ay, wall_sums.az);
    const Vec3 acc_p_w(wall_sums.px, wall_sums.py, wall_sums.pz);
    const Vec3 acc_p = Vec3(sums.px, sums.py, sums.pz) + acc_p_w;
    Vec3 acc = Vec3(sums.ax, sums.ay, sums.az) + acc_w;
    const double drho = sums.drho + wall_sums.drho;
    const Vec3 f_wall = ax[a].m * (acc_w + acc_p_w);
    e.fwx += f_wall[0], e.fwy += f_wall[1], e.fwz += f_wall[2];
    p_.a_p[a] = acc_p;
    acc += acc_p + g;
    p_.a[a] = acc;
    p_.drho[a] = drho;
    // The force criterion sees what the kicks apply: the coupling's reaction too.
    const Vec3 a_all = ext ? Vec3(acc + a_ext_[a]) : acc;
    e.amax = std::max(e.amax, a_all.squaredNorm());
    e.vmax = std::max(e.vmax, va.squaredNorm());
    e.cmax = std::max(e.cmax, eos.sound_speed(rho_true_a));
    e.fluid_pairs += n_fluid, e.wall_pairs += n_wall;
  };
  const int nq = all ? nf : static_cast<int>(active_.size());
  const Reduced red = pairs::reduce_queries(nq, {threads_, 128}, Reduced{}, particle, join);
  const double amax = red.amax, vmax = red.vmax, cmax = red.cmax;
  const double fwx = red.fwx, fwy = red.fwy, fwz = red.fwz;
  wall_force_ = Vec3(fwx, fwy, fwz);
  last_pairs_ = {red.fluid_pairs, red.wall_pairs};
  max_accel_ = std::sqrt(amax);
  max_speed_ = std::sqrt(vmax);
  max_sound_ = std::max(cmax, eos.c0);
}

void FluidSystem::swap_fluid_fraction(std::vector<double>& eps) {
  if (eps.size() != p_.size())
    throw Error("fluid: a fluid fraction for " + std::to_string(eps.size()) + " particles, not " +
                std::to_string(p_.size()));
  p_.eps.swap(eps);
}

TimeStepLimits FluidSystem::stable_time_step() const {
  const double nu = params_.viscosity / params_.eos.rho0;
  return sph_time_step(params_.h, max_sound_, max_speed_, nu, max_accel_, params_.time_step_factor);
}

void FluidSystem::step(double dt, double t_new) {
  kick_drift(dt, t_new);
  compute_and_kick(dt, t_new);
}

void FluidSystem::kick_drift(double dt, double t_new) {
  double t0 = now();
  set_wall_time(t_new);  // (where the drift's particles are kept out of them)
  const int n = static_cast<int>(p_.size());
  v_half_.resize(n);
  rho_half_.resize(n);
  const double hdt = 0.5 * dt;
  const bool ext = !a_ext_.empty();
  if (ext && a_ext_.size() != p_.size())
    throw Error("fluid: external accelerations do not match the particles");
  wall_impulse_ += hdt * wall_force_;
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int i = 0; i < n; ++i) {
    const Vec3 ai = ext ? Vec3(p_.a[i] + a_ext_[i]) : p_.a[i];
    const Vec3 vh = p_.v[i] + hdt * ai;
    const double rh = p_.rho[i] + hdt * p_.drho[i];
    v_half_[i] = vh;
    rho_half_[i] = rh;
    p_.x[i] = grid_.wrap(p_.x[i] + dt * vh);
    // Predicted to t_new for the force evaluation.
    p_.v[i] = vh + hdt * ai;
    p_.rho[i] = rh + hdt * p_.drho[i];
  }
  if (!walls_.empty()) keep_out_of_walls(dt);
  // How far the fluid and the walls may have closed in on each other since the wall particles
  // were chosen: the fluid's largest drift and the walls' largest speed over the domain (at a
  // corner of it: the speed of a rigid motion is convex in the position).
  double wall_speed = 0.0;
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    if (!walls_[w]->moving()) continue;
    for (int c = 0; c < 8; ++c) {
      const Vec3 corner((c & 1) ? domain_.max.x() : domain_.min.x(),
                        (c & 2) ? domain_.max.y() : domain_.min.y(),
                        (c & 4) ? domain_.max.z() : domain_.min.z());
      wall_speed = std::max(wall_speed, wall_pose_[w].velocity_at(corner).norm());
    }
  }
  wall_drift_ += dt * (max_speed_ + 2.0 * dt * max_accel_ + wall_speed);
  timings_.integrate += now() - t0;
  remove_escaped();
}

void FluidSystem::compute_and_kick(double dt, double t_new) {
  compute(t_new);
  const double hdt = 0.5 * dt;
  const bool ext = !a_ext_.empty();
  wall_impulse_ += hdt * wall_force_;
  const double t0 = now();
  const int m = static_cast<int>(p_.size());
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int i = 0; i < m; ++i) {
    const Vec3 ai = ext ? Vec3(p_.a[i] + a_ext_[i]) : p_.a[i];
    p_.v[i] = v_half_[i] + hdt * ai;
    p_.rho[i] = rho_half_[i] + hdt * p_.drho[i];
  }
  timings_.integrate += now() - t0;
}

void FluidSystem::remove_escaped() {
  const std::size_t n = p_.size();
  std::size_t k = 0;
  last_removed_.clear();
  long long removed_owned = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool finite = std::isfinite(p_.x[i].squaredNorm()) &&
                        std::isfinite(p_.v[i].squaredNorm()) && std::isfinite(p_.rho[i]) &&
                        p_.rho[i] > 0.0;
    if (!finite && !non_finite_ && owns(i)) {
      const char* q = !std::isfinite(p_.x[i].squaredNorm())   ? "position"
                      : !std::isfinite(p_.v[i].squaredNorm()) ? "velocity"
                                                              : "density";
      non_finite_ = NonFinite{q, p_.id[i], p_.x[i], p_.v[i], p_.rho[i]};
    }
    bool keep = finite;
    for (int d = 0; d < 3 && keep; ++d)
      if (!periodic_[d] && (p_.x[i][d] < domain_.min[d] || p_.x[i][d] > domain_.max[d]))
        keep = false;
    if (!keep) {
      last_removed_.push_back(static_cast<int>(i));
      removed_owned += owns(i);
      continue;
    }
    if (k != i) {
      p_.for_each_field([&](const char*, auto& a, FieldUse) {
        if (a.size() == n) a[k] = a[i];
      });
      v_half_[k] = v_half_[i];
      rho_half_[k] = rho_half_[i];
      if (!a_ext_.empty()) a_ext_[k] = a_ext_[i];
    }
    ++k;
  }
  if (k == n) return;
  removed_ += removed_owned;
  margin_.clear();  // measured again at the next step
  p_.for_each_field([&](const char*, auto& a, FieldUse) {
    if (a.size() == n) a.resize(k);
  });
  v_half_.resize(k);
  rho_half_.resize(k);
  if (!a_ext_.empty()) a_ext_.resize(k);
}

void FluidSystem::sort_by_cell() {
  margin_.clear();
  const int nf = static_cast<int>(p_.size());
  if (nf == 0) return;
  build_grid();
  perm_.assign(grid_.sorted().begin(), grid_.sorted().end());
  // By id within a cell (the grid lists a cell's particles in their order before).
  const int cells = static_cast<int>(grid_.dims()[0]) * grid_.dims()[1] * grid_.dims()[2];
  const auto by_id = [&](int a, int b) { return p_.id[a] < p_.id[b]; };
  for (int c = 0; c < cells; ++c)
    if (grid_.cell_end(c) - grid_.cell_begin(c) > 1)
      std::sort(perm_.begin() + grid_.cell_begin(c), perm_.begin() + grid_.cell_end(c), by_id);
  p_.for_each_field([&](const char*, auto& a, FieldUse) {
    if (a.size() != perm_.size()) return;  // (a_p before the first evaluation)
    using T = typename std::decay_t<decltype(a)>::value_type;
    if constexpr (std::is_same_v<T, Vec3>)
      permute(a, perm_, tmp_v3_);
    else if constexpr (std::is_same_v<T, double>)
      permute(a, perm_, tmp_d_);
    else
      permute(a, perm_, tmp_u_);
  });
  for (int i = 0; i < nf; ++i)
    p_.order_cell[i] = static_cast<std::uint64_t>(grid_.cell_of(p_.x[i]));
  if (a_ext_.size() == perm_.size()) permute(a_ext_, perm_, tmp_v3_);
}

void FluidSystem::refresh_after_restart(double t) {
  const std::vector<Vec3> a = p_.a;
  const std::vector<double> drho = p_.drho;
  const auto d = step_diagnostics();
  const FluidTimings keep = timings_;
  compute(t);
  p_.a = a;
  p_.drho = drho;
  set_step_diagnostics(d);
  timings_ = keep;
}

std::size_t FluidSystem::memory_bytes() const {
  std::size_t b = 0;
  p_.for_each_field([&](const char*, const auto& a, FieldUse) { b += vector_bytes(a); });
  w_.for_each_field([&](const char*, const auto& a, FieldUse) { b += vector_bytes(a); });
  all_w_.for_each_field([&](const char*, const auto& a, FieldUse) { b += vector_bytes(a); });
  b += vector_bytes(wall_index_, wall_active_, near_wall_);
  b += vector_bytes(margin_, a_ext_, v_half_, rho_half_, wsum_, perm_, tmp_v3_, tmp_d_, tmp_u_,
                    aux_, wall_aux_, near_fluid_, near_walls_, near_scratch_);
  // The wall bands: a hash set node per cell (key, next pointer) and its bucket.
  for (const auto& band : wall_band_) b += band.size() * 24 + band.bucket_count() * 8;
  return b + grid_.memory_bytes() + wall_grid_.memory_bytes() + fluid_rows_.memory_bytes() +
         fluid_wall_rows_.memory_bytes() + wall_rows_.memory_bytes();
}

ExactSum FluidSystem::kinetic_energy_sum() const {
  ExactSum e;
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (owns(i)) e.add(0.5 * p_.mass[i] * p_.v[i].squaredNorm());
  return e;
}

double FluidSystem::kinetic_energy() const {
  return kinetic_energy_sum().value();
}

Vec3 FluidSystem::momentum() const {
  Vec3 m = Vec3::Zero();
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (owns(i)) m += p_.mass[i] * p_.v[i];
  return m;
}

double FluidSystem::max_speed() const {
  double v = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (owns(i)) v = std::max(v, p_.v[i].squaredNorm());
  return std::sqrt(v);
}

}  // namespace wetsep::sph
