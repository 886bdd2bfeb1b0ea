#include "wetsep/validation/impact.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>

#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_system.hpp"
#include "wetsep/validation/plane_wall.hpp"

namespace wetsep::validation {

HertzCase read_hertz_case(const std::string& path, const std::string& name) {
  const analysis::ReferenceTable t = analysis::read_reference_table(path);
  const std::size_t r = t.find("case", name);
  HertzCase c;
  c.name = name;
  c.radius = t.number(r, "R_m");
  c.density = t.number(r, "rho_kg_m3");
  c.young_modulus = t.number(r, "E_Pa");
  c.poisson_ratio = t.number(r, "nu");
  c.speed = t.number(r, "v_rel_m_s");
  c.max_overlap = t.number(r, "delta_max_m");
  c.max_force = t.number(r, "F_max_N");
  c.contact_time = t.number(r, "t_contact_s");
  c.rayleigh_time = t.number(r, "dt_Rayleigh_s");
  return c;
}

ImpactResult sphere_plane_impact(const HertzCase& c, double dt) {
  if (!(dt > 0.0)) throw Error("impact: the time step must be positive");
  Material sphere, wall;
  sphere.name = "sphere";
  sphere.young_modulus = c.young_modulus;
  sphere.poisson_ratio = c.poisson_ratio;
  sphere.restitution = 1.0;
  wall = sphere;
  wall.name = "rigid";
  wall.young_modulus = 1e40;
  ContactModel model;
  model.tangential = "none";
  const double R = c.radius, half = 20 * R;
  SolidSystem sys(model, {sphere, wall}, {}, Vec3::Zero(),
                  Box{Vec3::Constant(-2 * half), Vec3::Constant(2 * half)});
  add_square_floor(sys, "plane", half, 1);
  sys.set_max_diameter(2 * R);
  sys.particles().add(0, 0, 0, R, c.density, Vec3(0, 0, R * (1 + 1e-6)), Vec3(0, 0, -c.speed));
  sys.sync_sizes();
  timespec t0{}, t1{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
  sys.compute_forces(dt);
  ImpactResult out;
  const auto& p = sys.particles();
  const long long max_steps = static_cast<long long>(100 * c.contact_time / dt) + 1000;
  // The contact's start and end fall between steps: interpolate the overlap's zero crossings.
  double t = 0.0, prev_overlap = R - p.x[0].z(), t_start = -1.0, t_end = -1.0;
  for (long long s = 0; s < max_steps && t_end < 0.0; ++s) {
    sys.step(dt, t += dt);
    ++out.steps;
    const double overlap = R - p.x[0].z();
    if (p.contacts[0] > 0) {
      if (t_start < 0.0) t_start = t - dt * overlap / (overlap - prev_overlap);
      out.max_overlap = std::max(out.max_overlap, overlap);
      out.max_force = std::max(out.max_force, p.force[0].norm());
    } else if (t_start >= 0.0) {
      t_end = t - dt * overlap / (overlap - prev_overlap);
    }
    prev_overlap = overlap;
  }
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
  out.step_seconds = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  if (t_start < 0.0) throw Error("impact: the sphere never touched the plane");
  if (t_end < 0.0) throw Error("impact: the contact did not end");
  out.contact_time = t_end - t_start;
  out.rebound_speed = p.v[0].z();
  out.memory_bytes = sys.memory_bytes();
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  out.overlap_error = rel(out.max_overlap, c.max_overlap);
  out.force_error = rel(out.max_force, c.max_force);
  out.time_error = rel(out.contact_time, c.contact_time);
  out.rebound_error = rel(out.rebound_speed, c.speed);
  return out;
}

}  // namespace wetsep::validation
