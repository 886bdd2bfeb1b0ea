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

#include "wetsep/core/error.hpp"
#include "wetsep/core/memory.hpp"
#include "wetsep/core/threads.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/solver/fluid_parts.hpp"
#include "wetsep/solver/reports.hpp"
#include "wetsep/solver/run_support.hpp"
#include "wetsep/solver/solid_parts.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/sph/probes.hpp"

namespace wetsep {

Simulation::~Simulation() = default;

std::size_t Simulation::fluid_particle_count() const {
  return fluid_ ? fluid_->particles().size() : 0;
}

void Simulation::couple_forces() {
  SolidParticles& sp = solids_->particles();
  coupling::CompleteGhostSolids complete;
  if (parts_) {  // (across ranks: each rank its own solids, the ghosts' from their owners)
    solid_owned_.resize(sp.size());
    for (std::size_t i = 0; i < sp.size(); ++i) solid_owned_[i] = parts_->owns(static_cast<int>(i));
    complete = [this](std::vector<double>& shepard, std::vector<double>& share,
                      coupling::SolidCouplingState& st) {
      parts_->complete_coupling(shepard, share, st.force, st.drag, st.pressure_force);
    };
  }
  coupling_->compute_forces(sp, fluid_->particles(), fluid_->active_wall_particles(), complete);
  // (Across ranks, the ghosts' reaction from their owners: their drift in the step takes it.)
  if (fparts_) fparts_->exchange_values(coupling_->fluid_acceleration_to_hand_over());
  fluid_->swap_external_acceleration(coupling_->fluid_acceleration_to_hand_over());
  // The interaction and its parts, kept with the particles (the frames show them).
  const coupling::SolidCouplingState& c = coupling_->state();
  for (std::size_t i = 0; i < sp.size(); ++i) {
    sp.f_ext[i] = c.force[i];
    sp.f_drag[i] = c.drag[i];
    sp.f_pressure[i] = c.pressure_force[i];
    sp.u_fluid[i] = c.fluid_velocity[i];
    sp.eps_fluid[i] = c.eps[i];
    sp.re_fluid[i] = c.reynolds[i];
  }
}

void Simulation::update_fluid_fraction() {
  coupling_->update_fluid_fraction(solids_->particles(), fluid_->particles(),
                                   fluid_->active_wall_particles());
  fluid_->swap_fluid_fraction(coupling_->fluid_fraction_to_hand_over());
  if (fparts_) fparts_->exchange_fraction(*fluid_);
}

long long Simulation::fluid_fraction_clamps() const {
  long long n = coupling_ ? coupling_->clamped_total() : -1;
  if (coupling_ && transport_) transport_->sum(&n, 1);
  return n;
}

double Simulation::lowest_fluid_fraction() const {
  double e = coupling_ ? coupling_->min_fluid_fraction_seen() : 1.0;
  if (coupling_ && transport_) transport_->min(&e, 1);
  return e;
}

void Simulation::step_solids_within(double dt) {
  // The DEM sub-cycles inside the fluid step with its own (smaller) step.
  const long long n =
      std::max<long long>(1, static_cast<long long>(std::ceil(dt / dem_dt_ - 1e-9)));
  const double h = dt / n;
  SolidSystem& s = *solids_;
  if (parts_) parts_->forget_next();  // (the forces on the solids are new)
  for (long long k = 1; k <= n; ++k) {
    if (!parts_) {
      s.step(h, time_ + k * h);
      continue;
    }
    parts_->before_step(s, h);
    const double t_step = wall_now();
    s.step(h, time_ + k * h);
    parts_->add_busy(wall_now() - t_step);
    no_removal_.assign(s.particles().size(), 0);
    parts_->after_step(s, no_removal_, false, h);
  }
  timings_.dem_substeps += n;
}

void Simulation::initialize(const RunOptions& options) {
  options_ = options;
  transport_ = options.transport;
  root_ = !transport_ || transport_->rank() == 0;
  if (!options.output_directory.empty()) out_dir_ = options.output_directory;
  if (options.end_time_override > 0.0) scene_.run.end_time = options.end_time_override;
  threads_ = threads_or_default(options.threads > 0 ? options.threads : scene_.run.threads);
  if (solids_) solids_->set_threads(threads_);
  if (fluid_) fluid_->set_threads(threads_);
  if (coupling_) coupling_->set_threads(threads_);
  wall_start_ = wall_now();
  cpu_start_ = cpu_now();
  dem_batch_stop_.keep = domain_;
  dem_batch_stop_.zones.clear();
  for (const auto& z : scene_.removal_zones) dem_batch_stop_.zones.push_back(z.box);
  log_.info("case " + scene_.name + " (" + scene_.source_path + ")");
  log_.info(dt_reason_);
  if (solids_)
    log_.info("contact model: normal " + scene_.contact.normal + ", tangential " +
              scene_.contact.tangential + ", rolling " + scene_.contact.rolling);
  else
    log_.info("no solid particles: no DEM");
  if (fluid_)
    log_.info("fluid: " + fluid_summary_);
  else
    log_.info("no fluid: a dry scene");
  if (coupling_)
    log_.info("coupling: " + coupling_summary_);
  else if (fluid_ && solids_)
    log_.info("coupling: off (coupling.enabled = false): fluid and solids do not interact");
  const io::Compression comp = io::compression_from_string(scene_.output.compression);
  if (fluid_ && !scene_.probes.empty()) {
    const UpAxis up = up_of(scene_.run);
    std::vector<sph::ProbePoint> points;
    for (const Probe& p : scene_.probes) {
      for (int a = 0; a < 3; ++a)
        if (!scene_.run.periodic[a] &&
            (p.position[a] < domain_.min[a] || p.position[a] > domain_.max[a])) {
          std::ostringstream m;
          m << "lies outside the run's domain [" << domain_.min.transpose() << "] .. ["
            << domain_.max.transpose() << "] m (run.domain, or the walls' box and its margin)";
          throw InputError(p.where.file.empty() ? scene_.source_path : p.where.file, p.where.line,
                           p.where.column, p.where.key + ".position", m.str());
        }
      sph::ProbePoint q;
      q.kind = p.kind == Probe::Kind::height ? sph::ProbePoint::Kind::height
                                             : sph::ProbePoint::Kind::pressure;
      q.position = p.position;
      // A height line reaches the top of the domain.
      const double top = std::max(up.height(domain_.min), up.height(domain_.max));
      q.top = std::max(0.0, top - up.height(p.position));
      points.push_back(q);
    }
    bool fixed = true;
    for (const auto& w : walls_) fixed = fixed && !w->moving();
    probes_ = std::make_unique<sph::Probes>(std::move(points), up, scene_.run.periodic,
                                            Vec3(domain_.max - domain_.min), fixed);
  }
  if (!options.restart_from.empty()) {
    read_checkpoint(options.restart_from);  // creates series_ with the earlier entries
    if (transport_) start_parts();
    if (options.write_output && root_) {
      truncate_table_after(out_dir_ + "/stats.csv", time_);
      truncate_table_after(out_dir_ + "/removed.csv", time_);
      if (fluid_) truncate_table_after(out_dir_ + "/fluid.csv", time_);
      if (probes_) truncate_table_after(out_dir_ + "/probes.csv", time_);
    }
    // The rows up to the checkpoint's time are in the table.
    probe_row_ =
        static_cast<long long>(std::floor((time_ + 0.5 * dt_) / scene_.output.probe_interval)) + 1;
    log_.info("restarted from " + options.restart_from + " at t = " + std::to_string(time_) +
              " s, step " + std::to_string(step_));
  } else {
    // Insert first: a region too small for its particles is an input error, reported before
    // anything is written.
    insert_due(0.0);
    if (options.write_output) {
      std::filesystem::create_directories(out_dir_);
      series_ = std::make_unique<io::VtkSeries>(out_dir_, scene_.name, comp,
                                                std::vector<io::SeriesEntry>{}, 1e300, root_);
      if (root_) start_tables(out_dir_);
    }
    if (solids_) solids_->compute_forces(dem_dt_);
    if (transport_) start_parts();
    if (coupling_) {
      // Solids that start in the water displace it: the lattice keeps its spacing and each
      // fluid particle's superficial density and mass take its fluid fraction, so the water
      // starts at rest around them.
      update_fluid_fraction();
      sph::FluidParticles& fl = fluid_->particles();
      for (std::size_t a = 0; a < fl.size(); ++a) {
        fl.rho[a] *= fl.eps[a];
        fl.mass[a] *= fl.eps[a];
      }
    }
    if (fluid_) fluid_->compute(0.0);
    if (fparts_) stop_asked_ = fparts_->exchange(*fluid_, false);  // (each rank its own)
    if (coupling_) couple_forces();
    next_output_ = 0.0;
    next_checkpoint_ = scene_.checkpoint.interval > 0 ? scene_.checkpoint.interval : 1e300;
    if (options.write_output) {
      write_frame();
      next_output_ = scene_.output.interval;
      if (probes_) {
        write_probe_row();
        probe_row_ = 1;
      }
    }
  }
  set_speed_limits();
  step_at_start_ = step_;
  resident_at_start_ = resident_bytes();
  initialized_ = true;
}

int Simulation::dem_batch_length(long long sort_interval) const {
  // Classes still being inserted: one step at a time (insert_due() looks at every step).
  for (std::size_t c = 0; c < scene_.classes.size(); ++c)
    if (inserted_[c] < scene_.classes[c].count) return 1;
  long long n = sort_interval - step_ % sort_interval;  // the next sort is at a multiple
  // The fewest steps k >= 1 after which (step_ + k) dt_ >= t, the driver's test for a due time.
  auto steps_to = [&](double t) {
    const double k0 = std::ceil(t / dt_) - static_cast<double>(step_);
    if (!(k0 < static_cast<double>(n))) return n;  // (also for an infinite t)
    long long k = std::max<long long>(1, static_cast<long long>(k0) - 1);
    while (k > 1 && (step_ + k - 1) * dt_ >= t) --k;
    while ((step_ + k) * dt_ < t) ++k;
    return k;
  };
  if (options_.write_output) n = std::min(n, steps_to(next_output_ - 0.5 * dt_));
  n = std::min(n, steps_to(next_checkpoint_ - 0.5 * dt_));
  n = std::min(n, steps_to(scene_.run.end_time - 0.5 * dt_));
  return static_cast<int>(std::max<long long>(1, n));
}

long long Simulation::advance_up_to(long long max_steps) {
  const long long step_before = step_;
  insert_due(time_);
  // Renumber particles in cell order on a fixed schedule (a restart then reproduces the order).
  constexpr long long kSortInterval = 500;
  if (solids_ && step_ % kSortInterval == 0) {
    if (parts_)
      parts_->sort_by_cell(*solids_);
    else
      solids_->sort_by_cell();
  }
  if (parts_ && !fluid_) {
    step_parts();  // (one step: the ranks exchange after each)
  } else if (!fluid_) {
    // The steps until the next thing the driver does between steps (a sort, an insertion, an
    // output or checkpoint time, the end), in one parallel region; it stops early after a step
    // whose particles must be removed or are unstable.
    const int n = static_cast<int>(
        std::min<long long>(std::max<long long>(1, max_steps), dem_batch_length(kSortInterval)));
    step_ += solids_->steps(dt_, step_, n, dem_batch_stop_);
    time_ = step_ * dt_;
  } else {
    step_fluid();
  }
  check_stability();
  apply_removal();
  if (probes_ && options_.write_output &&
      time_ >= probe_row_ * scene_.output.probe_interval - 0.5 * dt_) {
    write_probe_row();
    probe_row_ =
        static_cast<long long>(std::floor((time_ + 0.5 * dt_) / scene_.output.probe_interval)) + 1;
  }
  if (options_.write_output && time_ >= next_output_ - 0.5 * dt_) {
    write_frame();
    next_output_ = frame_ * scene_.output.interval;
  }
  if (time_ >= next_checkpoint_ - 0.5 * dt_) {
    // The next one first: the checkpoint stores it, so a restart does not write this one again.
    next_checkpoint_ += scene_.checkpoint.interval;
    if (options_.write_output) write_checkpoint();
  }
  return step_ - step_before;
}

void Simulation::finish() {
  collect_timings();
  if (fluid_) {
    std::ostringstream m;
    m << "fluid steps bound by: cfl " << timings_.bound_cfl << ", viscous "
      << timings_.bound_viscous << ", force " << timings_.bound_force << ", fixed "
      << timings_.bound_fixed
      << "; fluid particles removed (left the domain): " << fluid_->removed()
      << "; put back on the water side of a wall: " << fluid_->pushed_back();
    log_.info(m.str());
  }
  if (options_.write_output) write_run_json("finished");
}

void Simulation::step_fluid() {
  const FluidSettings& f = *scene_.fluid;
  if (f.time_step) {
    dt_ = *f.time_step;
    ++timings_.bound_fixed;
  } else {
    const sph::TimeStepLimits lim = fluid_->stable_time_step();
    dt_ = lim.dt;
    switch (lim.binding) {
      case sph::TimeStepLimits::Binding::cfl:
        ++timings_.bound_cfl;
        break;
      case sph::TimeStepLimits::Binding::viscous:
        ++timings_.bound_viscous;
        break;
      case sph::TimeStepLimits::Binding::force:
        ++timings_.bound_force;
        break;
    }
  }
  // Renumbered in cell order (and across ranks handed over) every kFluidSortInterval steps, and
  // before the bound of the drift since the last time would pass kDrift supports: from the
  // whole's largest speed and acceleration, the same at every rank and in a run as one process.
  constexpr long long kFluidSortInterval = 50;
  const std::array<double, 3> d = fluid_->step_diagnostics();
  const double drift = dt_ * (d[1] + 2.0 * dt_ * d[0]);
  if (step_ % kFluidSortInterval == 0 ||
      fluid_drift_ + drift > FluidParts::kDrift * fluid_->support_radius()) {
    if (fparts_)
      fparts_->hand_over(*fluid_);
    else
      fluid_->sort_by_cell();
    fluid_drift_ = 0.0;
  }
  fluid_drift_ += drift;
  const double t_new = time_ + dt_;
  const double t_busy = wall_now();
  if (coupling_) couple_forces();
  if (solids_) step_solids_within(dt_);
  // Across ranks, the solids that leave (after the fluid's step, as in a run as one process).
  if (parts_ && flag_owned_removals()) fparts_->raise_step_flag();
  fluid_->kick_drift(dt_, t_new);
  // The fluid fraction at the new positions of both phases, before the fluid's forces.
  if (coupling_) update_fluid_fraction();
  fluid_->compute_and_kick(dt_, t_new);
  ++step_;
  time_ = t_new;
  if (fparts_) {
    fparts_->add_busy(wall_now() - t_busy);
    stop_asked_ = fparts_->after_step(*fluid_, options_.stop && options_.stop->load());
    if (parts_ && fparts_->step_flag()) {
      parts_->remove_owned(*solids_, remove_flag_);
      count_removals_across_ranks();
    }
  }
}

const decomp::PartsInfo* Simulation::parts_info() const {
  if (parts_) return parts_.get();
  return fparts_.get();
}

std::vector<std::pair<const decomp::PartsInfo*, const char*>> Simulation::parts_by_phase() const {
  std::vector<std::pair<const decomp::PartsInfo*, const char*>> r;
  if (parts_) r.emplace_back(parts_.get(), "solids");
  if (fparts_) r.emplace_back(fparts_.get(), "fluid");
  return r;
}

RunStatus Simulation::run(const RunOptions& options) {
  initialize(options);
  const double end = scene_.run.end_time;
  double last_report = wall_now();
  const double run_start = last_report;
  while (time_ < end - 0.5 * dt_) {
    advance_up_to(kMaxBatch);
    // (Across ranks, every rank stops at the same step: one rank's signal stops them all; the
    // step's reduction carries it.)
    const bool stop = transport_ ? stop_asked_ : options.stop && options.stop->load();
    if (stop) {
      const std::string path = write_checkpoint();
      log_.info("stopped at t = " + std::to_string(time_) + " s; checkpoint " + path);
      collect_timings();
      if (options_.write_output) write_run_json("interrupted");
      return RunStatus::interrupted;
    }
    if (options.progress) {
      const double w = wall_now();
      if (w - last_report >= options.progress_interval) {
        last_report = w;
        Progress pr;
        pr.time = time_;
        pr.end_time = end;
        pr.step = step_;
        pr.steps_per_second = (step_ - step_at_start_) / std::max(w - run_start, 1e-9);
        pr.eta_seconds = (end - time_) / dt_ / std::max(pr.steps_per_second, 1e-9);
        pr.particles =
            (solids_ ? solids_->particles().size() : 0) + (fluid_ ? fluid_->particles().size() : 0);
        options.progress(pr);
      }
    }
  }
  if (options_.write_output) write_checkpoint();  // the final state, restartable
  finish();
  return RunStatus::finished;
}

}  // namespace wetsep
