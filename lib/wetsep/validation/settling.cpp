#include "wetsep/validation/settling.hpp"

#include <omp.h>

#include <cmath>

#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/solver/simulation.hpp"

namespace wetsep::validation {

TerminalReference read_terminal_velocity(const std::string& path, double rho_p) {
  const analysis::ReferenceTable t = analysis::read_reference_table(path);
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    if (std::abs(t.number(r, "rho_p_kg_m3") - rho_p) > 1e-9) continue;
    TerminalReference ref;
    ref.v_t = t.number(r, "v_t_m_s");
    ref.t95 = t.number(r, "t95_s");
    ref.t99 = t.number(r, "t99_s");
    ref.sinks = t.text(r, "direction") == "down";
    return ref;
  }
  throw Error(path + ": no row for rho_p = " + std::to_string(rho_p));
}

void configure_settling(Scene& s, const SettlingOptions& o) {
  if (s.classes.size() != 1 || !s.fluid || s.fluid->fills.size() != 1 || !s.run.domain)
    throw Error("settling: the scene must have one class, one fill box and a domain");
  const double rho_f = s.fluid->density;
  const double d = s.classes[0].size.max_diameter();
  const double level = s.fluid->fills[0].box.max.z();
  const double z0 = o.start_z.value_or(o.density > rho_f ? level - 0.02 : 0.03);
  s.classes[0].density = o.density;
  s.fluid->spacing = o.spacing;
  s.coupling.averaging_length = o.averaging_length;
  s.run.end_time = o.end_time;
  for (int a = 0; a < 2; ++a) {
    s.run.domain->max[a] = s.run.domain->min[a] + o.period;
    s.fluid->fills[0].box.max[a] = s.fluid->fills[0].box.min[a] + o.period;
  }
  const Vec3 c(s.run.domain->min.x() + 0.5 * o.period, s.run.domain->min.y() + 0.5 * o.period, z0);
  const double half = 0.5 * d * (1.0 + 1e-5);
  s.classes[0].insertion.region = Box{c - Vec3::Constant(half), c + Vec3::Constant(half)};
}

SettlingHistory record_settling(Simulation& sim, double end_time) {
  SettlingHistory h;
  const double w0 = omp_get_wtime();
  while (sim.time() < end_time) {
    sim.advance();
    const SolidParticles& p = sim.solids().particles();
    if (p.size() == 0) break;
    h.t.push_back(sim.time());
    h.v.push_back(p.v[0].z());
    h.z.push_back(p.x[0].z());
  }
  h.wall_seconds = omp_get_wtime() - w0;
  h.steps = sim.steps();
  h.fluid_particles = sim.has_fluid() ? sim.fluid_particle_count() : 0;
  return h;
}

double plateau_velocity(const SettlingHistory& h, double t0, double t1) {
  // Time-weighted mean (steps are adaptive).
  double sum = 0.0, span = 0.0;
  for (std::size_t k = 1; k < h.t.size(); ++k) {
    const double a = std::max(h.t[k - 1], t0), b = std::min(h.t[k], t1);
    if (b <= a) continue;
    sum += 0.5 * (h.v[k - 1] + h.v[k]) * (b - a);
    span += b - a;
  }
  if (!(span > 0.0)) throw Error("settling: the run does not reach the averaging window");
  return sum / span;
}

double time_to_fraction(const SettlingHistory& h, double v_ref, double fraction) {
  const double target = fraction * std::abs(v_ref);
  double tp = 0.0, vp = 0.0;
  for (std::size_t k = 0; k < h.t.size(); ++k) {
    const double v = std::abs(h.v[k]);
    if (v >= target) return k == 0 ? h.t[0] : tp + (target - vp) / (v - vp) * (h.t[k] - tp);
    tp = h.t[k];
    vp = v;
  }
  return -1.0;
}

}  // namespace wetsep::validation
