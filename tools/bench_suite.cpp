// `wetsep bench --suite`: speed against error. Each validation family runs at several
// resolutions; every run gives one row (resolution, particles, steps, wall and CPU time,
// particle-steps per CPU-second, memory, error) of a CSV and a Markdown table, and each family
// one curve of a log-log chart of error against CPU time.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "commands.hpp"
#include "wetsep/analysis/dam_break.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/core/memory.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/render/display.hpp"
#include "wetsep/render/render.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/validation/fluid_checks.hpp"
#include "wetsep/validation/impact.hpp"
#include "wetsep/validation/rolling.hpp"
#include "wetsep/validation/settling.hpp"

namespace wetsep::cli {

std::string reference_path(const std::string& given, const std::string& name) {
  namespace fs = std::filesystem;
  if (!given.empty() && fs::path(given).filename() == name) return given;
  std::stringstream dirs(WETSEP_REFERENCE_DIRS);
  for (std::string d; std::getline(dirs, d, '|');)
    if (fs::exists(d + "/" + name)) return d + "/" + name;
  throw Error("cannot find the reference table " + name);
}

namespace {

namespace fs = std::filesystem;

// Wall and CPU time of a block of work.
struct Stopwatch {
  double cpu0 = cpu_seconds();
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
  double cpu() const { return cpu_seconds() - cpu0; }
  double wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  }
};

struct Row {
  std::string family, resolution;  // e.g. "a/dx = 20"
  std::size_t particles = 0;       // moving particles (fluid + solids)
  long long steps = 0;
  double wall = 0.0, cpu = 0.0, particle_steps = 0.0;
  double arrays_mb = 0.0, peak_rss_mb = 0.0;
  double error = 0.0;  // relative; NaN: the reference run of its family
  std::string measure, notes;
};

Row new_row(const std::string& family, const std::string& resolution) {
  Row r;
  r.family = family;
  r.resolution = resolution;
  return r;
}

struct Context {
  const BenchArgs& args;
  int threads = 0;
  bool quick = false;
  std::function<void(const Row&)> emit;
};

std::string format(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

double memory_mb(const MemoryReport& m) {
  return (m.solids_bytes + m.fluid_bytes + m.coupling_bytes) / 1e6;
}

std::size_t moving_particles(const Simulation& sim) {
  return (sim.has_solids() ? sim.solids().particles().size() : 0) +
         (sim.has_fluid() ? sim.fluid().particles().size() : 0);
}

// Advance to `t_end`, calling `each` after every step; fills the row's time and counts.
template <class Each>
void advance_timed(Simulation& sim, double t_end, Row& row, Each each) {
  const Stopwatch sw;
  while (sim.time() < t_end - 0.5 * sim.time_step()) {
    sim.advance();
    row.particle_steps += static_cast<double>(moving_particles(sim));
    each();
  }
  row.cpu = sw.cpu();
  row.wall = sw.wall();
  row.steps = sim.steps();
  row.particles = moving_particles(sim);
  const MemoryReport m = sim.memory();
  row.arrays_mb = memory_mb(m);
  row.peak_rss_mb = std::max(m.peak_resident, m.resident_now) / 1e6;
}

RunOptions quiet_options(int threads) {
  RunOptions opt;
  opt.threads = threads;
  opt.write_output = false;
  return opt;
}

using Tweak = std::function<void(Scene&)>;

// The Martin & Moyce dam break (cases/validation/dam_break.toml) at a/dx = n: the surge front's
// mean deviation from MM Table 2 (n^2 = 2) up to T = 3, a slab 8 spacings thick.
Row run_dam_break(const Context& c, int n, const Tweak& tweak = {}) {
  const auto exp = analysis::read_martin_moyce(
      reference_path(c.args.reference, "martin_moyce_1952.csv"), 2, "MM_T2");
  Scene scene =
      load_case(std::string(WETSEP_CASES_DIR) + "/validation/dam_break.toml", c.args.profile);
  const double a = scene.fluid->fills[0].box.max.x() - scene.fluid->fills[0].box.min.x();
  const double dx = a / n;
  scene.fluid->spacing = dx;
  scene.run.domain->max.y() = scene.run.domain->min.y() + 8 * dx;
  scene.fluid->fills[0].box.max.y() = scene.fluid->fills[0].box.min.y() + 8 * dx;
  if (tweak) tweak(scene);
  const double g = -scene.run.gravity.z(), tscale = std::sqrt(2.0 * g / a);
  Logger log = make_logger(true);
  Simulation sim(std::move(scene), log);
  sim.initialize(quiet_options(c.threads));
  analysis::FrontCurve front;
  front.add(0.0, analysis::surge_front(sim.fluid().particles().x, dx) / a);
  Row row = new_row("dam break", "a/dx = " + std::to_string(n));
  advance_timed(sim, 3.0 / tscale + 1e-3, row, [&] {
    front.add(sim.time() * tscale, analysis::surge_front(sim.fluid().particles().x, dx) / a);
  });
  const auto raw = analysis::front_deviation(front, exp, 3.0, 0.0);
  const auto lag = analysis::front_deviation(front, exp, 3.0, 0.175);
  row.error = raw.mean;
  row.measure = "front vs Martin & Moyce, mean |dZ|/Z to T = 3";
  row.notes = "max " + format("%.1f %%", 100 * raw.max) + ", gate-lag mean " +
              format("%.1f %%", 100 * lag.mean) + ", " +
              std::to_string(sim.fluid().wall_particles().size()) + " wall particles";
  return row;
}

void dam_break(const Context& c) {
  std::vector<int> ns = c.args.resolutions;
  if (ns.empty()) ns = c.quick ? std::vector<int>{6, 10} : std::vector<int>{10, 20, 30};
  for (int n : ns) c.emit(run_dam_break(c, n));
}

// Water at rest in the tank (cases/validation/hydrostatic.toml) at spacing dx: the largest
// error of the pressure on the centre line against rho g (H - z) at t_end.
Row run_hydrostatic(const Context& c, double dx, double t_end, const Tweak& tweak = {}) {
  Scene scene =
      load_case(std::string(WETSEP_CASES_DIR) + "/validation/hydrostatic.toml", c.args.profile);
  scene.fluid->spacing = dx;
  scene.run.end_time = t_end;
  if (tweak) tweak(scene);
  const double H = *scene.fluid->fills[0].level, g = -scene.run.gravity.z();
  Logger log = make_logger(true);
  Simulation sim(std::move(scene), log);
  sim.initialize(quiet_options(c.threads));
  const Box b = sim.walls()[0]->world_bounds(sim.time());
  double vmax = 0.0;
  Row row = new_row("hydrostatic", "H/dx = " + format("%.0f", H / dx));
  advance_timed(sim, t_end, row, [&] { vmax = std::max(vmax, sim.fluid().max_speed()); });
  const auto e = validation::hydrostatic_pressure_error(sim.fluid(), 0.5 * (b.min.x() + b.max.x()),
                                                        0.5 * (b.min.y() + b.max.y()), H, g);
  row.error = e.worst;
  row.measure = "pressure vs rho g (H - z), largest on the centre line";
  row.notes = "largest speed " + format("%.2f %%", 100 * vmax / std::sqrt(g * H)) +
              " of sqrt(gH), t = " + format("%.1f s", t_end);
  return row;
}

void hydrostatic(const Context& c) {
  const std::vector<double> dxs =
      c.quick ? std::vector<double>{0.0066666666666667, 0.005}  // 8 mm: 5 across the tank, too few
              : std::vector<double>{0.008, 0.0066666666666667, 0.005, 0.004};
  for (double dx : dxs) c.emit(run_hydrostatic(c, dx, c.quick ? 0.2 : 0.5));
}

// Start-up Poiseuille flow (cases/validation/poiseuille.toml) against Morris et al. (1997): the
// relative L2 error of the profile at t = 0.225 s.
void poiseuille(const Context& c) {
  const auto ref = validation::read_channel_profiles(
      reference_path("", "morris1997_channel_analytic.csv"), "poiseuille");
  const std::vector<int> ns = c.quick ? std::vector<int>{10, 20} : std::vector<int>{10, 20, 40};
  for (int n : ns) {
    Scene scene =
        load_case(std::string(WETSEP_CASES_DIR) + "/validation/poiseuille.toml", c.args.profile);
    validation::configure_poiseuille(scene, n, 0.225);
    Logger log = make_logger(true);
    Simulation sim(std::move(scene), log);
    sim.initialize(quiet_options(c.threads));
    Row row = new_row("poiseuille", "L/dx = " + std::to_string(n));
    const Stopwatch sw;
    const auto err = validation::poiseuille_errors(sim, ref, n, 0.225, {"0.1125", "0.225"});
    row.cpu = sw.cpu();
    row.wall = sw.wall();
    row.steps = sim.steps();
    row.particles = moving_particles(sim);
    row.particle_steps = static_cast<double>(row.particles) * row.steps;
    const MemoryReport m = sim.memory();
    row.arrays_mb = memory_mb(m);
    row.peak_rss_mb = std::max(m.peak_resident, m.resident_now) / 1e6;
    row.error = err.at("0.225");
    row.measure = "velocity profile vs Morris et al. (1997), relative L2 at t = 0.225 s";
    row.notes = "at t = 0.1125 s " + format("%.2f %%", 100 * err.at("0.1125"));
    c.emit(row);
  }
}

// One 4 mm sphere of 1200 kg/m^3 settling in still water, two-way coupled
// (cases/validation/settling_sphere.toml) at fluid spacing dx: the plateau velocity against Di
// Felice's terminal velocity.
Row run_settling(const Context& c, double dx, const Tweak& tweak = {}) {
  const auto ref = validation::read_terminal_velocity(
      reference_path(c.args.reference, "terminal_velocity_difelice.csv"), c.args.density);
  constexpr double kWindow = 0.15;
  Scene scene =
      load_case(std::string(WETSEP_CASES_DIR) + "/validation/settling_sphere.toml", c.args.profile);
  validation::SettlingOptions o;
  o.density = c.args.density;
  o.spacing = dx;
  o.end_time = ref.t99 + kWindow + 0.005;
  validation::configure_settling(scene, o);
  if (tweak) tweak(scene);
  Logger log = make_logger(true);
  Simulation sim(std::move(scene), log);
  sim.initialize(quiet_options(c.threads));
  Row row = new_row("settling", "dx = " + format("%.3g mm", 1e3 * dx));
  validation::SettlingHistory h;
  double peak = 0.0;
  advance_timed(sim, o.end_time, row, [&] {
    h.t.push_back(sim.time());
    h.v.push_back(sim.solids().particles().v[0].z());
    peak = std::max(peak, std::abs(h.v.back()));
  });
  const double vp = validation::plateau_velocity(h, ref.t99, ref.t99 + kWindow);
  const double t95 = validation::time_to_fraction(h, ref.v_t, 0.95);
  row.error = std::abs(std::abs(vp) / ref.v_t - 1.0);
  row.measure = "plateau velocity vs Di Felice terminal velocity";
  row.notes = "v = " + format("%.5f m/s", vp) + " (Di Felice " + format("%.5f", ref.v_t) +
              "), fastest " + format("%.4f m/s", peak) + ", t95 " +
              (t95 > 0.0 ? format("%+.1f %%", 100 * (t95 / ref.t95 - 1.0)) : "never");
  return row;
}

void settling(const Context& c) {
  std::vector<double> dxs = c.args.spacings;
  if (dxs.empty())
    dxs = c.quick ? std::vector<double>{0.006} : std::vector<double>{0.006, 0.004, 0.003};
  for (double dx : dxs) c.emit(run_settling(c, dx));
}

// A 4 mm sphere of 1200 kg/m^3 (E = 1e7 Pa) hitting a rigid plane at 0.12 m/s, against the
// analytic Hertz values (Chung & Ooi test 2 with the project's spheres): the larger of the
// overlap and force errors, at time steps from half the Rayleigh time down.
void impact(const Context& c) {
  const auto hz = validation::read_hertz_case(reference_path("", "hertz_impact_analytic.csv"),
                                              "proj_d4mm_E1e+07_wall");
  const std::vector<double> fractions =
      c.quick ? std::vector<double>{0.5, 0.1} : std::vector<double>{0.5, 0.2, 0.1, 0.05, 0.02};
  for (double f : fractions) {
    const double dt = f * hz.rayleigh_time;
    Row row = new_row("impact", "dt = " + format("%.2g t_R", f));
    // One impact takes microseconds: repeat it until the clock has something to measure.
    validation::ImpactResult r;
    int reps = 0;
    double cpu = 0.0;
    do {
      r = validation::sphere_plane_impact(hz, dt);
      cpu += r.step_seconds;
      ++reps;
    } while (cpu < 0.02);
    row.cpu = cpu / reps;
    row.wall = row.cpu;  // one thread, stepping only
    row.steps = r.steps;
    row.particles = 1;
    row.particle_steps = static_cast<double>(r.steps);
    row.arrays_mb = r.memory_bytes / 1e6;
    row.peak_rss_mb = peak_resident_bytes() / 1e6;
    row.error = std::max({r.overlap_error, r.force_error, r.time_error, r.rebound_error});
    row.measure = "max overlap, max force, contact time and rebound speed vs Hertz (the largest)";
    row.notes = "overlap " + format("%.2g", r.overlap_error) + ", force " +
                format("%.2g", r.force_error) + ", contact time " + format("%.2g", r.time_error) +
                ", rebound " + format("%.2g", r.rebound_error) +
                "; CPU time of the stepping, mean of " + std::to_string(reps) + " impacts";
    c.emit(row);
  }
}

// A 4 mm sphere rolling on a flat floor at 0.1 m/s (analysis/rolling.hpp), with the
// constant-torque rolling resistance mu_r = 0.1 or without: its stopping distance against
// 7 v0^2 / (10 mu_r g). Without the term it never stops and the error is how far it overshoots.
Row run_rolling(const std::string& rolling) {
  const auto hz = validation::read_hertz_case(reference_path("", "hertz_impact_analytic.csv"),
                                              "proj_d4mm_E1e+07_wall");
  validation::RollingCase rc;
  rc.radius = hz.radius;
  rc.density = hz.density;
  rc.young_modulus = hz.young_modulus;
  rc.poisson_ratio = hz.poisson_ratio;
  rc.rolling = rolling;
  const validation::RollingResult r =
      validation::sphere_rolling_on_plane(rc, 0.2 * hz.rayleigh_time);
  Row row = new_row("rolling", "dt = 0.2 t_R");
  row.cpu = row.wall = r.step_seconds;  // one thread, stepping only
  row.steps = r.steps;
  row.particles = 1;
  row.particle_steps = static_cast<double>(r.steps);
  row.arrays_mb = r.memory_bytes / 1e6;
  row.peak_rss_mb = peak_resident_bytes() / 1e6;
  row.error = r.distance_error;
  row.measure = "stopping distance of a rolling sphere vs 7 v0^2 / (10 mu_r g), mu_r = 0.1";
  row.notes = format("%.3f mm", 1e3 * r.distance) + " against " +
              format("%.3f mm", 1e3 * r.analytic_distance) +
              (r.stop_time < 0.0 ? ", never stops"
                                 : ", stops at " + format("%.4f s", r.stop_time) + " against " +
                                       format("%.4f s", r.analytic_time));
  return row;
}

// The paper's case S1 (cases/s1_separation.toml) at fluid spacing dx to t_end, with the mean
// height of each class every 0.01 s.
struct HeightRun {
  Row row;
  std::vector<std::vector<double>> heights;  // [class][sample]
};

HeightRun run_s1(const Context& c, double dx, double t_end, const Tweak& tweak = {}) {
  Scene scene = load_case(std::string(WETSEP_CASES_DIR) + "/s1_separation.toml", c.args.profile);
  scene.fluid->spacing = dx;
  scene.run.end_time = t_end;
  if (tweak) tweak(scene);
  const std::size_t classes = scene.classes.size();
  Logger log = make_logger(true);
  Simulation sim(std::move(scene), log);
  sim.initialize(quiet_options(c.threads));
  HeightRun res;
  res.row = new_row("S1", "dx = " + format("%.3g mm", 1e3 * dx));
  res.heights.assign(classes, {});
  constexpr double kEvery = 0.01;
  double next = kEvery;
  advance_timed(sim, t_end, res.row, [&] {
    if (sim.time() < next - 1e-12) return;
    next += kEvery;
    std::vector<double> sum(classes, 0.0), n(classes, 0.0);
    const SolidParticles& p = sim.solids().particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      sum[p.cls[i]] += p.x[i].z();
      n[p.cls[i]] += 1.0;
    }
    for (std::size_t k = 0; k < classes; ++k)
      res.heights[k].push_back(n[k] > 0 ? sum[k] / n[k] : std::nan(""));
  });
  return res;
}

// Each run's error against the last (the reference): the RMS difference over time of the worse
// class's mean height, over the reference's final separation of the class means.
void height_errors(std::vector<HeightRun>& runs, double t_end) {
  const HeightRun& ref = runs.back();
  double separation = 0.0;
  for (const auto& a : ref.heights)
    for (const auto& b : ref.heights)
      if (!a.empty() && !b.empty())
        separation = std::max(separation, std::abs(a.back() - b.back()));
  for (HeightRun& r : runs) {
    double worst = 0.0;
    for (std::size_t k = 0; k < r.heights.size(); ++k) {
      const std::size_t m = std::min(r.heights[k].size(), ref.heights[k].size());
      double s2 = 0.0;
      int n = 0;
      for (std::size_t i = 0; i < m; ++i) {
        const double d = r.heights[k][i] - ref.heights[k][i];
        if (std::isfinite(d)) s2 += d * d, ++n;
      }
      if (n) worst = std::max(worst, std::sqrt(s2 / n));
    }
    const bool is_ref = &r == &runs.back();
    r.row.error = is_ref ? std::nan("") : worst / separation;
    r.row.measure = "class mean-height curves vs the reference run (RMS over its final separation)";
    r.row.notes =
        is_ref ? "the reference; final separation " + format("%.1f mm", 1e3 * separation)
               : "RMS " + format("%.2f mm", 1e3 * worst) + " to t = " + format("%.2g s", t_end);
  }
}

// S1 at several fluid spacings, the finest the reference.
void s1(const Context& c) {
  const std::vector<double> dxs =
      c.quick ? std::vector<double>{0.008, 0.0066666666666667}
              : std::vector<double>{0.008, 0.0066666666666667, 0.005, 0.004};
  const double t_end = c.quick ? 0.3 : 1.0;
  std::vector<HeightRun> runs;
  for (double dx : dxs) runs.push_back(run_s1(c, dx, t_end));
  height_errors(runs, t_end);
  for (const HeightRun& r : runs) c.emit(r.row);
}

// What each optional term costs and buys, on the case where it matters: the run with the term as
// the case has it, and without (or with another setting).
void terms(const Context& c) {
  auto emit = [&](Row row, const std::string& term, const std::string& setting) {
    row.family = "term: " + term;
    row.resolution = setting + ", " + row.resolution;
    c.emit(row);
  };
  // Density diffusion keeps the pressure of water at rest smooth.
  const double dx_h = 0.0066666666666667, t_h = c.quick ? 0.2 : 0.5;
  emit(run_hydrostatic(c, dx_h, t_h), "delta-SPH diffusion", "Fourtakas 0.1");
  emit(run_hydrostatic(c, dx_h, t_h, [](Scene& s) { s.fluid->density_diffusion = "none"; }),
       "delta-SPH diffusion", "off");
  // Artificial viscosity damps the dam break's splash.
  const int n_d = c.quick ? 6 : 10;
  emit(run_dam_break(c, n_d), "artificial viscosity", "alpha 0.1");
  emit(run_dam_break(c, n_d, [](Scene& s) { s.fluid->artificial_viscosity = 0.0; }),
       "artificial viscosity", "off");
  // The kernel and its width: the cubic spline with h = 1.3 dx (the fluid cases' `fast`
  // profile: ~75 neighbours, a 1.3x shorter step) against the default Wendland C2 with
  // h = 1.7 dx (~165 neighbours), on the dam break and on the tank at rest.
  auto kernel = [](const char* name, double ratio) {
    return [name, ratio](Scene& s) {
      s.fluid->kernel = name;
      s.fluid->smoothing_ratio = ratio;
    };
  };
  const int n_k = c.quick ? 6 : 20;
  const double dx_k = 0.00665;  // the shipped tank's spacing, 6 particles across
  emit(run_dam_break(c, n_k, kernel("wendland_c2", 1.7)), "kernel", "Wendland C2, h 1.7 dx");
  emit(run_dam_break(c, n_k, kernel("cubic_spline", 1.3)), "kernel", "cubic spline, h 1.3 dx");
  emit(run_hydrostatic(c, dx_k, t_h, kernel("wendland_c2", 1.7)), "kernel",
       "Wendland C2, h 1.7 dx");
  emit(run_hydrostatic(c, dx_k, t_h, kernel("cubic_spline", 1.3)), "kernel",
       "cubic spline, h 1.3 dx");
  // The pressure-gradient force is the buoyancy of a settling sphere.
  emit(run_settling(c, 0.006), "pressure-gradient force", "on");
  emit(run_settling(c, 0.006, [](Scene& s) { s.coupling.pressure_gradient_force = false; }),
       "pressure-gradient force", "off");
  // Rolling resistance is what stops a sphere rolling on a floor.
  emit(run_rolling("constant_torque"), "rolling resistance", "constant torque, mu_r 0.1");
  emit(run_rolling("none"), "rolling resistance", "off");
  // The averaging length h_c sets the fluid fraction an isolated sphere sees, and so its drag
  // and buoyancy (the h_c table of docs/models.md, at dx = d = 4 mm).
  const double dx_a = c.quick ? 0.006 : 0.004;
  const std::vector<double> ratios =
      c.quick ? std::vector<double>{1.5, 3.0} : std::vector<double>{1.0, 1.5, 2.0, 3.0};
  for (double ratio : ratios) {
    const double h_c = ratio * 0.004;
    emit(run_settling(c, dx_a, [h_c](Scene& s) { s.coupling.averaging_length = h_c; }),
         "averaging length", format("h_c = %.3g d", ratio) + (ratio == 3.0 ? " (default)" : ""));
  }
  // The same with the sphere's own share taken out of the drag (coupling.undisturbed).
  for (double ratio : ratios) {
    const double h_c = ratio * 0.004;
    emit(run_settling(c, dx_a,
                      [h_c](Scene& s) {
                        s.coupling.averaging_length = h_c;
                        s.coupling.undisturbed = true;
                      }),
         "averaging length", format("h_c = %.3g d, undisturbed", ratio));
  }
  // The DEM step (sub-cycles per fluid step) in S1, against the smallest step.
  const double t_s = c.quick ? 0.2 : 0.5;
  std::vector<HeightRun> runs;
  for (double f : {0.5, 0.2, 0.1})
    runs.push_back(
        run_s1(c, 0.0066666666666667, t_s, [f](Scene& s) { s.run.rayleigh_fraction = f; }));
  height_errors(runs, t_s);
  const char* labels[] = {"0.5 t_R", "0.2 t_R (default)", "0.1 t_R"};
  for (std::size_t i = 0; i < runs.size(); ++i) emit(runs[i].row, "DEM time step", labels[i]);
}

const std::map<std::string, std::function<void(const Context&)>>& families() {
  static const std::map<std::string, std::function<void(const Context&)>> f = {
      {"dam-break", dam_break}, {"hydrostatic", hydrostatic}, {"poiseuille", poiseuille},
      {"settling", settling},   {"impact", impact},           {"s1", s1},
      {"terms", terms}};
  return f;
}

std::string machine_line(int threads) {
  std::string cpu = "unknown CPU";
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  return std::string(date) + ", " + cpu + ", " + std::to_string(omp_get_num_procs()) + " cores, " +
         std::to_string(threads) + " thread(s), wetsep " + WETSEP_VERSION;
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

}  // namespace

int bench_suite(const BenchArgs& args, const Common& common) {
  std::vector<std::string> names = args.suite;
  if (names.empty() || (names.size() == 1 && names[0] == "all"))
    names = {"dam-break", "hydrostatic", "poiseuille", "settling", "impact", "s1", "terms"};
  for (const auto& n : names)
    if (!families().count(n)) {
      std::string known;
      for (const auto& [k, v] : families()) known += " " + k;
      throw InputError("", 0, 0, "--suite",
                       "no benchmark family '" + n + "' (known:" + known + ")");
    }
  const int threads = args.threads.empty() ? 1 : args.threads.front();
  const fs::path dir = args.output.empty() ? fs::path("bench") : fs::path(args.output);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create " + dir.string() + ": " + ec.message());
  const std::string machine =
      machine_line(threads) + (args.profile.empty() ? "" : ", profile " + args.profile);

  std::vector<Row> rows;
  std::printf("wetsep bench --suite: %s\n", machine.c_str());
  std::printf("%-12s %-16s %-10s %-8s %-10s %-10s %-13s %-9s %-9s %s\n", "family", "resolution",
              "particles", "steps", "wall_s", "cpu_s", "psteps/cpu_s", "arrays_MB", "error",
              "notes");
  Context ctx{args, threads, args.quick, [&](const Row& r) {
                rows.push_back(r);
                std::printf("%-12s %-16s %-10zu %-8lld %-10.4g %-10.4g %-13.3e %-9.3g %-9s %s\n",
                            r.family.c_str(), r.resolution.c_str(), r.particles, r.steps, r.wall,
                            r.cpu, r.particle_steps / r.cpu, r.arrays_mb,
                            std::isnan(r.error) ? "ref" : format("%.3g", r.error).c_str(),
                            r.notes.c_str());
                std::fflush(stdout);
              }};
  for (const auto& n : names) families().at(n)(ctx);

  // The tables: written to temporary names and renamed, so an interrupted bench leaves the last
  // complete ones.
  const fs::path csv = dir / "speed_error.csv", md = dir / "speed_error.md",
                 png = dir / "speed_error.png";
  {
    std::ofstream f(csv.string() + ".tmp");
    f << "# wetsep bench --suite, " << machine << "\n";
    f << "family,resolution,particles,steps,wall_s,cpu_s,particle_steps_per_cpu_s,arrays_mb,"
         "peak_rss_mb,error,error_measure,notes\n";
    for (const Row& r : rows) {
      f << csv_cell(r.family) << "," << csv_cell(r.resolution) << "," << r.particles << ","
        << r.steps << "," << format("%.6g", r.wall) << "," << format("%.6g", r.cpu) << ","
        << format("%.4g", r.particle_steps / r.cpu) << "," << format("%.4g", r.arrays_mb) << ","
        << format("%.4g", r.peak_rss_mb) << ","
        << (std::isnan(r.error) ? std::string("") : format("%.6g", r.error)) << ","
        << csv_cell(r.measure) << "," << csv_cell(r.notes) << "\n";
    }
    if (!f) throw Error("cannot write " + csv.string());
  }
  {
    std::ofstream f(md.string() + ".tmp");
    f << "Measured " << machine << ".\n\n";
    f << "| family | resolution | particles | steps | wall s | CPU s | particle-steps / CPU-s | "
         "arrays MB | peak RSS MB | error | notes |\n";
    f << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::string last;
    for (const Row& r : rows) {
      f << "| " << (r.family == last ? "" : r.family) << " | " << r.resolution << " | "
        << r.particles << " | " << r.steps << " | " << format("%.3g", r.wall) << " | "
        << format("%.3g", r.cpu) << " | " << format("%.3g", r.particle_steps / r.cpu) << " | "
        << format("%.3g", r.arrays_mb) << " | " << format("%.0f", r.peak_rss_mb) << " | "
        << (std::isnan(r.error) ? std::string("reference") : format("%.3g %%", 100 * r.error))
        << " | " << r.notes << " |\n";
      last = r.family;
    }
    f << "\nError measures:\n\n";
    last.clear();
    for (const Row& r : rows) {
      if (r.family == last) continue;
      f << "- " << r.family << ": " << r.measure << "\n";
      last = r.family;
    }
    if (!f) throw Error("cannot write " + md.string());
  }
  fs::rename(csv.string() + ".tmp", csv);
  fs::rename(md.string() + ".tmp", md);

  std::vector<render::ErrorCurve> curves;
  for (const Row& r : rows) {
    if (r.family.rfind("term: ", 0) == 0) continue;  // pairs of settings, in the table only
    if (curves.empty() || curves.back().label != r.family) curves.push_back({r.family, {}, {}});
    curves.back().cpu_seconds.push_back(r.cpu);
    curves.back().error.push_back(r.error);
  }
  if (!curves.empty()) {
    const render::DisplayGuard display = render::ensure_display(1000, 700);
    render::PlotOptions po;
    po.title = "Error against CPU time (" + std::to_string(threads) + " thread" +
               (threads > 1 ? "s" : "") + ")";
    render::plot_speed_against_error(curves, png.string(), po);
  }
  if (!common.quiet)
    std::printf("wrote %s, %s%s\n", csv.c_str(), md.c_str(),
                curves.empty() ? "" : (", " + png.string()).c_str());
  return 0;
}

}  // namespace wetsep::cli
