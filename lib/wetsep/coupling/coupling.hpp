// Two-way SPH-DEM coupling by volume averaging (the paper's eqs. 3, 4, 7 and 8; docs/models.md).
//
//   fluid fraction at fluid particle a:  eps_a = 1 - sum_i V_i W(r_a - r_i, h_c)         (eq. 4)
//   at solid particle i, from the fluid particles a (V_a = m_a / rho_bar_a), Shepard-normalised:
//     u_i = sum_a V_a u_a W_ia / S_i,  eps_i = sum_a V_a eps_a W_ia / S_i,  S_i = sum_a V_a W_ia
//   interaction force  F_i = F_drag + F_gradp                                             (eq. 7)
//     F_drag from the drag-law registry (Di Felice by default, eq. 8)
//     F_gradp = -V_i grad p: the fluid particles give up G_i = (V_i/S_i) sum_a V_a W_ia
//       rho_bar_a a_p,a (a_p their SPH pressure acceleration, walls included), the sphere gets
//       (rho0/rho_i) G_i (rho_i the interpolated true density: the weak compressibility of the
//       SPH water does not make a sphere of density rho0 rise); the difference is taken from the
//       fluid as a whole, by mass.
//     Both fade at the free surface, by the case's coupling.free_surface:
//     `completeness` (the default): with the completeness C_i of the water around the particle
//       over the averaging support (fluid plus wet wall particles: C = 1 under water, 1/2 at a
//       free surface, 0 in air): factor min(1, C_i / 0.95), so a particle rising through the
//       free surface loses its buoyancy smoothly and floats (too deep: where C = 0.95 rho_p/rho_f).
//     `submerged`: they act on the submerged part of the sphere, factor phi_i, the share of its
//       volume below the free surface (Archimedes: a float balances where phi = rho_p / rho_f),
//       and only that part displaces water: V_i in eq. 4 is phi_i V_i.
//   submerged share phi_i: the free surface at the sphere is where the water's own kernel sum
//     C(x) = sum_a V_a W(x - x_a, h) + sum_w V_w wet_w W(x - x_w, h) (the fluid's smoothing
//     length h, wet wall particles included) falls through 1/2 along up (-gravity); C is taken
//     at 5 heights from the sphere's bottom to its top, the first crossing from below
//     interpolated linearly, phi the volume of the cap below it. phi = 0 when C < 1/2 at the
//     bottom, 1 when C >= 1/2 at the top: spheres in the air leave the water as it is.
//   back-reaction on fluid particle a: of the drag by eq. 3, f_a = -sum_i V_a W_ai / S_i F_i;
//     of the pressure-gradient force the very terms G_i is made of. The fluid loses exactly what
//     the solids gain, to round-off.
// Optionally, along periodic axes a uniform mean pressure gradient G carries the weight of the
// mixture (an unbounded suspension): each fluid particle feels -G V_a, each solid -G V_i (part of
// its interaction force, so its reaction returns to the fluid), with G = M_total g / sum_a V_a,
// and the system as a whole does not accelerate.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "wetsep/core/exact_sum.hpp"
#include "wetsep/core/registry.hpp"
#include "wetsep/core/threads.hpp"
#include "wetsep/core/types.hpp"
#include "wetsep/models/drag.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/neighbors/cell_grid.hpp"
#include "wetsep/neighbors/pair_driver.hpp"

namespace wetsep {
struct SolidParticles;
}
namespace wetsep::sph {
struct FluidParticles;
struct WallParticles;
}  // namespace wetsep::sph

namespace wetsep::coupling {

struct CouplingParams {
  double h_c = 0.0;                    // averaging (smoothing) length of eqs. 3-4, m
  std::string kernel = "wendland_c2";  // from the SPH kernel registry
  std::string drag = "di_felice";      // from the drag-law registry
  double min_fluid_fraction = 0.35;    // eps is clamped here (counted)
  bool drag_force = true, pressure_gradient_force = true, back_reaction = true;
  // The drag sees the fluid as it would be without the sphere: the sphere's own share of the
  // averaged fluid fraction and of the fluid's volume flux taken out (docs/models.md).
  bool undisturbed = false;
  double rho_f = 1000.0, mu = 1e-3;  // fluid reference density and dynamic viscosity
  double wall_volume = 0.0;          // volume of one wall particle (dx^3)
  // coupling.free_surface = "submerged": the fluid's smoothing length, which finds the free
  // surface at each sphere (phi; without gravity every sphere counts whole). 0: `completeness`.
  double surface_h = 0.0;
  bool mean_pressure_gradient = false;
  std::array<bool, 3> periodic{false, false, false};
  Vec3 gravity = Vec3::Zero();
};

// Per solid particle, from the last compute_forces().
struct SolidCouplingState {
  std::vector<Vec3> force;           // interaction force F_int, N
  std::vector<Vec3> drag;            // drag part, N
  std::vector<Vec3> pressure_force;  // pressure-gradient part (with the mean gradient), N
  std::vector<Vec3> fluid_velocity;  // interpolated fluid velocity, m/s
  std::vector<double> eps;           // interpolated fluid fraction
  std::vector<double> reynolds;      // particle Reynolds number of the drag law
  std::vector<double> submerged;     // the forces' factor at the free surface (phi or C / 0.95)
};

// A run across ranks: which particles this rank owns (the sums over the whole count those only)
// and the sum over the ranks of ExactSum words (core/exact_sum.hpp), so that the whole's sums
// are the same bits on any number of ranks. Unset: a run as one process, every particle owned.
struct Ownership {
  const std::vector<char>* solids = nullptr;  // per solid held: 1 = owned
  int fluid_rank = -1;  // FluidParticles::owner of the owned fluid particles (-1: all)
  std::function<void(long long*, int)> sum;  // integers summed element by element over the ranks
};

// Between the solids' interaction and the fluid's reaction: the solids this rank holds but does
// not own get their owners' values (shepard: S_i; share: the pressure-gradient share; the state's
// drag and force), which the reaction on the owned fluid particles near them needs.
using CompleteGhostSolids = std::function<void(
    std::vector<double>& shepard, std::vector<double>& share, SolidCouplingState& state)>;

class Coupling {
 public:
  Coupling(const CouplingParams& params, const Box& domain);

  // eps at every fluid particle from the solid positions (and `submerged`: their shares; eq. 4),
  // clamped at the minimum, in the fluid particles' order (fluid_fraction()). `walls`: the wall
  // particles the fluid's sums take (the free surface at a sphere by a wall). Across ranks
  // (set_ownership()) at the owned ones only: the others hold 1 until their owners' values
  // replace it; the submerged shares of every solid held (the fluid's halo holds the water
  // around each).
  void update_fluid_fraction(const SolidParticles& solids, const sph::FluidParticles& fluid,
                             const sph::WallParticles& walls);
  void update_fluid_fraction(const SolidParticles& solids, const sph::FluidParticles& fluid);
  // The submerged share phi of each solid at the last update_fluid_fraction() (1 for
  // `completeness`).
  const std::vector<double>& submerged_shares() const { return submerged_; }
  const std::vector<double>& fluid_fraction() const { return fluid_eps_; }
  // The same, for the fluid to take by a swap (FluidSystem::swap_fluid_fraction); the next
  // update_fluid_fraction() overwrites whatever it holds then.
  std::vector<double>& fluid_fraction_to_hand_over() { return fluid_eps_; }

  // Interaction forces on the solids (state()) and their reaction as accelerations of the fluid
  // particles (fluid_acceleration(); the mean pressure gradient's share of the fluid is
  // included).
  // Across ranks (set_ownership()): the interaction of the owned solids, `complete` for the
  // others, the reaction on the owned fluid particles (the others' is zero until their owners'
  // values replace it).
  void compute_forces(const SolidParticles& solids, const sph::FluidParticles& fluid,
                      const sph::WallParticles& walls,
                      const CompleteGhostSolids& complete = nullptr);
  void set_ownership(Ownership o) { own_ = std::move(o); }
  const std::vector<Vec3>& fluid_acceleration() const { return fluid_accel_; }
  // The same, for the fluid to take by a swap (FluidSystem::swap_external_acceleration); the
  // next compute_forces() overwrites whatever it holds then.
  std::vector<Vec3>& fluid_acceleration_to_hand_over() { return fluid_accel_; }

  const CouplingParams& params() const { return params_; }
  double support_radius() const { return support_; }  // the averaging kernel's (2 h_c)
  const SolidCouplingState& state() const { return state_; }
  // Clamp events of the whole run and of the last update; across ranks this rank's share (of its
  // owned fluid particles), which the caller sums.
  long long clamped_total() const { return clamped_total_; }
  long long clamped_last() const { return clamped_last_; }
  void set_clamped_total(long long n) { clamped_total_ = n; }
  double min_fluid_fraction_seen() const { return min_eps_seen_; }  // before clamping
  Vec3 mean_pressure_gradient() const { return grad_mean_; }
  Vec3 total_solid_force() const { return total_solid_; }  // sum of F_int
  Vec3 total_fluid_force() const { return total_fluid_; }  // sum of m_a * reaction accel.
  double time() const { return time_spent_; }
  std::size_t memory_bytes() const;  // grids and per-solid state
  // The threads of its parallel loops (default: default_threads() when made). The results do
  // not depend on it.
  void set_threads(int n) { threads_ = threads_or_default(n); }
  int threads() const { return threads_; }

 private:
  // The sum over the whole of each term (fixed point, the same bits on any number of ranks).
  template <int N>
  std::array<double, N> sum_over_ranks(const std::array<ExactSum, N>& parts) const;
  // phi of every solid (all: every one held; else the owned ones, 0 for the others) into `out`.
  void submerged_shares(const SolidParticles& solids, const sph::FluidParticles& fluid,
                        const sph::WallParticles& walls, bool all, std::vector<double>& out);

  // f(PieceTag<K>{}) for the averaging kernel K (the pair loops' inlined form).
  template <class F>
  void with_kernel(F&& f) const {
    with_piece(sph::Kernels{}, kernel_, std::forward<F>(f));
  }

  int threads_ = default_threads();
  Ownership own_;
  CouplingParams params_;
  Box domain_;
  double (*w_)(double, double) = nullptr;
  int kernel_ = -1;  // in sph::Kernels
  double support_ = 0.0;
  const DragLawInfo* drag_ = nullptr;
  CellGrid solid_grid_, fluid_grid_, wall_grid_;
  // The rows of cells the searches visit, kept over steps (pairs::RowCache): the fluid
  // particles' among the solids (the fluid fraction and the reaction), the solids' among the
  // fluid and the wall particles.
  pairs::RowCache fluid_rows_, solid_rows_, solid_wall_rows_;
  // The free surface's search (cells of the fluid's support plus the largest radius).
  CellGrid surface_fluid_grid_, surface_wall_grid_;
  double surface_cell_ = 0.0;
  std::vector<double> submerged_;  // phi per solid, from update_fluid_fraction()
  std::vector<double> displaced_;  // per solid: the volume it displaces (phi V or V)
  // What the gathers at the solids read of a fluid particle: V_a = m_a / rho_bar_a, u_a, eps_a,
  // the true density rho_bar_a / eps_a, rho_bar_a and the pressure acceleration a_p,a.
  struct FluidAtSolids {
    double vol;
    Vec3 v;
    double eps, rho_true, rho;
    Vec3 a_p;
  };
  std::vector<FluidAtSolids> at_solids_;
  std::vector<double> wet_vol_;  // per wall particle: its volume times its wet weight
  // What the reaction on a fluid particle reads of a solid: S_i (1 without fluid), the drag and
  // mean-gradient force over it (0 without fluid) and the pressure-gradient share.
  struct ReactionOfSolid {
    double shepard;
    Vec3 force;
    double share;
  };
  std::vector<ReactionOfSolid> reaction_;
  // solid_grid_'s cells with a solid within reach of a search (CellGrid::occupied_within).
  std::vector<unsigned char> near_solids_, near_scratch_;
  std::vector<double> shepard_;  // S_i per solid
  std::vector<double> share_p_;  // V_i fade_i / S_i: the pressure-gradient share
  std::vector<Vec3> residual_;   // per solid: what the fluid gave up minus what the solid got
  SolidCouplingState state_;
  std::vector<Vec3> fluid_accel_;  // the reaction on each fluid particle
  std::vector<double> fluid_eps_;  // the fluid fraction at each fluid particle
  long long clamped_total_ = 0, clamped_last_ = 0;
  double min_eps_seen_ = 1.0;
  Vec3 grad_mean_ = Vec3::Zero(), total_solid_ = Vec3::Zero(), total_fluid_ = Vec3::Zero();
  double time_spent_ = 0.0;
};

}  // namespace wetsep::coupling
