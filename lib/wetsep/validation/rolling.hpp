// A sphere rolling on a flat floor under gravity, slowed by rolling resistance only: with the
// constant-torque model (M = mu_r R F_n against the rolling) it rolls without slipping at the
// constant deceleration a = 5/7 mu_r g (the floor's friction force and the torque together
// against the inertia m + I/R^2 = 7/5 m), so it stops after t = v0/a at the distance
// s = 7 v0^2 / (10 mu_r g). Used by the rolling-resistance test and by `wetsep bench --suite
// terms`.
#pragma once

#include <cstddef>
#include <string>

namespace wetsep::validation {

struct RollingCase {
  double radius = 0.002, density = 1200.0, young_modulus = 1e7, poisson_ratio = 0.3;
  double friction = 0.5;          // sliding friction: enough to roll without slipping (> 5/7 mu_r)
  double rolling_friction = 0.1;  // mu_r of the constant-torque model
  std::string rolling = "constant_torque";  // or "none"
  double speed = 0.1;                       // m/s, the initial rolling speed
  double gravity = 9.81;                    // m/s^2
};

struct RollingResult {
  double distance = 0.0;    // m, from the release to where the sphere is at the end
  double stop_time = -1.0;  // s, when its speed first fell below 0.1 % of the initial; -1: never
  double slip = 0.0;        // largest |v - omega x R| at the contact point over the run, m/s
  double analytic_distance = 0.0, analytic_time = 0.0;  // 7 v0^2 / (10 mu_r g), 7 v0 / (5 mu_r g)
  // Relative errors; the time against the analytic time of 0.1 % of v0; 1 if it never stopped.
  double distance_error = 0.0, time_error = 0.0;
  long long steps = 0;
  std::size_t memory_bytes = 0;  // the solid system's arrays
  double step_seconds = 0.0;     // CPU time of the stepping
};

// The sphere is placed at its static Hertz overlap on the plane z = 0, rolling along x at
// `speed` with the matching spin, and stepped with time step `dt` (on the calling thread) until
// 1.5 times the analytic stopping time (the same time as for rolling = "none").
RollingResult sphere_rolling_on_plane(const RollingCase& c, double dt);

}  // namespace wetsep::validation
