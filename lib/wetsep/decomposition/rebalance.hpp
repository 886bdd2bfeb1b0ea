// The boxes of a decomposed run made anew from what the ranks own: each rank bins its owned
// particles' weights into the cells of the bisection, the cells are gathered from every rank in
// rank order (a cell's centre stands for its particles), and every rank bisects the same list,
// so every rank gets the same boxes.
#pragma once

#include <array>
#include <vector>

#include "wetsep/decomposition/bisection.hpp"
#include "wetsep/decomposition/transport.hpp"

namespace wetsep::decomp {

// Collective. x, w: this rank's owned particles and their weights.
Bisection bisect_gathered(Transport& t, const Box& domain, double cell, const std::vector<Vec3>& x,
                          const std::vector<double>& w,
                          std::array<bool, 3> cut = {true, true, true});

// The load check of a rebalancing, collective: every rank's busy time and owned count, summed
// and their largest. `time` and `count`: the busiest rank's over the mean (1 without load).
struct Load {
  double time = 1.0, count = 1.0;
};
Load measure_load(Transport& t, double busy, double owned);

// When the boxes are made anew: the busiest rank's time over the mean above `time_above` (the
// case's run.rebalance_above) and its owned particles over the mean above `count_above` (a rank
// slower for another reason, a busy core, would only push its particles back and forth). A
// time_above of 1 leaves the counts alone to decide: the boxes follow the particles at every
// look where they are out of balance, whatever the clocks measured.
struct BalanceRule {
  double time_above = 1.1, count_above = 1.05;
  bool due(const Load& l) const {
    return (time_above <= 1.0 || l.time > time_above) && l.count > count_above;
  }
};

}  // namespace wetsep::decomp
