// Spheres against the rotating drum with lifters of cases/drum_separation.toml (geometry/drum.stl,
// the tessellated geometry/drum.step): a sphere on the drum wall is carried with it without
// slipping, a sphere on a lifter is lifted until the lifter face tilts past its friction angle,
// the lifter's edges give one contact of the right force (no spike), and a charge of spheres in
// the fast-turning drum never passes through a lifter or the wall.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "support/dem_driver.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/wall_sampling.hpp"

using namespace wetsep;
using namespace wetsep::test;

namespace {

constexpr double kR = 0.002, kRho = 1200.0, kE = 1e7, kNu = 0.3, kG = 9.81;
constexpr double kDrumR = 0.1, kLifterH = 0.012, kLifterW = 0.006, kDepth = 0.05;

TriMesh drum(double rotate_deg = 0.0) {
  TriMesh m = read_mesh_file_merged(std::string(WETSEP_SOURCE_DIR) + "/geometry/drum.stl");
  if (rotate_deg != 0.0)
    transform_mesh(m, 1.0, Vec3::UnitY(), rotate_deg * kPi / 180.0, Vec3::Zero());
  m.name = "drum";
  return m;
}

WallMotion spin(double omega, double ramp) {
  WallMotion w;
  w.kind = WallMotion::Kind::rotation;
  w.axis = Vec3::UnitY();
  w.center = Vec3::Zero();
  w.omega = omega;
  w.ramp_time = ramp;
  return w;
}

// Angle turned by a wall ramped linearly to omega over `ramp`.
double turned(double omega, double ramp, double t) {
  return t < ramp ? 0.5 * omega * t * t / ramp : omega * (t - 0.5 * ramp);
}

// Angle of a point from the bottom of the drum, positive towards -x (where omega > 0 about +y
// carries the bottom of the wall).
double angle_from_bottom(const Vec3& x) {
  return std::atan2(-x.x(), -x.z());
}

std::unique_ptr<SolidSystem> system_with(double mu, double mu_r, const Vec3& g) {
  DemSetup s;
  s.model.rolling = mu_r > 0 ? "constant_torque" : "none";
  s.materials = {material("p", kE, kNu, 0.3, mu, mu_r), material("w", kE, kNu, 0.3, mu, mu_r)};
  s.gravity = g;
  s.domain = {Vec3(-0.12, -0.04, -0.12), Vec3(0.12, 0.04, 0.12)};
  return make_system(s);
}

}  // namespace

TEST(DrumWalls, SphereOnTheWallMovesWithIt) {
  // Lifters turned to +-45 and +-135 degrees: the sphere sits on the bare wall at the bottom.
  // Friction 1.0 (no slip) and rolling resistance 0.2: carried up to tan(theta) = 0.2.
  const double omega = 0.5, ramp = 0.3, mu_r = 0.2;
  auto sys = system_with(1.0, mu_r, Vec3(0, 0, -kG));
  add_wall(*sys, drum(45.0), 1, spin(omega, ramp));
  sys->set_max_diameter(2 * kR);
  sys->particles().add(0, 0, 0, kR, kRho, Vec3(0, 0, -kDrumR + kR), Vec3::Zero());
  sys->sync_sizes();
  const double dt = 0.1 * rayleigh_time(kR, kRho, kE, kNu);
  sys->compute_forces(dt);
  const auto& p = sys->particles();
  double t = 0.0, max_slip = 0.0, sum = 0.0, sum_slip = 0.0;
  long n = 0;
  while (t < 1.9) {  // the next lifter arrives at 2.1 s
    sys->step(dt, t += dt);
    if (t < 1.0) continue;
    const Vec3 x = p.x[0];
    const Vec3 n_wall = Vec3(x.x(), 0, x.z()).normalized();  // centre to contact
    const Vec3 v_contact = p.v[0] + p.omega[0].cross(kR * n_wall);
    const Vec3 v_wall = Vec3(0, omega, 0).cross(x + kR * n_wall);
    const double slip = (v_contact - v_wall).norm() / v_wall.norm();
    max_slip = std::max(max_slip, slip);
    sum_slip += slip;
    sum += angle_from_bottom(x);
    ++n;
  }
  const double mean_deg = sum / n * 180.0 / kPi, expect = std::atan(mu_r) * 180.0 / kPi;
  std::printf(
      "[drum] sphere on the wall: slip %.2e of the wall speed on average (at most %.2e, "
      "crossing facet edges), carried to %.2f deg (tan = mu_r: %.2f deg)\n",
      sum_slip / n, max_slip, mean_deg, expect);
  EXPECT_LT(sum_slip / n, 0.03);
  EXPECT_NEAR(mean_deg, expect, 2.0);
}

TEST(DrumWalls, SphereOnALifterSlidesOffAtItsFrictionAngle) {
  // A sphere in the corner of the bottom lifter's leading face and the wall, friction 0.4, rolling
  // resistance 1.0 (it slides before it rolls). The lifter face is radial, so it tilts by
  // (lifter angle - 90 deg): the sphere slides off when that tilt passes atan(0.4) = 21.8 deg
  // (+0.6 deg for the centrifugal push at 1 rad/s).
  const double omega = 1.0, ramp = 0.2, mu = 0.4;
  auto sys = system_with(mu, 1.0, Vec3(0, 0, -kG));
  add_wall(*sys, drum(), 1, spin(omega, ramp));
  sys->set_max_diameter(2 * kR);
  // Just clear of the faceted wall (its facets lie up to 0.1 mm inside the circle); it settles.
  const Vec3 start(-0.5 * kLifterW - kR - 1e-5, 0.0,
                   -std::sqrt(std::pow(kDrumR - kR - 2e-4, 2) - std::pow(0.5 * kLifterW + kR, 2)));
  sys->particles().add(0, 0, 0, kR, kRho, start, Vec3::Zero());
  sys->sync_sizes();
  const double dt = 0.1 * rayleigh_time(kR, kRho, kE, kNu);
  sys->compute_forces(dt);
  const auto& p = sys->particles();
  double t = 0.0, left_at = -1.0, max_lag = 0.0, rho_carried = 0.0;
  while (t < 3.0 && left_at < 0.0) {
    sys->step(dt, t += dt);
    const double lifter = turned(omega, ramp, t);
    const Vec3 x = p.x[0];
    const double rho = std::hypot(x.x(), x.z());
    // Carried: the sphere stays at the lifter (its angle a little behind the lifter's centre).
    if (lifter > 0.5 && lifter < 1.5)
      max_lag = std::max(max_lag, std::abs(angle_from_bottom(x) - lifter));
    // Where it sits in the corner once carried; it has left when it is 0.5 mm nearer the axis.
    if (lifter < 1.0) rho_carried = rho;
    if (lifter > 1.2 && rho < rho_carried - 0.5e-3) left_at = lifter;
  }
  const double expect = 90.0 + std::atan(mu) * 180.0 / kPi;
  std::printf(
      "[drum] sphere on a lifter: carried within %.2f deg of it, left it at %.1f deg "
      "(friction angle reached at %.1f deg)\n",
      max_lag * 180.0 / kPi, left_at * 180.0 / kPi, expect);
  ASSERT_GT(left_at, 0.0) << "the sphere never left the lifter";
  EXPECT_LT(max_lag * 180.0 / kPi, 4.0);
  EXPECT_GT(left_at * 180.0 / kPi, expect - 3.0);
  EXPECT_LT(left_at * 180.0 / kPi, expect + 8.0);
}

TEST(DrumWalls, LifterEdgeGivesOneContactWithoutSpike) {
  // A sphere held at a fixed overlap delta from the bottom lifter, swept from over its top face
  // (normal +z) around the top edge to its side face (normal -x), and along the top face across
  // the triangles' diagonal: one contact everywhere, of the Hertz force of delta.
  auto sys = system_with(0.5, 0.0, Vec3::Zero());
  add_wall(*sys, drum(), 1);
  sys->set_max_diameter(2 * kR);
  sys->particles().add(0, 0, 0, kR, kRho, Vec3(0, 0, 0), Vec3::Zero());
  sys->sync_sizes();
  const double delta = 1e-4, dt = 1e-6;
  const double e_star = kE / (2.0 * (1.0 - kNu * kNu));
  const double f_hertz = 4.0 / 3.0 * e_star * std::sqrt(kR) * std::pow(delta, 1.5);
  auto& p = const_cast<SolidParticles&>(sys->particles());
  const Vec3 edge(-0.5 * kLifterW, 0.0, -(kDrumR - kLifterH));
  double fmin = 1e30, fmax = 0.0;
  int max_contacts = 0;
  auto probe = [&](const Vec3& c) {
    p.x[0] = c;
    p.v[0].setZero();
    p.omega[0].setZero();
    sys->invalidate_neighbors();
    sys->compute_forces(dt);
    const double f = p.force[0].norm();
    fmin = std::min(fmin, f);
    fmax = std::max(fmax, f);
    max_contacts = std::max(max_contacts, p.contacts[0]);
  };
  for (int k = 0; k <= 90; ++k) {
    const double phi = k * kPi / 180.0;
    probe(edge + (kR - delta) * Vec3(-std::sin(phi), 0.0, std::cos(phi)));
  }
  for (int k = 0; k <= 40; ++k)
    probe(Vec3(0.0, -0.02 + 0.001 * k, -(kDrumR - kLifterH) + kR - delta));
  std::printf(
      "[drum] lifter edge sweep: force %.5f .. %.5f N (Hertz %.5f N), at most %d "
      "contact(s)\n",
      fmin, fmax, f_hertz, max_contacts);
  EXPECT_EQ(max_contacts, 1);
  EXPECT_NEAR(fmax / f_hertz, 1.0, 0.01);
  EXPECT_NEAR(fmin / f_hertz, 1.0, 0.01);
}

TEST(DrumWalls, ChargeInAFastDrumNeverPassesThroughALifter) {
  // 300 spheres in the drum turning at 3 rad/s for 1.5 s (the lifters sweep through them four
  // times a second): every sphere stays inside the water's domain, clear of the lifters, its
  // overlap with the wall small.
  const double omega = 3.0, ramp = 0.2;
  auto sys = system_with(0.5, 0.0, Vec3(0, 0, -kG));
  TriMesh mesh = drum();
  add_wall(*sys, mesh, 1, spin(omega, ramp));
  sys->set_max_diameter(2 * kR);
  int n = 0;
  for (int k = 0; k < 6 && n < 300; ++k)
    for (int j = 0; j < 10 && n < 300; ++j)
      for (int i = 0; i < 10 && n < 300; ++i)
        sys->particles().add(n++, 0, 0, kR, kRho,
                             Vec3(-0.0225 + 0.005 * i, -0.0225 + 0.005 * j, -0.08 + 0.005 * k),
                             Vec3::Zero());
  sys->sync_sizes();
  // Inside the drum <=> on the side the normals do not point to (they point out of the water).
  TriMesh inward = mesh;
  flip_normals(inward);
  const MeshTree tree(inward);
  const SignedDistance sd(inward, tree);
  const double dt = 0.2 * rayleigh_time(kR, kRho, kE, kNu);
  sys->compute_forces(dt);
  const auto& p = sys->particles();
  double t = 0.0, min_clear = 1e30, vmax = 0.0;
  long step = 0;
  while (t < 1.5) {
    sys->step(dt, t += dt);
    if (++step % 50) continue;
    for (std::size_t i = 0; i < p.size(); ++i) {
      min_clear = std::min(min_clear, sd(sys->wall_pose(0).to_reference(p.x[i])) / kR);
      vmax = std::max(vmax, p.v[i].norm());
    }
  }
  std::printf(
      "[drum] 300 spheres, 3 rad/s, 1.5 s: %zu left, closest centre %.3f r from the wall "
      "(inside), fastest %.3f m/s\n",
      p.size(), min_clear, vmax);
  EXPECT_EQ(p.size(), 300u);
  EXPECT_GT(min_clear, 0.9);  // overlap under 10 % of the radius
  // No sphere shot out by a contact spike: none faster than a fall across the drum plus the
  // lifter tip's speed.
  EXPECT_LT(vmax, std::sqrt(2.0 * kG * 2.0 * kDrumR) + omega * kDrumR);
}
