#include "wetsep/validation/fluid_checks.hpp"

#include <algorithm>
#include <cmath>

#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep::validation {

HydrostaticError hydrostatic_pressure_error(const sph::FluidSystem& fluid, double x, double y,
                                            double level, double gravity) {
  const auto& f = fluid.particles();
  const double h = fluid.params().h, rho0 = fluid.params().eos.rho0;
  HydrostaticError out;
  for (int k = 2; k <= 16; ++k) {
    const Vec3 probe(x, y, 0.05 * k * level);
    double sw = 0.0, sp = 0.0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double w = sph::WendlandC2::w((f.x[i] - probe).norm(), h) * f.mass[i] / f.rho[i];
      sw += w;
      sp += w * f.p[i];
    }
    if (!(sw > 0.5)) {
      throw Error("hydrostatic probe at z = " + std::to_string(probe.z()) +
                  " m has no fluid around it (Shepard sum " + std::to_string(sw) + ")");
    }
    const double p_ref = rho0 * gravity * (level - probe.z()), dp = std::abs(sp / sw - p_ref);
    out.worst_of_bottom = std::max(out.worst_of_bottom, dp / (rho0 * gravity * level));
    if (dp / p_ref > out.worst) out.worst = dp / p_ref, out.worst_z = probe.z();
    ++out.probes;
  }
  return out;
}

ChannelProfiles read_channel_profiles(const std::string& path, const std::string& flow) {
  const analysis::ReferenceTable t = analysis::read_reference_table(path);
  ChannelProfiles out;
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.text(r, "flow") == flow)
      out[t.text(r, "t_s")].emplace_back(t.number(r, "y_over_L"), t.number(r, "u_m_s"));
  if (out.empty()) throw Error(path + ": no rows of the flow '" + flow + "'");
  return out;
}

void configure_poiseuille(Scene& s, int n, double end_time) {
  if (!s.fluid || s.fluid->fills.size() != 1 || !s.run.domain)
    throw Error("poiseuille: the scene must have one fill box and a domain");
  Box& fill = s.fluid->fills[0].box;
  const double L = fill.max.z() - fill.min.z(), dx = L / n;
  s.fluid->spacing = dx;
  fill.max.x() = fill.min.x() + 10 * dx;
  fill.max.y() = fill.min.y() + 8 * dx;
  s.run.domain->min.x() = fill.min.x(), s.run.domain->max.x() = fill.max.x();
  s.run.domain->min.y() = fill.min.y(), s.run.domain->max.y() = fill.max.y();
  s.run.end_time = end_time;
}

namespace {

// Mean x-velocity per lattice layer across the channel [z0, z0 + L].
std::vector<double> layer_velocities(const sph::FluidSystem& fluid, double z0, double L, int n) {
  std::vector<double> sum(n, 0.0), count(n, 0.0);
  const auto& f = fluid.particles();
  for (std::size_t i = 0; i < f.size(); ++i) {
    const int k = std::clamp(static_cast<int>(std::floor((f.x[i].z() - z0) / L * n)), 0, n - 1);
    sum[k] += f.v[i].x();
    count[k] += 1.0;
  }
  for (int k = 0; k < n; ++k) sum[k] /= std::max(count[k], 1.0);
  return sum;
}

// The layer profile at s = y / L (layer k centred at (k + 1/2) / n; zero at the plates).
double profile_at(const std::vector<double>& u, double s) {
  const int n = static_cast<int>(u.size());
  const double k = s * n - 0.5;
  if (k <= 0.0) return u[0] * std::max(0.0, s * n / 0.5);
  if (k >= n - 1) return u[n - 1] * std::max(0.0, (1.0 - s) * n / 0.5);
  const int i = static_cast<int>(k);
  return u[i] + (u[i + 1] - u[i]) * (k - i);
}

}  // namespace

std::map<std::string, double> poiseuille_errors(Simulation& sim, const ChannelProfiles& reference,
                                                int n, double end_time,
                                                const std::vector<std::string>& times) {
  const Box& fill = sim.scene().fluid->fills[0].box;
  const double z0 = fill.min.z(), L = fill.max.z() - fill.min.z();
  std::map<std::string, double> err;
  std::vector<double> prev = layer_velocities(sim.fluid(), z0, L, n);
  double t_prev = sim.time();
  std::size_t next = 0;
  while (next < times.size()) {
    sim.advance();
    const std::vector<double> now = layer_velocities(sim.fluid(), z0, L, n);
    for (; next < times.size(); ++next) {
      const double t = times[next] == "inf" ? end_time : std::stod(times[next]);
      if (sim.time() < t - 1e-12) break;
      const auto ref = reference.find(times[next]);
      if (ref == reference.end())
        throw Error("poiseuille: no reference profile at t = " + times[next]);
      const double w = (t - t_prev) / (sim.time() - t_prev);
      double e2 = 0.0, r2 = 0.0;
      for (const auto& [s, u] : ref->second) {
        const double u_sim = (1 - w) * profile_at(prev, s) + w * profile_at(now, s);
        e2 += (u_sim - u) * (u_sim - u);
        r2 += u * u;
      }
      err[times[next]] = std::sqrt(e2 / r2);
    }
    prev = now;
    t_prev = sim.time();
  }
  return err;
}

}  // namespace wetsep::validation
