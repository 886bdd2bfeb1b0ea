// The fluid: weakly compressible SPH particles (structure of arrays), the wall particles that
// give them their boundary, and the driver that owns the pair loops, the time integration and
// OpenMP (the pair terms themselves are the pure functions of physics.hpp and kernels.hpp).
//
// Equations (the paper's eq. 2, written for the superficial density rho_bar = eps rho):
//   d rho_bar_a/dt = sum_b m_b u_ab . grad_a W_ab   (+ optional delta-SPH, on rho = rho_bar/eps)
//   d u_a/dt = -sum_b m_b (p_a/rho_bar_a^2 + p_b/rho_bar_b^2) grad_a W_ab + g
//              + sum_b m_b nu (rho_bar_a + rho_bar_b)/(rho_bar_a rho_bar_b)
//                      (r_ab . grad_a W_ab)/(r_ab^2 + 0.01 h^2) u_ab   (+ optional Monaghan AV)
//   p_a = Tait(rho_bar_a / eps_a)
// Walls: particles sampled behind the wall meshes; their pressure and velocity follow the
// generalised wall boundary condition of Adami, Hu & Adams (2012), no-slip: at each wall particle
// w, p_w = (sum_f p_f W_wf + (g - a_w) . sum_f rho_f r_wf W_wf) / sum_f W_wf and the velocity seen
// by the viscous term is 2 v_wall - sum_f u_f W_wf / sum_f W_wf. Wall particles above the free
// surface (negative extrapolated pressure; the weight falls to 0 at -0.1 rho0 |g| h) border the
// air and leave the fluid's sums.
// Time integration: kick-drift-kick velocity Verlet, second order, one force evaluation per step:
//   u^{n+1/2} = u^n + dt/2 a^n, rho^{n+1/2} = rho^n + dt/2 D^n, x^{n+1} = x^n + dt u^{n+1/2},
//   a^{n+1}, D^{n+1} evaluated at x^{n+1} with u, rho predicted to n+1 by the old derivatives,
//   u^{n+1} = u^{n+1/2} + dt/2 a^{n+1}, rho^{n+1} = rho^{n+1/2} + dt/2 D^{n+1}.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_set>
#include <vector>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/exact_sum.hpp"
#include "wetsep/core/fields.hpp"
#include "wetsep/core/threads.hpp"
#include "wetsep/core/types.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/geometry/wall_sampling.hpp"
#include "wetsep/neighbors/cell_grid.hpp"
#include "wetsep/neighbors/pair_driver.hpp"
#include "wetsep/sph/physics.hpp"
#include "wetsep/sph/terms.hpp"
#include "wetsep/sph/time_step.hpp"

namespace wetsep {
class SignedDistance;
}  // namespace wetsep

namespace wetsep::sph {

struct FluidParams {
  double dx = 0.0;                     // lattice spacing
  double h = 0.0;                      // smoothing length
  double viscosity = 1e-3;             // dynamic, Pa s
  std::string kernel = "wendland_c2";  // from the kernel registry
  Tait eos;                            // rho0, c0, gamma
  double time_step_factor = 1.0;
  std::string diffusion = "none";  // density diffusion, from its registry (Diffusions)
  double delta = 0.1;
  double alpha = 0.0;  // Monaghan artificial viscosity
  // The artificial viscosity against wall particles: on the no-slip ghost velocity (as the
  // Morris term), on the wall's own velocity (free slip for this term), or none.
  enum class WallViscosity {
    no_slip,
    free_slip,
    none
  } wall_artificial_viscosity = WallViscosity::no_slip;
  // Pressure term. `density`: the paper's -sum_b m_b (p_a/rho_a^2 + p_b/rho_b^2) grad W.
  // `volume`: -(1/rho_a) sum_b V_b (p_a + p_b) grad W with V_b = m_b/rho_b, also symmetric and
  // momentum-conserving, and exact for a linear pressure on a lattice however the superficial
  // density varies: the choice with solids, whose fluid fraction varies across one kernel.
  enum class PressureForm { density, volume } pressure_form = PressureForm::density;
};

struct FluidParticles : ParticleFields<FluidParticles> {
  std::vector<Vec3> x, v, a;
  std::vector<Vec3> a_p;     // the pressure part of a (fluid and wall neighbours), for the coupling
  std::vector<double> rho;   // superficial density rho_bar = eps rho
  std::vector<double> drho;  // d rho_bar / dt
  std::vector<double> p;     // pressure
  std::vector<double> mass;
  std::vector<double> eps;  // fluid fraction (1 without solids)
  std::vector<std::uint64_t> id;
  // The particle's place in the order of the particles: they are kept sorted by (order_cell,
  // id), where order_cell is the cell of the last renumbering (FluidSystem::sort_by_cell()). A
  // rank of a run across ranks holds its part in the same order, and a checkpoint written in
  // pieces is put back in it.
  std::vector<std::uint64_t> order_cell;
  // In a run across ranks: the rank that owns the particle (empty in a run as one process).
  std::vector<std::uint64_t> owner;
  std::size_t size() const { return x.size(); }

  // Every per-particle array, once (core/fields.hpp); p is not stored (it follows from rho).
  template <class P, class F>
  static void fields(P& q, F& f) {
    f("id", q.id, stored_field("id"));
    f("x", q.x, stored_field());  // (the frames' points)
    f("v", q.v, stored_field("velocity"));
    f("a", q.a, stored_field());
    f("rho", q.rho, stored_field());  // (superficial: the frames show rho / eps as density)
    f("drho", q.drho, stored_field());
    f("p", q.p, scratch_field("pressure"));
    f("mass", q.mass, stored_field());
    f("eps", q.eps, stored_field("fluid_fraction"));
    f("a_p", q.a_p, stored_field());
    f("order_cell", q.order_cell, stored_field());
    f("owner", q.owner, scratch_field());
  }
};

struct WallParticles : ParticleFields<WallParticles> {
  std::vector<Vec3> x_ref;    // in the wall's reference frame
  std::vector<Vec3> x;        // world
  std::vector<Vec3> v_wall;   // velocity of the wall there
  std::vector<Vec3> v_ghost;  // velocity the viscous term sees (no-slip)
  std::vector<double> p, rho;
  std::vector<double> wet;  // weight in the fluid's sums: 1 below the free surface, 0 above
  std::vector<int> wall;    // index into the walls
  // One-sided particles (behind a thin feature, sample_behind_thin_features): the face's normal
  // and the offset x - foot from the face, in the world frame; only fluid at r with
  // (r - foot) . side_n >= 0 sees the particle. side_n = 0 for the ordinary ones, seen by all.
  std::vector<Vec3> side_n, side_d;
  std::vector<Vec3> side_n_ref, side_foot_ref;  // the same in the wall's reference frame
  std::size_t one_sided = 0;                    // how many have side_n != 0
  std::size_t size() const { return x.size(); }
  // Whether wall particle w is hidden from a point at offset `from_wall` (point - particle,
  // periodic image included): behind the face of a one-sided particle. Never for the others.
  bool hidden(std::size_t w, const Vec3& from_wall) const {
    return (from_wall + side_d[w]).dot(side_n[w]) < 0.0;
  }
  // Every per-particle array, once (core/fields.hpp). None is stored (the wall particles are
  // sampled from the walls again); a frame holds the wall index, and on moving walls the
  // pressure and the wall's velocity (optional: a fixed wall is written once).
  template <class P, class F>
  static void fields(P& q, F& f) {
    f("x_ref", q.x_ref, scratch_field());
    f("x", q.x, scratch_field());  // (the frames' points)
    f("v_wall", q.v_wall, scratch_field("velocity", true));
    f("v_ghost", q.v_ghost, scratch_field());
    f("p", q.p, scratch_field("pressure", true));
    f("rho", q.rho, scratch_field());
    f("wet", q.wet, scratch_field());
    f("wall", q.wall, scratch_field("wall"));
    f("side_n", q.side_n, scratch_field());
    f("side_d", q.side_d, scratch_field());
    f("side_n_ref", q.side_n_ref, scratch_field());
    f("side_foot_ref", q.side_foot_ref, scratch_field());
  }
};

struct FluidTimings {
  // boundary: the equation of state with the pair terms' per-particle factors, and the wall
  // particles' extrapolation; eos: the first of the two alone.
  double neighbours = 0.0, boundary = 0.0, forces = 0.0, integrate = 0.0, eos = 0.0;
};

class FluidSystem {
 public:
  // `domain`: fluid particles leaving it are removed (counted); along `periodic` axes it is the
  // period instead.
  FluidSystem(const FluidParams& params, const Vec3& gravity, const Box& domain,
              std::array<bool, 3> periodic);
  ~FluidSystem();

  void add_particles(const std::vector<Vec3>& x, const std::vector<double>& rho,
                     const std::vector<double>& mass);
  // Wall particles of `wall` (reference-frame positions); the wall must outlive the system.
  void add_wall_particles(std::shared_ptr<const MeshWall> wall, const std::vector<Vec3>& x_ref);
  // The same with the one-sided particles behind the wall's thin features (added to the last
  // wall added).
  void add_one_sided_wall_particles(const std::vector<OneSidedSample>& samples);

  // Evaluate densities' and velocities' derivatives at the current state (time t).
  void compute(double t);
  // Place the walls at time t (compute(t) and step() do it; a restart sets the time read).
  void set_wall_time(double t);
  // One step of the integrator (derivatives must be current: compute() once before the first),
  // in its two halves: kick_drift() (the first half kick, the drift with the walls at t_new, the
  // particles that left removed) and compute_and_kick() (the derivatives at the new positions and
  // the second half kick). Between them the caller may change what the evaluation reads (the
  // coupling's fluid fraction at the new positions).
  void step(double dt, double t_new);
  void kick_drift(double dt, double t_new);
  void compute_and_kick(double dt, double t_new);
  // A constant extra acceleration per particle for the next step (the coupling's reaction),
  // applied in both half kicks; empty = none.
  // Taken by swapping with `a` (no copy of a particle array in the step): `a` gets the
  // accelerations of the step before, for its owner to overwrite.
  void swap_external_acceleration(std::vector<Vec3>& a) { a_ext_.swap(a); }
  // The fluid fraction eps of every particle, in the particles' order (the coupling's), taken by
  // a swap; wetsep::Error unless there is one per particle.
  void swap_fluid_fraction(std::vector<double>& eps);
  // Force of the wall particles on the fluid at the last evaluation, and its time integral over
  // all steps so far (as the integrator applied it): for momentum balances.
  Vec3 wall_force() const { return wall_force_; }
  Vec3 wall_impulse() const { return wall_impulse_; }
  Vec3 momentum() const;
  // The adaptive step from the current state, with the binding criterion.
  TimeStepLimits stable_time_step() const;

  const FluidParams& params() const { return params_; }
  double support_radius() const { return support_; }  // the kernel's, 2h for Wendland
  FluidParticles& particles() { return p_; }
  const FluidParticles& particles() const { return p_; }
  // Every wall particle sampled, as the last evaluation left it: the active ones (within reach
  // of the fluid) with their pressure, velocity and weight; the others where their walls are,
  // dry (pressure 0, weight 0 with gravity). Made up from the active ones when asked for.
  const WallParticles& wall_particles() const;
  // The active wall particles only (those a fluid particle can reach before they are chosen
  // anew), in the order of the sample: what the pair loops and the coupling see.
  const WallParticles& active_wall_particles() const { return w_; }
  // How often the active wall particles were chosen.
  long long wall_selections() const { return wall_selections_; }
  // The reach of the choice (cells of half a support around a wall particle's cell that hold
  // fluid: 2.5 supports), and the approach of fluid and walls after which it is made anew.
  static constexpr int kWallReach = 5;
  static constexpr double kWallReselect = 0.5;
  long long removed() const { return removed_; }
  // A particle whose position, velocity or density was not finite after a drift: removed with
  // the escaped ones (the grid cannot hold it) but recorded here for the stability monitor.
  struct NonFinite {
    std::string quantity;  // "position", "velocity" or "density"
    std::uint64_t id = 0;
    Vec3 x = Vec3::Zero(), v = Vec3::Zero();
    double rho = 0.0;
  };
  const std::optional<NonFinite>& first_non_finite() const { return non_finite_; }
  // Fluid particles put back on the water side of a wall surface they had crossed (a wall or a
  // lifter thinner than the wall particles' layers cannot hold them by pressure alone).
  long long pushed_back() const { return pushed_back_; }
  void set_pushed_back(long long n) { pushed_back_ = n; }
  void set_removed(long long n) { removed_ = n; }
  const FluidTimings& timings() const { return timings_; }
  // The evaluation of the derivatives pass by pass, at the current state (`wetsep bench
  // --passes`): in `reps` rounds of one evaluation of each pass, the seconds of each pass's
  // fastest evaluation: the neighbour build (the cell grids
  // of fluid and wall particles), the equation of state, the wall particles' extrapolation and
  // the pair loop by term (pair_loop[k]: terms::kLevels[k], the neighbour walk alone, then
  // continuity, pressure, Morris viscosity, artificial viscosity and density diffusion added one
  // after the other; the last is the step's own loop), with the partners within the support of
  // one evaluation. The state is left as it was (the derivatives as the step's loop makes them).
  struct PassProfile {
    int reps = 0;
    long long particles = 0, wall_particles = 0, fluid_pairs = 0, wall_pairs = 0;
    double neighbours = 0.0, eos = 0.0, walls = 0.0;
    std::array<double, 6> pair_loop{};
  };
  PassProfile profile_passes(int reps);
  // The partners within the support that the last evaluation's pair loop summed over: fluid
  // and wall particles (counted per evaluated particle).
  std::array<long long, 2> last_pairs() const { return last_pairs_; }
  // Bytes held by the fluid and wall particles, the grids and the integrator's scratch.
  std::size_t memory_bytes() const;
  // The threads of its parallel loops (default: default_threads() when made). The results do
  // not depend on it.
  void set_threads(int n) { threads_ = threads_or_default(n); }
  int threads() const { return threads_; }
  double kinetic_energy() const;
  ExactSum kinetic_energy_sum() const;  // (the same, to be summed over ranks)
  double max_speed() const;
  // Renumber fluid particles in cell order (memory locality of the pair loop), by id within a
  // cell: the order does not depend on the order before, so every rank of a run across ranks
  // holds its part in the whole's order.
  void sort_by_cell();

  // A run across ranks: this rank's number. Where particles().owner is set, the pair loop
  // evaluates the particles this rank owns only (the others, its ghosts, get their owners'
  // state after each step), and the counts, extremes and sums below are over the owned ones.
  void set_rank(int rank) { rank_ = rank; }
  bool owns(std::size_t i) const { return p_.owner.empty() || p_.owner[i] == rank_u(); }
  // The particles held become `q` (their derivatives and state as they are; the scratch of the
  // integrator, the walls' margins and the active wall particles are made anew).
  void replace_particles(FluidParticles&& q);
  // The indices (before the compaction) of the particles the last drift removed, ascending.
  const std::vector<int>& last_removed() const { return last_removed_; }
  // The state in pieces (a checkpoint of a run across ranks): the stored fields of the
  // particles with only[i] set (all for null), and the rest (wall weights, counters, the
  // adaptive step's diagnostics) apart; load_state() of pieces puts the particles of all of
  // them back in the order of the particles (order_cell, id).
  void save_particles(io::BinaryWriter& w, const std::vector<char>* only) const;
  void save_rest(io::BinaryWriter& w, const std::vector<double>& wet, long long removed,
                 long long pushed_back) const;
  void load_state(std::vector<io::BinaryReader>& pieces, io::BinaryReader& rest, double t);
  // What the adaptive step is computed from (max |a|, max |u|, max c), for exact restarts.
  std::array<double, 3> step_diagnostics() const { return {max_accel_, max_speed_, max_sound_}; }
  void set_step_diagnostics(const std::array<double, 3>& d) {
    max_accel_ = d[0], max_speed_ = d[1], max_sound_ = d[2];
  }
  // After the particle arrays were replaced (restart): pressures, wall particles and the grid
  // from the state, without touching the stored derivatives.
  void refresh_after_restart(double t);
  std::uint64_t next_id() const { return next_id_; }
  void set_next_id(std::uint64_t n) { next_id_ = n; }
  // The state a checkpoint holds: the particles' stored fields (FluidParticles::for_each_field),
  // the wall particles' weights, the counters and the adaptive step's diagnostics. load_state()
  // puts the walls at time t and evaluates pressures and wall particles from it (the stored
  // derivatives kept); it throws Error on arrays that disagree.
  void save_state(io::BinaryWriter& w) const;
  void load_state(io::BinaryReader& r, double t);

 private:
  int threads_ = default_threads();
  int rank_ = 0;
  std::uint64_t rank_u() const { return static_cast<std::uint64_t>(rank_); }
  std::vector<int> last_removed_;
  std::vector<int> active_;  // the particles the pair loop evaluates (the owned ones)
  void load_rest(io::BinaryReader& r, double t);
  // compute() for kernel K, in its three passes: the equation of state (and the per-particle
  // factors of the pair terms), the wall particles' pressure and velocity from the fluid around
  // them, and the pair loop of the fluid's accelerations and density rates.
  template <class K>
  void compute_impl();
  void equation_of_state();
  template <class K>
  void wall_particles_from_fluid();
  template <class K, unsigned kTerms = terms::kAll>
  void pair_forces();
  template <class K>
  void profile_impl(int reps, PassProfile& out);
  void (FluidSystem::*profile_kernel_)(int, PassProfile&) = nullptr;  // profile_impl<the kernel>
  std::array<long long, 2> last_pairs_{0, 0};
  // The wall particles of `w` placed where their walls are at the walls' time.
  void place_walls(WallParticles& w) const;
  void select_wall_particles();  // the active ones, from every one sampled
  void build_grid();
  void remove_escaped();

  FluidParams params_;
  Vec3 g_;
  Box domain_;
  std::array<bool, 3> periodic_;
  CellGrid grid_;       // fluid particles
  CellGrid wall_grid_;  // wall particles (rebuilt only when a wall moves)
  // The rows of cells the searches visit, kept over steps (pairs::RowCache): the fluid
  // particles' among the fluid and among the wall particles, the wall particles' among the fluid.
  pairs::RowCache fluid_rows_, fluid_wall_rows_, wall_rows_;
  bool wall_grid_built_ = false;
  FluidParticles p_;
  WallParticles w_;  // the active wall particles
  // Every wall particle sampled (brought up to date from w_ when asked for: all_dirty_), which
  // of them are active, and for each active one its index here.
  mutable WallParticles all_w_;
  mutable bool all_dirty_ = false;
  std::vector<char> wall_active_;
  std::vector<int> wall_index_;
  std::vector<unsigned char> near_wall_;
  bool wall_selected_ = false;
  double wall_drift_ = 0.0;  // the bound of the approach of fluid and walls since the choice
  long long wall_selections_ = 0;
  std::vector<std::shared_ptr<const MeshWall>> walls_;
  std::vector<WallPose> wall_pose_;  // the walls at wall_time_
  double wall_time_ = 0.0;
  // Per wall: its signed distance, and the cells (reference frame, size band_cell_) near its
  // surface, where a particle may have crossed it.
  std::vector<std::unique_ptr<SignedDistance>> wall_sd_;
  std::vector<std::unordered_set<std::uint64_t>> wall_band_;
  double band_cell_ = 0.0;
  long long pushed_back_ = 0;
  std::vector<float> margin_;  // per particle: known distance to every wall surface (m)
  void keep_out_of_walls(double dt);
  std::vector<Vec3> a_ext_;  // constant extra acceleration over the step (coupling)
  Vec3 wall_force_ = Vec3::Zero(), wall_impulse_ = Vec3::Zero();
  std::vector<Vec3> v_half_;  // integrator scratch
  std::vector<double> rho_half_;
  std::vector<double> wsum_;  // wall particles: Shepard sum of the kernel
  // Per-particle factors of the pair terms (compute_impl): the fluid's, and the wall particles'
  // (m wet-weighted, rho_true holding the wet-weighted volume).
  struct PairAux {
    double m, rho, inv_rho, pterm, rho_true;
  };
  std::vector<PairAux> aux_, wall_aux_;
  std::vector<unsigned char> near_fluid_, near_scratch_;  // grid_ cells with fluid within reach
  std::vector<unsigned char> near_walls_;  // wall_grid_ cells with wall particles within reach
  std::vector<int> perm_;
  std::vector<Vec3> tmp_v3_;
  std::vector<double> tmp_d_;
  std::vector<std::uint64_t> tmp_u_;
  double max_accel_ = 0.0, max_speed_ = 0.0, max_sound_ = 0.0;
  long long removed_ = 0;
  std::optional<NonFinite> non_finite_;
  std::uint64_t next_id_ = 0;
  void (FluidSystem::*compute_kernel_)() = nullptr;  // compute_impl<the kernel>
  int diffusion_ = -1;                               // in Diffusions
  double support_ = 0.0;                             // kernel support radius 2h
  FluidTimings timings_;
};

}  // namespace wetsep::sph
