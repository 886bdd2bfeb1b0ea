// The stability monitor: the speed limits of each phase, the check after every step, the stop.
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
#include "wetsep/solver/run_support.hpp"
#include "wetsep/sph/fluid_system.hpp"

namespace wetsep {

void Simulation::set_speed_limits() {
  std::ostringstream why;
  why << std::setprecision(3);
  if (scene_.run.max_speed) {
    speed_limit_solids_ = speed_limit_fluid_ = *scene_.run.max_speed;
    why << "stability monitor: stops at " << *scene_.run.max_speed << " m/s (run.max_speed)";
  } else {
    // Nothing in these scenes moves much faster than free fall over the whole scene plus the
    // fastest wall surface plus the insertion speed: ten times that is a runaway.
    const double fall = std::sqrt(2.0 * scene_.run.gravity.norm() * domain_.size().norm());
    double wall = 0.0;
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const WallMotion& m = scene_.walls[k].motion;
      if (m.kind == WallMotion::Kind::rotation) {
        double rmax = 0.0;
        for (const auto& v : walls_[k]->reference_mesh().vertices)
          rmax = std::max(rmax, (v - m.center).norm());
        wall = std::max(wall, std::abs(m.omega) * rmax);
      } else if (m.kind == WallMotion::Kind::translation) {
        wall = std::max(wall, m.velocity.norm());
      }
    }
    double inserted = 0.0;
    for (const auto& c : scene_.classes) inserted = std::max(inserted, c.insertion.velocity.norm());
    speed_limit_solids_ = 10.0 * std::max(fall + wall + inserted, 1.0);
    why << "stability monitor: stops at non-finite values";
    if (solids_)
      why << ", solids faster than " << speed_limit_solids_ << " m/s (10 x (free fall " << fall
          << " + wall " << wall << " + insertion " << inserted << " m/s))";
    if (fluid_) {
      // A weakly compressible fluid moving at the speed of sound has left the model's range.
      speed_limit_fluid_ = fluid_->params().eos.c0;
      why << ", fluid faster than c0 = " << speed_limit_fluid_ << " m/s";
    }
  }
  if (solids_) solids_->set_speed_limit(speed_limit_solids_);
  speed_limit_reason_ = why.str();
  log_.info(speed_limit_reason_);
}

void Simulation::check_stability() {
  // A cheap parallel pass; the offender is looked for only when something is wrong.
  bool bad = false;
  if (solids_) {
    // The DEM step counted them already in its last pass over the particles (the same test).
    solids_summary_ = solids_->take_step_summary();
    if (solids_summary_.n != solids_->particles().size()) solids_summary_.valid = false;
  }
  if (solids_ && solids_summary_.valid) {
    bad = solids_summary_.n_bad > 0;
  } else if (solids_) {
    const SolidParticles& p = solids_->particles();
    const int n = static_cast<int>(p.size());
    const double lim2 = speed_limit_solids_ * speed_limit_solids_;
    // Without branches: a sum with a non-finite term is not finite (t - t is then NaN).
    int n_bad = 0;
#pragma omp parallel for num_threads(threads_) reduction(+ : n_bad) if (n > 2000)
    for (int i = 0; i < n; ++i) {
      const double t = p.x[i].sum() + p.v[i].sum() + p.omega[i].sum();
      n_bad += !(p.v[i].squaredNorm() <= lim2) | !(t - t == 0.0);
    }
    bad = n_bad > 0;
  }
  if (fluid_) {
    const sph::FluidParticles& p = fluid_->particles();
    const int n = static_cast<int>(p.size());
    const double lim2 = speed_limit_fluid_ * speed_limit_fluid_;
#pragma omp parallel for num_threads(threads_) reduction(|| : bad) if (n > 2000)
    for (int i = 0; i < n; ++i)
      bad = bad || !(p.v[i].squaredNorm() <= lim2) || !std::isfinite(p.x[i].sum()) ||
            !(std::isfinite(p.rho[i]) && p.rho[i] > 0.0);
    bad = bad || fluid_->first_non_finite().has_value();
  }
  if (!bad) return;

  auto vec = [](const Vec3& x) {
    std::ostringstream o;
    o << std::setprecision(5) << "(" << x[0] << ", " << x[1] << ", " << x[2] << ")";
    return o.str();
  };
  auto num = [](double v) {
    std::ostringstream o;
    o << std::setprecision(4) << v;
    return o.str();
  };
  if (solids_) {
    const SolidParticles& p = solids_->particles();
    const double lim = speed_limit_solids_;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::string who = "solid particle " + std::to_string(p.id[i]) + " (class '" +
                              scene_.classes[p.cls[i]].name + "')";
      if (!std::isfinite(p.x[i].sum()))
        stop_unstable("the position of " + who + " is not finite: " + vec(p.x[i]));
      if (!std::isfinite(p.v[i].sum()))
        stop_unstable("the velocity of " + who + " is not finite: " + vec(p.v[i]) + " at " +
                      vec(p.x[i]) + " m");
      if (!std::isfinite(p.omega[i].sum()))
        stop_unstable("the angular velocity of " + who + " is not finite: " + vec(p.omega[i]) +
                      " at " + vec(p.x[i]) + " m");
      if (p.v[i].norm() > lim)
        stop_unstable("the speed of " + who + " is " + num(p.v[i].norm()) + " m/s at " +
                      vec(p.x[i]) + " m, above the limit " + num(lim) + " m/s (run.max_speed)");
    }
  }
  if (fluid_) {
    if (const auto& nf = fluid_->first_non_finite())
      stop_unstable("the " + nf->quantity + " of fluid particle " + std::to_string(nf->id) +
                    (nf->quantity == "density" ? " became non-positive or non-finite"
                                               : " became non-finite") +
                    " in the drift (position " + vec(nf->x) + ", velocity " + vec(nf->v) +
                    ", density " + num(nf->rho) + ")");
    const sph::FluidParticles& p = fluid_->particles();
    const double lim = speed_limit_fluid_;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::string who = "fluid particle " + std::to_string(p.id[i]);
      if (!std::isfinite(p.x[i].sum()))
        stop_unstable("the position of " + who + " is not finite: " + vec(p.x[i]));
      if (!std::isfinite(p.v[i].sum()))
        stop_unstable("the velocity of " + who + " is not finite: " + vec(p.v[i]) + " at " +
                      vec(p.x[i]) + " m");
      if (!(std::isfinite(p.rho[i]) && p.rho[i] > 0.0))
        stop_unstable("the density of " + who + " is " + num(p.rho[i]) + " kg/m^3 at " +
                      vec(p.x[i]) + " m");
      if (p.v[i].norm() > lim)
        stop_unstable("the speed of " + who + " is " + num(p.v[i].norm()) + " m/s at " +
                      vec(p.x[i]) + " m, above the limit " + num(lim) +
                      " m/s (run.max_speed; default c0)");
    }
  }
}

void Simulation::stop_unstable(const std::string& what) {
  std::ostringstream m;
  m << "unstable at t = " << std::setprecision(6) << time_ << " s (step " << step_ << ", time step "
    << std::setprecision(4) << dt_ << " s): " << what;
  std::string msg = m.str();
  // (In a run across ranks the others do not know: writing would wait for them. The error
  // stops every rank; the interval checkpoints hold the last good states.)
  if (options_.write_output && !transport_) {
    // The state as it is, for a look in ParaView, and a checkpoint of it beside (not instead of)
    // the interval checkpoints, which hold the last good states; a restart refuses this one.
    try {
      write_frame();
      msg += "; last frame written";
    } catch (const std::exception& e) {
      msg += std::string("; the last frame could not be written: ") + e.what();
    }
    try {
      std::ostringstream name;
      name << out_dir_ << "/checkpoints/unstable_step_" << std::setw(9) << std::setfill('0')
           << step_ << ".ckpt";
      unstable_reason_ = m.str();
      msg += ", checkpoint " + write_checkpoint(name.str());
    } catch (const std::exception& e) {
      msg += std::string("; the checkpoint could not be written: ") + e.what();
    }
    try {
      collect_timings();
      write_run_json("unstable", msg);
    } catch (const std::exception& e) {
      msg += std::string("; run.json could not be written: ") + e.what();
    }
  }
  throw InstabilityError(msg);
}

}  // namespace wetsep
