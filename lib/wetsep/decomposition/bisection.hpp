// Spatial decomposition of a domain over ranks: recursive coordinate bisection on a grid of
// cells (the cell size the longest interaction range, so that a rank's halo is one layer of
// cells), weighted by each particle's cost. Each cut divides the weight of its box in the ratio
// of the ranks on either side (3 ranks: 1/3 and 2/3) and lies on a cell boundary, across the axis
// where that ratio is met best (the longest side of the particles' extent in the box unless
// another meets it better by 5 % of the weight).
#pragma once

#include <array>
#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep::decomp {

struct Bisection {
  std::vector<Box> boxes;    // per part: its subdomain (the domain's boxes tile it)
  std::vector<double> cost;  // per part: the sum of its particles' weights
  std::vector<int> part;     // per particle: the part whose box holds it
  // The slowest part's cost over the mean (1: perfect balance).
  double imbalance() const;
};

// `parts` boxes of `domain` for the particles at x with weights w (x outside the domain counts
// in the nearest border cell). cell > 0; parts >= 1. A box is at least one cell wide where the
// domain has enough cells; with more parts than cells along every axis some boxes are empty.
// Only the axes with `cut` set are cut (a periodic axis is left whole: every box spans the
// period, so the wrap stays inside a part).
Bisection bisect(const Box& domain, double cell, int parts, const std::vector<Vec3>& x,
                 const std::vector<double>& w, std::array<bool, 3> cut = {true, true, true});

// How many particles lie within `range` of a face of their part's box that another part's box
// shares (the ones a neighbour holds as ghosts, at most), per part.
std::vector<long long> halo_counts(const Bisection& b, const Box& domain,
                                   const std::vector<Vec3>& x, double range);

}  // namespace wetsep::decomp
