// The solids of a run decomposed over processes (ranks). Each rank steps a SolidSystem of its
// own that holds the particles it owns — those in its box of a recursive bisection of the
// domain — and, as ghosts, every particle within the halo width of its box. The ranks talk
// through decomp::Transport only (MPI in a run across processes); the DEM does not know of them.
//
// The result is that of one rank, bit for bit:
// - The particles are held in the order of the particles (SolidParticles::order_cell, id), the
//   same for a rank's part as for the whole, so a rank's lists and sums run in the whole's order.
// - A step's drift has, at every rank, the bounds of the whole (a reduction of each rank's
//   prediction, SolidSystem::predict_drift()), so the lists are remade at the same steps.
// - A pair of an owned particle and a ghost is evaluated at both ranks alike. After each step the
//   owners send their particles' state (position, velocity, spin, force, torque) to the ranks that
//   hold them as ghosts, which then start the next step as the owner does.
// - At every neighbour build the particles move to the rank whose box holds them, with their
//   wall caches and the history of their pairs, and the halos are made anew. A build follows a
//   displacement of half the interaction range at the latest (SolidSystem::kMigrationMove), so a
//   halo of twice the interaction range holds every particle a rank's owned ones can meet until
//   the next build.
// - A particle removed by its owner (a removal zone, out of the domain) is removed at every rank
//   in the same step.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/decomposition/parts_info.hpp"
#include "wetsep/decomposition/rebalance.hpp"
#include "wetsep/decomposition/transport.hpp"
#include "wetsep/dem/solid_system.hpp"

namespace wetsep {

class SolidParts : public decomp::PartsInfo {
 public:
  // Periodic axes are not cut: every box spans them, so the wrap stays inside a rank.
  SolidParts(decomp::Transport& transport, const Box& domain,
             std::array<bool, 3> periodic = {false, false, false});

  // At the start of a run, where every rank holds the same particles (the insertion is the same
  // everywhere): the boxes by bisection of the particles, and each rank keeps its own and its
  // ghosts. Also after a restart, from the particles read (every rank the same). `boxes`: given
  // (a coupled run: the fluid's parts share them).
  void start(SolidSystem& s, const std::vector<Box>* boxes = nullptr);
  // Solids coupled to a fluid (before start()): the halo at least `halo` wide (the coupling's
  // reach from the owned fluid), and the boxes are the fluid's (adopt_boxes()), not made anew
  // here.
  void set_coupled(double halo);
  // New boxes (the fluid's parts made them): the particles handed over to them now.
  void adopt_boxes(SolidSystem& s, const std::vector<Box>& boxes);
  // The halo a step needs for the DEM alone, and how far an owned particle may be outside its
  // rank's box (the drift between two hand-overs), for an interaction range `range`.
  static double dem_halo(double range) {
    return (1.0 + 2.0 * SolidSystem::kMigrationMove + 0.25) * range;
  }
  static double owned_reach(double range) { return (SolidSystem::kMigrationMove + 0.25) * range; }
  // The next step's bounds are made anew (its length or the forces changed since the last step).
  void forget_next() { have_next_ = false; }
  // The coupling's values of the ghosts from their owners (coupling::CompleteGhostSolids).
  void complete_coupling(std::vector<double>& shepard, std::vector<double>& share,
                         std::vector<Vec3>& force, std::vector<Vec3>& drag,
                         std::vector<Vec3>& pressure_force);
  // The particles appended at every rank alike from index `first` on (an insertion, the same at
  // every rank): each rank keeps those it owns and those its halo holds, as ghosts of their
  // owners, in the order they came. Without a message.
  void adopt_appended(SolidSystem& s, int first);
  // Outside the steps (a coupled run, after the fluid's step): the owned particles flagged in
  // `remove` leave the run at every rank that holds them. Collective; call it where any rank
  // removes one.
  void remove_owned(SolidSystem& s, const std::vector<char>& remove);
  // Before each step of length dt: the whole's bounds of the drift, and a hand-over of the
  // particles where that step makes the lists anew.
  void before_step(SolidSystem& s, double dt);
  // After each step: `remove` flags the owned particles that leave the run (ghosts' flags are
  // ignored); the ghosts get their owners' state and the removed ones go at every rank. Then
  // the bounds of the next step's drift (of length dt) over the ranks, in one reduction with
  // whether a rank removed a particle and whether a rank was asked to stop (stop_here): the
  // result, the same at every rank.
  struct StepEnd {
    bool removed = false, stop = false;
  };
  StepEnd after_step(SolidSystem& s, const std::vector<char>& remove, bool stop_here, double dt);
  // Renumbering by cell, in the whole's order (the cloud's axes by a reduction).
  void sort_by_cell(SolidSystem& s);

  // The time this rank spent stepping (its own work, no waits), for the balance of the boxes.
  void add_busy(double seconds) { busy_ += seconds; }
  // The boxes are made anew at a hand-over when the rule says so (decomp::BalanceRule; by default
  // the busiest rank's stepping time since the last check exceeds the mean by more than 10 % and
  // its owned particles by 5 %), checked at the first hand-over after every kBalanceSteps steps:
  // by bisection of the particles (the counts of the cells gathered from the ranks).
  void set_balance_rule(const decomp::BalanceRule& r) { rule_ = r; }
  static constexpr long long kBalanceSteps = 1000;
  int rebalances() const override { return rebalances_; }
  double last_imbalance() const override { return last_imbalance_; }

  // Per particle held: whether this rank owns it.
  bool owns(int i) const { return owner_[i] == me_; }
  int owned() const override;
  int ghosts() const override { return static_cast<int>(owner_.size()) - owned(); }
  const std::vector<Box>& boxes() const override { return boxes_; }
  double halo_width() const { return halo_; }

  // What the exchanges cost (a hand-over per neighbour build).
  using Traffic = decomp::Traffic;
  const Traffic& traffic() const override { return traffic_; }

 private:
  int owner_by_position(const Vec3& x) const;
  bool within_halo(const Vec3& x, int part) const;
  void hand_over(SolidSystem& s);   // the particles to their owners, the halos anew
  void make_lists(SolidSystem& s);  // the ghost lists from the owners (a message each way)
  void drop(SolidSystem& s, const std::vector<char>& flag);  // removed particles, and the lists
  void count(const std::vector<std::vector<char>>& out);
  // The whole's bounds of the next drift and whether it remakes the lists, with two flags of the
  // ranks (their largest): from the last after_step(), or made by before_step().
  double reduce_next(SolidSystem& s, double dt, double flag_a = 0.0, double flag_b = 0.0);
  void balance(SolidSystem& s);  // at a hand-over: the check, and new boxes where it fails
  double busy_ = 0.0, last_imbalance_ = 1.0;
  decomp::BalanceRule rule_;
  long long steps_since_check_ = 0;
  int rebalances_ = 0;
  double cell_ = 0.0;  // of the bisection
  double coupled_halo_ = 0.0;
  std::array<bool, 3> cut_{true, true, true};
  verlet::DriftBounds next_{};
  bool have_next_ = false, next_due_ = false;
  bool unbuilt_ = false;  // handed over, and no step since (its lists are not built)
  double next_flags_[2] = {0.0, 0.0};

  decomp::Transport& t_;
  int me_ = 0, parts_ = 1;
  Box domain_;
  std::vector<Box> boxes_;
  double halo_ = 0.0;
  std::vector<int> owner_;                                 // per particle held
  std::vector<std::vector<int>> send_, recv_;              // per rank: particles held (ascending)
  std::vector<std::vector<char>> update_out_, update_in_;  // the ghosts' records, per rank
  std::vector<char> flag_;                                 // per particle held: removed
  Traffic traffic_;
};

}  // namespace wetsep
