// What a phase decomposed over ranks tells the run about itself (run.json, wetsep bench): its
// particles, its boxes and what its exchanges cost. The solids' parts (solver/solid_parts.hpp)
// and the fluid's (solver/fluid_parts.hpp) both answer it. Also the boxes' common geometry: which
// box holds a point, and whether a point lies within a halo of a box.
#pragma once

#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep::decomp {

// What the exchanges cost (since the start): messages sent, bytes sent, particles handed to
// another rank, hand-overs and ghost updates.
struct Traffic {
  long long messages = 0, bytes = 0, migrated = 0, handovers = 0, updates = 0;
  // Wall seconds in the hand-overs, in the ghosts' updates and in the steps' reductions (each
  // with the waits for the other ranks).
  double handover_s = 0.0, update_s = 0.0, reduce_s = 0.0;
};

class PartsInfo {
 public:
  virtual ~PartsInfo() = default;
  virtual int owned() const = 0;
  virtual int ghosts() const = 0;
  virtual const Traffic& traffic() const = 0;
  virtual const std::vector<Box>& boxes() const = 0;
  virtual int rebalances() const = 0;
  virtual double last_imbalance() const = 0;
};

// The part whose box holds x (clamped into the domain; the boxes tile it).
inline int box_holding(const std::vector<Box>& boxes, const Box& domain, const Vec3& x) {
  const Vec3 c = x.cwiseMax(domain.min).cwiseMin(domain.max);
  const int n = static_cast<int>(boxes.size());
  for (int u = 0; u < n; ++u) {
    const Box& b = boxes[u];
    if ((c.array() >= b.min.array()).all() && (c.array() <= b.max.array()).all()) return u;
  }
  return n - 1;  // (not reached)
}

// Whether x lies closer than `halo` to box b (inside it included).
inline bool within_box_halo(const Box& b, const Vec3& x, double halo) {
  const Vec3 d = (b.min - x).cwiseMax(x - b.max).cwiseMax(Vec3::Zero());
  return d.squaredNorm() < halo * halo;
}

}  // namespace wetsep::decomp
