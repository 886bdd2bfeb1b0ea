#include "wetsep/analysis/settling.hpp"

#include <omp.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "wetsep/core/error.hpp"
#include "wetsep/solver/simulation.hpp"

namespace wetsep::analysis {

TerminalReference read_terminal_velocity(const std::string& path, double rho_p) {
  std::ifstream f(path);
  if (!f) throw Error("cannot open " + path);
  std::string line;
  std::vector<std::string> cols;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
    return out;
  };
  auto col = [&](const std::string& name) -> std::size_t {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return i;
    throw Error(path + ": no column '" + name + "'");
  };
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (cols.empty()) {
      cols = split(line);
      continue;
    }
    const auto row = split(line);
    if (row.size() != cols.size()) throw Error(path + ": a row has the wrong number of cells");
    if (std::abs(std::stod(row[col("rho_p_kg_m3")]) - rho_p) > 1e-9) continue;
    TerminalReference r;
    r.v_t = std::stod(row[col("v_t_m_s")]);
    r.t95 = std::stod(row[col("t95_s")]);
    r.t99 = std::stod(row[col("t99_s")]);
    r.sinks = row[col("direction")] == "down";
    return r;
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

}  // namespace wetsep::analysis
