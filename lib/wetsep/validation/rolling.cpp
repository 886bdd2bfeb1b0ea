#include "wetsep/validation/rolling.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>

#include "wetsep/core/error.hpp"
#include "wetsep/dem/solid_system.hpp"
#include "wetsep/validation/plane_wall.hpp"

namespace wetsep::validation {

RollingResult sphere_rolling_on_plane(const RollingCase& c, double dt) {
  if (!(dt > 0.0)) throw Error("rolling: the time step must be positive");
  if (!(c.rolling_friction > 0.0)) throw Error("rolling: rolling_friction must be positive");
  if (c.friction <= 5.0 / 7.0 * c.rolling_friction)
    throw Error("rolling: the sliding friction is too small for rolling without slipping");
  RollingResult out;
  const double decel = 5.0 / 7.0 * c.rolling_friction * c.gravity;
  out.analytic_time = c.speed / decel;
  out.analytic_distance = 0.5 * c.speed * c.speed / decel;

  Material sphere;
  sphere.name = "sphere";
  sphere.young_modulus = c.young_modulus;
  sphere.poisson_ratio = c.poisson_ratio;
  sphere.restitution = 0.5;
  sphere.friction = c.friction;
  sphere.rolling_friction = c.rolling_friction;
  Material floor = sphere;
  floor.name = "floor";
  floor.young_modulus = 1e40;  // rigid
  ContactModel model;
  model.rolling = c.rolling;
  const double R = c.radius;
  const double reach = 2.0 * c.speed * out.analytic_time + 20 * R;
  SolidSystem sys(model, {sphere, floor}, {}, Vec3(0, 0, -c.gravity),
                  Box{Vec3(-reach, -reach, -reach), Vec3(reach, reach, reach)});
  add_square_floor(sys, "floor", reach, 1);
  sys.set_max_diameter(2 * R);
  // The static Hertz overlap under the sphere's weight: m g = 4/3 E* sqrt(R) delta^1.5.
  const double m = c.density * 4.0 / 3.0 * kPi * R * R * R;
  const double e_star = c.young_modulus / (1.0 - c.poisson_ratio * c.poisson_ratio);
  const double delta = std::pow(m * c.gravity / (4.0 / 3.0 * e_star * std::sqrt(R)), 2.0 / 3.0);
  sys.particles().add(0, 0, 0, R, c.density, Vec3(0, 0, R - delta), Vec3(c.speed, 0, 0));
  auto& p = sys.particles();
  p.omega[0] = Vec3(0, c.speed / R, 0);  // rolling: the contact point at rest
  sys.sync_sizes();

  timespec t0{}, t1{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
  sys.compute_forces(dt);
  const double x0 = p.x[0].x(), t_end = 1.5 * out.analytic_time;
  double t = 0.0, v_prev = c.speed;
  const double v_stop = 1e-3 * c.speed;
  while (t < t_end) {
    sys.step(dt, t += dt);
    ++out.steps;
    const Vec3 contact_velocity = p.v[0] + p.omega[0].cross(Vec3(0, 0, -R));
    out.slip = std::max(out.slip, contact_velocity.norm());
    const double v = p.v[0].x();
    if (out.stop_time < 0.0 && v < v_stop)
      out.stop_time = t - dt * (v_stop - v) / (v_prev - v);  // interpolated
    v_prev = v;
  }
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
  out.step_seconds = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  if (!std::isfinite(p.x[0].x())) throw Error("rolling: the sphere's position is not finite");
  out.distance = p.x[0].x() - x0;
  out.memory_bytes = sys.memory_bytes();
  out.distance_error = std::abs(out.distance - out.analytic_distance) / out.analytic_distance;
  // Against the analytic time at which the speed is 0.1 % of v0.
  out.time_error =
      out.stop_time < 0.0
          ? 1.0
          : std::abs(out.stop_time - (1.0 - 1e-3) * out.analytic_time) / out.analytic_time;
  return out;
}

}  // namespace wetsep::validation
