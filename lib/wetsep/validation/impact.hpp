// A sphere's elastic normal impact on a rigid plane against the analytic Hertz values of
// hertz_impact_analytic.csv (Chung & Ooi 2011, test 2, and the project's 4 mm spheres): the
// largest overlap, the largest force, the contact time and the rebound speed, at a chosen time
// step. Used by the Chung & Ooi tests and by `wetsep bench --suite`.
#pragma once

#include <cstddef>
#include <string>

namespace wetsep::validation {

struct HertzCase {
  std::string name;
  double radius = 0.0, density = 0.0, young_modulus = 0.0, poisson_ratio = 0.0, speed = 0.0;
  double max_overlap = 0.0, max_force = 0.0, contact_time = 0.0, rayleigh_time = 0.0;
};

// The row `name` (column `case`) of hertz_impact_analytic.csv; wetsep::Error if there is none.
HertzCase read_hertz_case(const std::string& path, const std::string& name);

struct ImpactResult {
  double max_overlap = 0.0, max_force = 0.0, contact_time = 0.0, rebound_speed = 0.0;
  long long steps = 0;           // from release to the end of the contact
  std::size_t memory_bytes = 0;  // the solid system's arrays
  double step_seconds = 0.0;     // CPU time of the stepping (set-up not included)
  // contact_time: from the overlap's zero crossings, interpolated between steps.
  // Relative errors against the case's analytic values (rebound against the impact speed).
  double overlap_error = 0.0, force_error = 0.0, time_error = 0.0, rebound_error = 0.0;
};

// The sphere released just above the plane z = 0 at the case's speed, frictionless, no damping,
// no gravity, stepped with time step `dt` until the contact has ended (on the calling thread).
ImpactResult sphere_plane_impact(const HertzCase& c, double dt);

}  // namespace wetsep::validation
