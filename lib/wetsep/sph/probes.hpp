// Probes of the water: its height on a vertical line and its pressure at a point, sampled during a
// run (probes.csv; docs/output.md). Each is a kernel sum over the fluid particles with the fluid's
// own kernel and h, summed in fixed point (core/exact_sum.hpp): a run across ranks, each rank
// adding its own particles, gives the same bits as a run as one process.
//
// - height: the water's thickness on the line up from `position`: the fluid's share of what the
//   walls leave of the kernel, c = sum_f V_f W / (1 - sum_w V_w W) (at most 1), integrated
//   along the line from `position` to the domain's top, sampled every quarter spacing. V_f =
//   m_f / rho_f; V_w = dx^3 for every wall particle sampled (the walls' share of the kernel is
//   geometry, the same at every rank). On water at rest over a floor under the foot it is the
//   depth, beside a wall too; a film thinner than the kernel counts (a surface found where the
//   kernel is half full would miss it); a sheet over air counts its own thickness, as the wetted
//   wire of a wave gauge does.
// - pressure: the Shepard interpolation sum_f V_f p_f W / sum_f V_f W at `position`, where c is
//   at least 0.1; 0 (gauge: the air) where it is below. A sensor on a wall has its point on the
//   wall's face.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "wetsep/core/exact_sum.hpp"
#include "wetsep/core/types.hpp"
#include "wetsep/core/up.hpp"

namespace wetsep::sph {

class FluidSystem;

struct ProbePoint {
  enum class Kind { height, pressure } kind = Kind::height;
  Vec3 position = Vec3::Zero();  // height: the foot of the line; pressure: the point
  double top = 0.0;              // height: the line's length up to the domain's top (m)
};

// The points each probe samples, and the fluid's sums there.
class Probes {
 public:
  // `up` the direction of the height lines; `periodic` axes with their period in `period`
  // (distances are taken to the nearest image along them). `walls_fixed`: no wall moves, so the
  // walls' share of the kernel at each point is computed once, at the first row.
  Probes(std::vector<ProbePoint> probes, const UpAxis& up, std::array<bool, 3> periodic,
         const Vec3& period, bool walls_fixed);

  // The sums of this process's owned fluid particles for every probe, as words to be added
  // element by element over the ranks (ExactSum::to_words), then values() of the total.
  std::vector<long long> fluid_words(const FluidSystem& fluid) const;
  // The probes' readings (m for heights, Pa for pressures) from the fluid's summed words; the
  // walls' share is taken from `fluid`'s wall sample (the same at every rank).
  std::vector<double> values(const FluidSystem& fluid, const std::vector<long long>& words) const;

  std::size_t size() const { return probes_.size(); }
  const ProbePoint& probe(std::size_t k) const { return probes_[k]; }

  static constexpr double kWet = 0.1;          // c below which a pressure probe reads the air
  static constexpr double kSampleStep = 0.25;  // a height line's sample spacing, in spacings

 private:
  Vec3 offset(const Vec3& a, const Vec3& b) const;  // a - b, nearest image
  int points(std::size_t k, double dx) const;       // probe k's sample points
  // f(a, j, r) for each of `x` within r_max of probe k's point j (at distance r).
  template <class F>
  void for_each_near(std::size_t k, double dx, double r_max, const std::vector<Vec3>& x,
                     F&& f) const;

  // The walls' share of the kernel at each probe's points (made once while the walls are fixed,
  // at every row where they move).
  const std::vector<std::vector<double>>& wall_share(const FluidSystem& fluid) const;

  std::vector<ProbePoint> probes_;
  bool walls_fixed_;
  mutable std::vector<std::vector<double>> wall_share_;  // (empty before the first row)
  UpAxis up_;
  std::array<bool, 3> periodic_;
  Vec3 period_;
};

}  // namespace wetsep::sph
