// The fluid of a run decomposed over processes (ranks). Each rank steps a FluidSystem of its own
// that holds the fluid particles it owns — those in its box of a recursive bisection of the
// domain — and, as ghosts, every particle within the halo width of its box; the wall particles
// are sampled from the walls at every rank. The ranks talk through decomp::Transport only.
//
// The result is that of one rank, bit for bit:
// - The particles are held in the order of the particles (order_cell, id), the same for a
//   rank's part as for the whole (FluidSystem::sort_by_cell() sorts by cell, then id), so the
//   pair sums of a particle run over its neighbours in the whole's order.
// - The pair loop evaluates the owned particles only. A step of one needs the state, at the
//   start of the step, of the fluid within two kernel supports of it (the wall particles within
//   one support take their pressure from the fluid within one support of them): after each step
//   the owners send the ghosts' state (position, velocity, acceleration, density and its rate),
//   so every particle a rank holds starts the next step as its owner does.
// - The halo is two supports and twice the drift allowed between hand-overs (kDrift supports):
//   the run hands the particles over (and renumbers them, at every rank and in the run as one
//   process alike) before a step would take the bound of the drift since the last one past it,
//   and every 50 steps.
// - The adaptive step is the whole's: the largest acceleration, speed and sound speed of the
//   owned particles, reduced over the ranks, with whether a rank was asked to stop.
// - A particle that leaves the domain leaves at every rank that holds it in the same step (its
//   drift is the same everywhere); it is counted by its owner.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/decomposition/parts_info.hpp"
#include "wetsep/decomposition/rebalance.hpp"
#include "wetsep/decomposition/transport.hpp"

namespace wetsep::sph {
class FluidSystem;
}  // namespace wetsep::sph

namespace wetsep {

class FluidParts : public decomp::PartsInfo {
 public:
  // The drift allowed between hand-overs, in kernel supports.
  static constexpr double kDrift = 0.5;
  FluidParts(decomp::Transport& transport, const Box& domain, std::array<bool, 3> periodic);

  // Where every rank holds the same particles (the fill, or a checkpoint read whole): the boxes
  // by bisection (or `boxes`, those of the solids' too in a coupled run), and each rank keeps
  // its own and its ghosts, in their order.
  void start(sph::FluidSystem& f, const std::vector<Box>* boxes = nullptr);
  // A fluid coupled to solids (before start()): the halo at least `halo` wide (the coupling's
  // reach), and the ghosts' update carries the pressure acceleration too (the solids' pressure-
  // gradient force near a border takes it from the ghosts).
  void set_coupled(double halo);
  // The solids that share the boxes (a coupled run): a rebalancing counts and weighs their load
  // with the fluid's and hands the new boxes to them.
  struct Partner {
    std::function<double()> owned;  // this rank's owned solids
    // Their positions and measured costs per particle, appended.
    std::function<void(std::vector<Vec3>& x, std::vector<double>& w)> load;
    std::function<void(const std::vector<Box>& boxes)> adopt;  // the new boxes
  };
  void set_partner(Partner p) { partner_ = std::move(p); }
  // The fluid fraction of the ghosts from their owners (after every rank updated its own).
  void exchange_fraction(sph::FluidSystem& f);
  // A value per fluid particle held (the coupling's reaction on them, which the ghosts' drift
  // takes): the ghosts' from their owners.
  void exchange_values(std::vector<Vec3>& v);
  // A flag of this rank carried by the next step's reduction (exchange()); step_flag(): whether
  // any rank raised it there.
  void raise_step_flag() { flag_here_ = true; }
  bool step_flag() const { return flag_whole_; }
  // The particles to the ranks whose boxes hold them, the ghosts anew, every rank's renumbered
  // by cell (FluidSystem::sort_by_cell()); the boxes anew first where the load calls for it.
  void hand_over(sph::FluidSystem& f);
  // After the evaluation at the start (every rank evaluated its own): the ghosts' state from
  // their owners and the adaptive step's diagnostics of the whole.
  bool exchange(sph::FluidSystem& f, bool stop_here);
  // After each step: the particles the step removed out of the lists, then exchange(); returns
  // whether a rank was asked to stop.
  bool after_step(sph::FluidSystem& f, bool stop_here);

  // The stepping time of this rank (its own work, no waits), for the balance of the boxes: at
  // the first hand-over after kBalanceSteps steps, new boxes where the rule says so (by default
  // the busiest rank's time exceeds the mean by more than 10 % and its owned particles by 5 %).
  void add_busy(double seconds) { busy_ += seconds; }
  void set_balance_rule(const decomp::BalanceRule& r) { rule_ = r; }
  static constexpr long long kBalanceSteps = 1000;

  int owned() const override { return owned_; }
  int ghosts() const override { return held_ - owned_; }
  const decomp::Traffic& traffic() const override { return traffic_; }
  const std::vector<Box>& boxes() const override { return boxes_; }
  int rebalances() const override { return rebalances_; }
  double last_imbalance() const override { return last_imbalance_; }
  double halo_width() const { return halo_; }
  // The rank whose box holds x.
  int owner_by_position(const Vec3& x) const;

 private:
  void make_lists(sph::FluidSystem& f);
  void balance(sph::FluidSystem& f);
  void count(const std::vector<std::vector<char>>& out);
  decomp::Transport& t_;
  int me_ = 0, parts_ = 1;
  Box domain_;
  std::array<bool, 3> cut_{true, true, true};
  std::vector<Box> boxes_;
  double halo_ = 0.0, cell_ = 0.0, coupled_halo_ = 0.0;
  bool coupled_ = false, flag_here_ = false, flag_whole_ = false;
  int owned_ = 0, held_ = 0;
  std::vector<std::vector<int>> send_, recv_;              // per rank: particles (ascending)
  std::vector<std::vector<char>> update_out_, update_in_;  // the ghosts' records, per rank
  std::vector<int> new_index_;
  double busy_ = 0.0, last_imbalance_ = 1.0;
  decomp::BalanceRule rule_;
  Partner partner_;
  long long steps_since_check_ = 0;
  int rebalances_ = 0;
  // The fluid's phase times at the last look: neighbours, boundary, forces, integration.
  std::array<double, 4> timings_at_check_{};
  decomp::Traffic traffic_;
};

}  // namespace wetsep
