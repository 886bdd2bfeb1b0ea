// The single-sphere settling validation (cases/validation/settling_sphere.toml) as the test and
// `wetsep bench --settling` run it: the scene at a chosen density, spacing and averaging length,
// the sphere's velocity history, its plateau and the time to reach a fraction of it, and the
// Di Felice reference (terminal_velocity_difelice.csv).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "wetsep/scene/scene.hpp"

namespace wetsep {
class Simulation;
}

namespace wetsep::validation {

struct TerminalReference {
  double v_t = 0.0;             // m/s, magnitude
  double t95 = 0.0, t99 = 0.0;  // s, from rest, without added mass
  bool sinks = true;
};
// The row of `rho_p` in terminal_velocity_difelice.csv; wetsep::Error if absent.
TerminalReference read_terminal_velocity(const std::string& path, double rho_p);

struct SettlingOptions {
  double density = 1200.0;                 // of the sphere
  double spacing = 0.004;                  // fluid dx; the period must be a multiple of it
  std::optional<double> averaging_length;  // h_c (default: the case's)
  double period = 0.048;                   // lateral period of the column
  double end_time = 0.5;
  std::optional<double> start_z;  // height of the sphere's centre at release (default below)
};
// Adapt the settling_sphere scene: the sphere starts at rest on the column's axis, 20 mm below
// the surface if it sinks, 30 mm above the floor if it rises.
void configure_settling(Scene& scene, const SettlingOptions& o);

struct SettlingHistory {
  std::vector<double> t, v;  // vertical velocity of the sphere after every step
  std::vector<double> z;
  long long steps = 0;
  double wall_seconds = 0.0;
  std::size_t fluid_particles = 0;
};
// Advance an initialised simulation to `end_time`, recording the sphere (particle 0).
SettlingHistory record_settling(Simulation& sim, double end_time);

// Mean velocity over [t0, t1].
double plateau_velocity(const SettlingHistory& h, double t0, double t1);
// First time |v| reaches `fraction` of |v_ref| (linear interpolation); negative if never.
double time_to_fraction(const SettlingHistory& h, double v_ref, double fraction);

}  // namespace wetsep::validation
