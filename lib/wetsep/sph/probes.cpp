#include "wetsep/sph/probes.hpp"

#include <algorithm>
#include <cmath>

#include "wetsep/models/kernels.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep::sph {

namespace {
constexpr int kW = ExactSum::kWords;
}  // namespace

Probes::Probes(std::vector<ProbePoint> probes, const UpAxis& up, std::array<bool, 3> periodic,
               const Vec3& period, bool walls_fixed)
    : probes_(std::move(probes)),
      walls_fixed_(walls_fixed),
      up_(up),
      periodic_(periodic),
      period_(period) {}

Vec3 Probes::offset(const Vec3& a, const Vec3& b) const {
  Vec3 d = a - b;
  for (int k = 0; k < 3; ++k)
    if (periodic_[k]) d[k] -= period_[k] * std::round(d[k] / period_[k]);
  return d;
}

int Probes::points(std::size_t k, double dx) const {
  const ProbePoint& p = probes_[k];
  if (p.kind == ProbePoint::Kind::pressure) return 1;
  return static_cast<int>(std::ceil(p.top / (kSampleStep * dx))) + 1;
}

template <class F>
void Probes::for_each_near(std::size_t k, double dx, double r_max, const std::vector<Vec3>& x,
                           F&& f) const {
  const ProbePoint& p = probes_[k];
  const double step = kSampleStep * dx;
  const int count = points(k, dx);
  for (std::size_t a = 0; a < x.size(); ++a) {
    const Vec3 d = offset(x[a], p.position);
    const double along = p.kind == ProbePoint::Kind::height ? up_.along(d) : 0.0;
    const double across2 = std::max(0.0, d.squaredNorm() - along * along);
    if (across2 >= r_max * r_max) continue;
    const double reach = std::sqrt(r_max * r_max - across2);
    const int j0 = std::max(0, static_cast<int>(std::floor((along - reach) / step)));
    const int j1 = std::min(count - 1, static_cast<int>(std::ceil((along + reach) / step)));
    for (int j = j0; j <= j1; ++j) {
      const double r2 = (d - up_.direction() * (j * step)).squaredNorm();
      if (r2 < r_max * r_max) f(a, j, std::sqrt(r2));
    }
  }
}

std::vector<long long> Probes::fluid_words(const FluidSystem& fluid) const {
  const FluidParticles& f = fluid.particles();
  const double h = fluid.params().h, r_max = fluid.support_radius(), dx = fluid.params().dx;
  const auto w = kernel(fluid.params().kernel).w;
  // Per point: the fluid's kernel sum; a pressure probe also the pressure's.
  std::vector<ExactSum> sums;
  for (std::size_t k = 0; k < probes_.size(); ++k) {
    const std::size_t first = sums.size();
    const bool pressure = probes_[k].kind == ProbePoint::Kind::pressure;
    sums.resize(first + (pressure ? 2 : points(k, dx)));
    for_each_near(k, dx, r_max, f.x, [&](std::size_t a, int j, double r) {
      if (!fluid.owns(a)) return;
      const double vw = f.mass[a] / f.rho[a] * w(r, h);
      sums[first + j].add(vw);
      if (pressure) sums[first + 1].add(vw * f.p[a]);
    });
  }
  std::vector<long long> words(sums.size() * kW);
  for (std::size_t i = 0; i < sums.size(); ++i) sums[i].to_words(words.data() + i * kW);
  return words;
}

const std::vector<std::vector<double>>& Probes::wall_share(const FluidSystem& fluid) const {
  if (walls_fixed_ && !wall_share_.empty()) return wall_share_;
  // Every wall particle sampled, in the sample's order: the same at every rank (the full sample
  // is made up from the active ones, so it is asked for only when the walls may have moved).
  const WallParticles& wp = fluid.wall_particles();
  const double h = fluid.params().h, r_max = fluid.support_radius(), dx = fluid.params().dx;
  const auto w = kernel(fluid.params().kernel).w;
  const double vw = dx * dx * dx;
  wall_share_.resize(probes_.size());
  for (std::size_t k = 0; k < probes_.size(); ++k) {
    std::vector<double>& share = wall_share_[k];
    share.assign(points(k, dx), 0.0);
    for_each_near(k, dx, r_max, wp.x,
                  [&](std::size_t, int j, double r) { share[j] += vw * w(r, h); });
  }
  return wall_share_;
}

std::vector<double> Probes::values(const FluidSystem& fluid,
                                   const std::vector<long long>& words) const {
  const double dx = fluid.params().dx, step = kSampleStep * dx;
  auto value = [&](std::size_t i) {
    ExactSum s;
    s.from_words(words.data() + i * kW);
    return s.value();
  };
  const std::vector<std::vector<double>>& walls = wall_share(fluid);
  std::vector<double> out(probes_.size(), 0.0);
  std::size_t at = 0;
  for (std::size_t k = 0; k < probes_.size(); ++k) {
    const int count = points(k, dx);
    const std::vector<double>& wall = walls[k];
    auto share = [&](int j, double fl) { return fl / std::max(1.0 - wall[j], 1e-3); };
    if (probes_[k].kind == ProbePoint::Kind::pressure) {
      const double fl = value(at);
      out[k] = share(0, fl) >= kWet && fl > 0.0 ? value(at + 1) / fl : 0.0;
      at += 2;
      continue;
    }
    // The water's thickness: the share, at most 1, integrated up the line (trapezoids).
    double sum = 0.0;
    for (int j = 0; j < count; ++j) {
      const double c = std::min(1.0, share(j, value(at + j)));
      sum += (j == 0 || j + 1 == count) ? 0.5 * c : c;
    }
    out[k] = sum * step;
    at += count;
  }
  return out;
}

}  // namespace wetsep::sph
