// Spheres against mesh walls: one contact per surface patch (faces, shared edges and vertices of
// a flat floor, a convex edge), the Hertz static overlap, and friction carrying a sphere with a
// rotating cylinder. Each test prints the error it measured.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/dem_driver.hpp"

using namespace wetsep;
using namespace wetsep::test;

namespace {

constexpr double kR = 0.002, kRho = 1200.0, kE = 1e7, kNu = 0.3, kG = 9.81;

// Hertz static overlap of a sphere of the same material as the wall under its weight.
double static_overlap() {
  const double m = kRho * 4.0 / 3.0 * kPi * kR * kR * kR;
  const double e_star = kE / (2.0 * (1.0 - kNu * kNu));
  const double kn = 4.0 / 3.0 * e_star * std::sqrt(kR);
  return std::pow(m * kG / kn, 2.0 / 3.0);
}

struct Rest {
  Vec3 x;
  int contacts;
  double overlap_from_z;
};

// Let a sphere settle on `mesh` from rest just touching it; return the final state.
Rest settle(TriMesh mesh, const Vec3& start, double seconds = 0.15,
            const Vec3& gravity = Vec3(0, 0, -kG)) {
  DemSetup s;
  s.materials = {material("p", kE, kNu, 0.3, 0.5), material("w", kE, kNu, 0.3, 0.5)};
  s.gravity = gravity;
  s.domain = {Vec3(-0.06, -0.06, -0.06), Vec3(0.06, 0.06, 0.1)};
  auto sys = make_system(s);
  add_wall(*sys, std::move(mesh), 1);
  sys->set_max_diameter(2 * kR);
  sys->particles().add(0, 0, 0, kR, kRho, start, Vec3::Zero());
  sys->sync_sizes();
  const double dt = 0.1 * rayleigh_time(kR, kRho, kE, kNu);
  sys->compute_forces(dt);
  double t = 0.0;
  for (int k = 0; k < static_cast<int>(seconds / dt); ++k) sys->step(dt, t += dt);
  const auto& p = sys->particles();
  return {p.x[0], p.contacts[0], 0.0};
}

}  // namespace

TEST(WallContacts, SphereOnMeshedFloorSettlesAtHertzOverlapOnFaceEdgeAndVertex) {
  const double ds = static_overlap();
  // Reference: an analytic plane made of two large triangles, sphere over a face.
  const Rest plane = settle(plate(0.05, 0.0, 1), Vec3(0.0123, 0.0071, kR));
  const double plane_overlap = kR - plane.x.z();
  std::printf("[wall] analytic plane: overlap %.6e m, Hertz static %.6e m, rel err %.2e\n",
              plane_overlap, ds, std::abs(plane_overlap - ds) / ds);
  EXPECT_NEAR(plane_overlap, ds, 1e-3 * ds);
  EXPECT_EQ(plane.contacts, 1);
  // A floor of 1 cm cells (vertices every 0.01 m, diagonals from (i, j) to (i+1, j+1)).
  struct Where {
    const char* name;
    Vec3 at;
  } spots[] = {{"face", Vec3(0.0031, 0.0072, kR)},
               {"cell edge", Vec3(0.0, 0.0043, kR)},
               {"diagonal edge", Vec3(0.0047, 0.0047, kR)},
               {"vertex (6 triangles)", Vec3(0.0, 0.0, kR)}};
  for (const auto& w : spots) {
    const Rest r = settle(plate(0.05, 0.0, 10), w.at);
    const double overlap = kR - r.x.z();
    const double err = std::abs(overlap - plane_overlap) / plane_overlap;
    std::printf("[wall] %s: %d contact(s), overlap %.6e m, vs plane rel err %.2e\n", w.name,
                r.contacts, overlap, err);
    EXPECT_EQ(r.contacts, 1) << w.name;
    EXPECT_LT(err, 1e-6) << w.name;
    EXPECT_NEAR(r.x.x(), w.at.x(), 1e-9) << w.name << ": no lateral push";
    EXPECT_NEAR(r.x.y(), w.at.y(), 1e-9) << w.name << ": no lateral push";
  }
}

TEST(WallContacts, SphereOnConvexEdgeOfBoxFeelsOneContact) {
  // A box turned 45 degrees about x, so that one edge is a horizontal ridge at the top.
  TriMesh box = box_mesh(Vec3(-0.04, -0.02, -0.02), Vec3(0.04, 0.02, 0.02));
  transform_mesh(box, 1.0, Vec3::UnitX(), kPi / 4, Vec3::Zero());
  const double top = 0.02 * std::sqrt(2.0);
  const Rest r = settle(box, Vec3(0.0, 0.0, top + kR), 0.1);
  const double overlap = top + kR - r.x.z();
  const double ds = static_overlap();
  std::printf(
      "[wall] convex edge: %d contact(s), overlap %.6e m, Hertz static %.6e, rel err %.2e\n",
      r.contacts, overlap, ds, std::abs(overlap - ds) / ds);
  EXPECT_EQ(r.contacts, 1);
  EXPECT_NEAR(overlap, ds, 2e-3 * ds);
}

TEST(WallContacts, SphereInConcaveCornerTouchesBothWalls) {
  // Floor and a side wall meeting at a concave edge (shared vertices): two contacts.
  TriMesh m;
  m.name = "corner";
  m.vertices = {Vec3(-0.05, -0.05, 0), Vec3(0.05, -0.05, 0),    Vec3(0.05, 0.05, 0),
                Vec3(-0.05, 0.05, 0),  Vec3(-0.05, 0.05, 0.05), Vec3(0.05, 0.05, 0.05)};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {3, 2, 5}, {3, 5, 4}};
  // Gravity pushes the sphere into the corner (equally towards the floor and the wall y = 0.05):
  // it rests on both with the same overlap.
  const Rest r = settle(m, Vec3(0.0, 0.05 - kR, kR), 0.15, Vec3(0, kG, -kG) / std::sqrt(2.0));
  const double d_floor = kR - r.x.z(), d_wall = r.x.y() - (0.05 - kR);
  std::printf("[wall] concave corner: %d contact(s), overlaps floor %.4e wall %.4e m\n", r.contacts,
              d_floor, d_wall);
  EXPECT_EQ(r.contacts, 2);
  EXPECT_NEAR(d_floor, d_wall, 1e-3 * d_floor);
  EXPECT_GT(d_floor, 0.0);
}

namespace {
// Inside of a cylinder about the y axis, radius R, length L, n facets around.
TriMesh cylinder(double R, double L, int n) {
  TriMesh m;
  m.name = "cylinder";
  for (int k = 0; k < n; ++k) {
    const double a = 2 * kPi * k / n;
    m.vertices.emplace_back(R * std::cos(a), -0.5 * L, R * std::sin(a));
    m.vertices.emplace_back(R * std::cos(a), 0.5 * L, R * std::sin(a));
  }
  for (int k = 0; k < n; ++k) {
    const int a = 2 * k, b = 2 * ((k + 1) % n);
    m.triangles.push_back({a, b, b + 1});
    m.triangles.push_back({a, b + 1, a + 1});
  }
  return m;
}

struct DrumResult {
  double angle_deg;  // mean angle of the sphere from the bottom, towards the wall's motion
  double max_slip;   // max |v_contact(sphere) - v_wall| / v_wall while averaging
};

// A sphere at the bottom of a horizontal cylinder (radius 0.05 m, 400 facets) that spins up to
// 1 rad/s over 1 s. The sphere then rocks about its equilibrium like a pendulum (nothing damps
// rolling without slip), so the angle is averaged over ~3 periods (T = 2 pi sqrt(7 (R - r) / 5 g)
// = 0.52 s).
DrumResult run_drum(double mu_r) {
  const double Rd = 0.05, omega = 1.0;
  DemSetup s;
  s.model.rolling = mu_r > 0 ? "constant_torque" : "none";
  s.materials = {material("p", kE, kNu, 0.3, 0.5, mu_r), material("w", kE, kNu, 0.3, 0.5, mu_r)};
  s.gravity = Vec3(0, 0, -kG);
  s.domain = {Vec3(-0.06, -0.06, -0.06), Vec3(0.06, 0.06, 0.06)};
  auto sys = make_system(s);
  WallMotion motion;
  motion.kind = WallMotion::Kind::rotation;
  motion.axis = Vec3::UnitY();
  motion.center = Vec3::Zero();
  motion.omega = omega;
  motion.ramp_time = 1.0;
  add_wall(*sys, cylinder(Rd, 0.02, 400), 1, motion);
  sys->set_max_diameter(2 * kR);
  sys->particles().add(0, 0, 0, kR, kRho, Vec3(0, 0, -Rd * std::cos(kPi / 400) + kR), Vec3::Zero());
  sys->sync_sizes();
  const double dt = 0.1 * rayleigh_time(kR, kRho, kE, kNu);
  sys->compute_forces(dt);
  double t = 0.0, sum = 0.0;
  long samples = 0;
  DrumResult out{0.0, 0.0};
  const auto& p = sys->particles();
  while (t < 3.0) {
    sys->step(dt, t += dt);
    if (t < 1.44) continue;
    // omega about +y moves the bottom of the wall towards -x: the sphere is carried to -x.
    const Vec3 x = p.x[0];
    sum += std::atan2(-x.x(), -x.z());
    ++samples;
    const Vec3 n = Vec3(x.x(), 0, x.z()).normalized();  // from the sphere centre to the wall
    const Vec3 v_contact = p.v[0] + p.omega[0].cross(kR * n);
    const Vec3 v_wall = Vec3(0, omega, 0).cross(x + kR * n);
    out.max_slip = std::max(out.max_slip, (v_contact - v_wall).norm() / v_wall.norm());
  }
  out.angle_deg = sum / samples * 180.0 / kPi;
  return out;
}
}  // namespace

TEST(WallContacts, SphereIsCarriedByRotatingCylinder) {
  // No rolling resistance: the sphere rolls without slipping on the moving wall (its contact
  // point moves with the wall) and stays, on average, at the bottom.
  const DrumResult free = run_drum(0.0);
  std::printf("[wall] rotating cylinder, mu_r = 0: max slip %.2e, mean angle %.3f deg\n",
              free.max_slip, free.angle_deg);
  EXPECT_LT(free.max_slip, 0.03);  // tangential spring flex at facet edges
  EXPECT_NEAR(free.angle_deg, 0.0, 0.3);
  // Rolling resistance mu_r: carried up to the angle where tan(theta) = mu_r (torque balance
  // mu_r r F_n = F_t r, force balance F_t = m g sin(theta), F_n = m g cos(theta)).
  const double mu_r = 0.1;
  const DrumResult held = run_drum(mu_r);
  const double expected = std::atan(mu_r) * 180.0 / kPi;
  std::printf(
      "[wall] rotating cylinder, mu_r = %.2f: mean angle %.3f deg, analytic %.3f deg, rel "
      "err %.2e, max slip %.2e\n",
      mu_r, held.angle_deg, expected, std::abs(held.angle_deg - expected) / expected,
      held.max_slip);
  EXPECT_NEAR(held.angle_deg, expected, 0.05 * expected);
  EXPECT_LT(held.max_slip, 0.03);
}
