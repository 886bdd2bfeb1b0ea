// Insertion of particles (at the start, at a rate, on a lattice) and removal (zones, the domain).
#include "wetsep/solver/simulation.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/decomposition/transport.hpp"
#include "wetsep/solver/reports.hpp"
#include "wetsep/solver/run_support.hpp"
#include "wetsep/solver/solid_parts.hpp"

namespace wetsep {

int Simulation::insert_particles(int cls, int n) {
  const ParticleClass& c = scene_.classes[cls];
  const int mat = scene_.material_index(c.material);
  SolidParticles& p = solids_->particles();
  // Spatial hash of the particles near the region, for the overlap test.
  const double dmax = max_diameter(c.size);
  double dmax_all = dmax;
  for (const auto& k : scene_.classes) dmax_all = std::max(dmax_all, max_diameter(k.size));
  const double cell = dmax_all;
  auto key = [&](const Vec3& x) {
    const long long i = static_cast<long long>(std::floor(x.x() / cell));
    const long long j = static_cast<long long>(std::floor(x.y() / cell));
    const long long k = static_cast<long long>(std::floor(x.z() / cell));
    return (i * 73856093LL) ^ (j * 19349663LL) ^ (k * 83492791LL);
  };
  // The particles near the region (positions and radii): across ranks every rank's own there,
  // gathered, so that every rank places the same particles as the run as one process does.
  std::vector<Vec3> near_x;
  std::vector<double> near_r;
  std::unordered_multimap<long long, int> hash;
  Box grown = c.insertion.region;
  grown.min -= Vec3::Constant(dmax_all);
  grown.max += Vec3::Constant(dmax_all);
  if (parts_) {
    io::BinaryWriter mine;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (parts_->owns(static_cast<int>(i)) && grown.contains(p.x[i])) {
        for (int a = 0; a < 3; ++a) mine.put(p.x[i][a]);
        mine.put(p.radius[i]);
      }
    const std::string bytes(mine.bytes().begin(), mine.bytes().end());
    for (const std::string& part : transport_->gather(bytes)) {
      io::BinaryReader r(std::vector<char>(part.begin(), part.end()), "insertion");
      while (!r.at_end()) {
        Vec3 x;
        for (int a = 0; a < 3; ++a) x[a] = r.get<double>();
        near_x.push_back(x);
        near_r.push_back(r.get<double>());
      }
    }
  } else {
    for (std::size_t i = 0; i < p.size(); ++i)
      if (grown.contains(p.x[i])) near_x.push_back(p.x[i]), near_r.push_back(p.radius[i]);
  }
  for (std::size_t i = 0; i < near_x.size(); ++i) hash.emplace(key(near_x[i]), static_cast<int>(i));

  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto draw_diameter = [&]() {
    const SizeDistribution& s = c.size;
    switch (s.kind) {
      case SizeDistribution::Kind::fixed:
        return s.diameter;
      case SizeDistribution::Kind::uniform:
        return s.min + (s.max - s.min) * u01(rng_);
      case SizeDistribution::Kind::normal:
        for (int k = 0; k < 1000; ++k) {
          const double d = std::normal_distribution<double>(s.mean, s.std_dev)(rng_);
          if (d >= s.min && d <= s.max) return d;
        }
        return std::clamp(s.mean, s.min, s.max);
      case SizeDistribution::Kind::lognormal: {
        const double sigma2 = std::log(1.0 + s.std_dev * s.std_dev / (s.mean * s.mean));
        const double mu = std::log(s.mean) - 0.5 * sigma2;
        for (int k = 0; k < 1000; ++k) {
          const double d = std::lognormal_distribution<double>(mu, std::sqrt(sigma2))(rng_);
          if (d >= s.min && d <= s.max) return d;
        }
        return std::clamp(s.mean, s.min, s.max);
      }
    }
    return s.diameter;
  };

  // Positions are drawn in the case frame (e1, e2, up; core/up.hpp): with up = +z the region
  // itself; a case turned onto another up axis draws the turned positions.
  const UpAxis up = up_of(scene_.run);
  const Box region = up.to_frame(c.insertion.region);
  int placed = 0;
  for (int k = 0; k < n; ++k) {
    const double d = draw_diameter();
    const double r = 0.5 * d;
    bool ok = false;
    Vec3 pos;
    const bool lattice = c.insertion.kind == Insertion::Kind::lattice;
    const int attempts = lattice ? 1 : c.insertion.max_attempts;
    for (int attempt = 0; attempt < attempts && !ok; ++attempt) {
      if (lattice) {
        // Site number inserted_ + k, e1 (x) fastest, up slowest.
        const double s = c.insertion.spacing;
        const Vec3 ext = region.size();
        const long long nx = static_cast<long long>(std::floor(ext.x() / s + 1e-9));
        const long long ny = static_cast<long long>(std::floor(ext.y() / s + 1e-9));
        const long long site = inserted_[cls] + k;
        const Vec3 idx(static_cast<double>(site % nx), static_cast<double>((site / nx) % ny),
                       static_cast<double>(site / (nx * ny)));
        pos = up.from_frame(region.min + s * (idx + Vec3::Constant(0.5)));
      } else {
        for (int a = 0; a < 3; ++a)
          pos[a] = region.min[a] + r + (region.max[a] - region.min[a] - d) * u01(rng_);
        pos = up.from_frame(pos);
      }
      ok = true;
      const long long ci = static_cast<long long>(std::floor(pos.x() / cell));
      const long long cj = static_cast<long long>(std::floor(pos.y() / cell));
      const long long ck = static_cast<long long>(std::floor(pos.z() / cell));
      for (long long di = -1; di <= 1 && ok; ++di)
        for (long long dj = -1; dj <= 1 && ok; ++dj)
          for (long long dk = -1; dk <= 1 && ok; ++dk) {
            const long long h =
                ((ci + di) * 73856093LL) ^ ((cj + dj) * 19349663LL) ^ ((ck + dk) * 83492791LL);
            auto range = hash.equal_range(h);
            for (auto it = range.first; it != range.second; ++it) {
              // Lattice sites may touch (spacing = diameter): round-off is no overlap.
              const double rs = (r + near_r[it->second]) * (lattice ? 1.0 - 1e-9 : 1.0);
              if ((near_x[it->second] - pos).squaredNorm() < rs * rs) {
                ok = false;
                break;
              }
            }
          }
      for (std::size_t w = 0; w < solids_->walls().size(); ++w) {
        if (!ok) break;
        // A lattice site may touch a wall too (the first layer on a floor at region.min).
        const double rw = r * (lattice ? 1.0 - 1e-9 : 1.0);
        const Vec3 q = solids_->wall_pose(w).to_reference(pos);
        if (solids_->walls()[w]->tree().squared_distance(q) < rw * rw) ok = false;
      }
    }
    if (!ok) break;
    p.add(next_id_++, cls, mat, r, c.density, pos, c.insertion.velocity);
    inserted_mass_[cls] += p.mass.back();
    p.force.back() = p.mass.back() * scene_.run.gravity;  // for the first half kick
    near_x.push_back(pos);
    near_r.push_back(r);
    hash.emplace(key(pos), static_cast<int>(near_x.size() - 1));
    ++placed;
  }
  if (placed > 0) solids_->sync_sizes();
  // Across ranks, each rank keeps those it owns and those its halo holds.
  if (parts_ && placed > 0) parts_->adopt_appended(*solids_, static_cast<int>(p.size()) - placed);
  inserted_[cls] += placed;
  return placed;
}

void Simulation::insert_due(double t) {
  if (!solids_) return;
  const double t0 = wall_now();
  for (std::size_t c = 0; c < scene_.classes.size(); ++c) {
    const ParticleClass& k = scene_.classes[c];
    long long target = 0;
    if (k.insertion.kind != Insertion::Kind::rate) {
      target = k.count;
    } else if (t >= k.insertion.start) {
      const double window = std::min(t, k.insertion.end) - k.insertion.start;
      target = std::min<long long>(
          k.count, static_cast<long long>(std::floor(k.insertion.rate * window)) + 1);
    }
    const long long missing = target - inserted_[c];
    if (missing <= 0 || step_ < retry_step_[c]) continue;
    const int placed = insert_particles(static_cast<int>(c), static_cast<int>(missing));
    if (placed < missing) {
      if (k.insertion.kind != Insertion::Kind::rate)
        throw InputError(k.where.file.empty() ? scene_.source_path : k.where.file, k.where.line,
                         k.where.column, k.where.key.empty() ? "solids.class" : k.where.key,
                         "placed only " + std::to_string(inserted_[c]) + " of " +
                             std::to_string(k.count) + " particles of class '" + k.name +
                             "' without overlap in the insertion region; enlarge the region");
      // The region is full: try again later rather than every step.
      retry_step_[c] = step_ + kInsertionRetrySteps;
      if (!insertion_warned_) {
        log_.warn("class '" + k.name +
                  "': the insertion region is full; insertion falls behind its rate");
        insertion_warned_ = true;
      }
    }
  }
  timings_.insertion += wall_now() - t0;
}

void Simulation::apply_removal() {
  if (!solids_ || parts_) return;  // (the parts remove in their steps: step_parts())
  const double t0 = wall_now();
  SolidParticles& p = solids_->particles();
  const std::size_t n = p.size();
  // The particles' bounding box first: when it lies inside the domain and meets no removal
  // zone, nothing is removed (the usual step).
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  if (solids_summary_.valid && solids_summary_.n == n) {  // from the DEM step's last pass
    lo = solids_summary_.lo;
    hi = solids_summary_.hi;
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      lo = lo.cwiseMin(p.x[i]);
      hi = hi.cwiseMax(p.x[i]);
    }
  }
  solids_summary_.valid = false;
  bool any = n > 0 && !(domain_.contains(lo) && domain_.contains(hi));
  for (const auto& z : scene_.removal_zones)
    any = any || (n > 0 && (lo.array() <= z.box.max.array()).all() &&
                  (hi.array() >= z.box.min.array()).all());
  if (!any) {
    timings_.removal += wall_now() - t0;
    return;
  }
  remove_flag_.assign(n, 0);
  std::vector<std::vector<long long>> per_zone(scene_.removal_zones.size() + 1,
                                               std::vector<long long>(scene_.classes.size(), 0));
  any = false;
  for (std::size_t i = 0; i < n; ++i) {
    const int z = removal_zone_of(p.x[i]);
    if (z < 0) continue;
    remove_flag_[i] = 1;
    any = true;
    ++per_zone[z][p.cls[i]];
    if (z == static_cast<int>(scene_.removal_zones.size())) continue;
    if (const auto product = scene_.removal_zones[z].product; product != RemovalZone::Product::none)
      product_mass_[product == RemovalZone::Product::sink ? 0 : 1][p.cls[i]] += p.mass[i];
  }
  if (any) {
    solids_->remove(remove_flag_);
    count_removed(per_zone);
  }
  timings_.removal += wall_now() - t0;
}

int Simulation::removal_zone_of(const Vec3& x) const {
  for (std::size_t z = 0; z < scene_.removal_zones.size(); ++z)
    if (scene_.removal_zones[z].box.contains(x)) return static_cast<int>(z);
  return domain_.contains(x) ? -1 : static_cast<int>(scene_.removal_zones.size());
}

void Simulation::count_removed(const std::vector<std::vector<long long>>& per_zone) {
  std::vector<std::string> zones;
  for (const auto& z : scene_.removal_zones) zones.push_back(z.name);
  zones.push_back("outside_domain");
  for (std::size_t z = 0; z < per_zone.size(); ++z)
    for (std::size_t c = 0; c < scene_.classes.size(); ++c)
      if (per_zone[z][c] > 0) {
        removed_[c] += per_zone[z][c];
        if (options_.write_output && root_)
          append_removed_row(out_dir_, time_, zones[z], scene_.classes[c].name, per_zone[z][c],
                             removed_[c]);
      }
}

}  // namespace wetsep
