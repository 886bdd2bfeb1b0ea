// The solids' time integration: velocity Verlet for translation and rotation (second order),
// split as the force pass runs it — the first half kick with the drift, then, after the forces,
// the second half kick — with what each part finds of the particles on the way: the bounds of a
// drift's displacements (for whether the neighbour lists still hold) and a step's summary (too
// fast or not finite, and the bounding box, for whether a run of steps stops). Each works on a
// range [b, e) of particles, a thread's or a shard's.
#pragma once

#include <algorithm>
#include <functional>
#include <vector>

#include "wetsep/core/exact_sum.hpp"
#include "wetsep/core/types.hpp"
#include "wetsep/dem/particles.hpp"

namespace wetsep::verlet {

// The displacements of a drift: the largest since the neighbour build (squared), the largest
// since the near list's positions (squared), and their bounding box. One per thread, a cache
// line each.
struct alignas(64) DriftBounds {
  double max_d2, max_n2, lo[3], hi[3];
  // The bounds of the drifts of parts[0, n) together (n >= 1).
  static DriftBounds combined(const DriftBounds* parts, int n) {
    DriftBounds all = parts[0];
    for (int t = 1; t < n; ++t) {
      const DriftBounds& p = parts[t];
      all.max_d2 = std::max(all.max_d2, p.max_d2);
      all.max_n2 = std::max(all.max_n2, p.max_n2);
      for (int c = 0; c < 3; ++c) {
        all.lo[c] = std::min(all.lo[c], p.lo[c]);
        all.hi[c] = std::max(all.hi[c], p.hi[c]);
      }
    }
    return all;
  }
};

// A thread's part of a step's summary: particles too fast or not finite, and the bounding box of
// the positions (a cache line each).
struct alignas(64) StepPart {
  int n_bad;
  double lo[3], hi[3];
};

// The first half kick (of length h, by force + f_ext and torque) and the drift (dt) of particles
// [b, e), with the bounds of their displacements from x_at_build and x_near. Store = false: the
// bounds alone, the particles left as they are.
template <bool Store>
void drift(SolidParticles& p, const Vec3* x_at_build, const Vec3* x_near, int b, int e, double h,
           double dt, DriftBounds& out);
// The second half kick (of length `kick`) of particles [b, e), with their summary (lim2: the
// speed limit squared). Speeds: also the largest squared speed after the kick and squared
// acceleration, into speeds[0] and [1].
template <bool Speeds>
void kick(SolidParticles& p, int b, int e, double kick, double lim2, StepPart& out, double* speeds);
// Bounds at least as wide as those the next drift will find, from this drift's (d) and the
// speeds a kick<true> found: what a shard predicts before it has drifted.
DriftBounds next_drift_bounds(const DriftBounds& d, double dt, double kick, const double* speeds);
// The bounds of a drift widened as next_drift_bounds() widens (for the first of a run).
void widen_first_bounds(DriftBounds& f);
// A rigid class's momentum and mass summed over parts of the particles (the ranks of a run): the
// particles this part counts (owner[i] == me; without `owner`, all) and the sum of the parts'
// integers, element by element (without `sum`, this part is the whole).
struct RigidSums {
  const std::vector<int>* owner = nullptr;
  int me = 0;
  std::function<void(long long*, int)> sum;
};
// Rigid classes (rigid[class] = 1): every particle of such a class gets the class's
// mass-weighted mean velocity (and no spin where zero_spin). The sums are exact (ExactSum), so
// the velocity does not depend on the particles' order or on how they are split into parts.
// (scratch: the sums' storage, kept by the caller from step to step.)
struct RigidScratch {
  std::vector<ExactSum> sums;
  std::vector<long long> words;
  std::vector<Vec3> v;
};
void project_rigid(SolidParticles& p, const std::vector<char>& rigid, bool zero_spin,
                   RigidScratch& scratch, const RigidSums& parts = {});

}  // namespace wetsep::verlet
