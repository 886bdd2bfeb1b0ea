// The acceleration of a moving wall, in its pose and in the fluid's boundary pressure (Adami et
// al. 2012: p_w = (sum p_f W + (g - a_w) . sum rho_f r_wf W) / sum W, with a_w the wall's
// acceleration at the wall particle):
// - the pose's acceleration is the rate of its material points' velocity, for the ramps of a
//   translation and of a rotation (linear acceleration, alpha x r, centripetal);
// - water in a tank that accelerates along x at a = 2 m/s^2 (a translation's ramp) at rest in the
//   tank's frame: its pressure is hydrostatic in the effective gravity g - a, and the wall
//   particles of the floor and of the wall that pushes the water get that pressure, the
//   acceleration's part included (without it they would be off by rho a . r_wf, 2-4 % here).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

TriMesh rectangle(const Vec3& o, const Vec3& u, const Vec3& v) {
  TriMesh m;
  m.name = "rectangle";
  m.vertices = {o, o + u, o + u + v, o + v};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// The acceleration of the material point at reference position q by central differences of its
// velocity.
Vec3 numeric_acceleration(const MeshWall& wall, const Vec3& q, double t, double h) {
  auto v = [&](double s) {
    const WallPose p = wall.pose(s);
    return p.velocity_at(p.to_world(q));
  };
  return (v(t + h) - v(t - h)) / (2.0 * h);
}

}  // namespace

TEST(WallAcceleration, PoseAccelerationIsTheRateOfItsMaterialPointsVelocity) {
  const TriMesh m = rectangle(Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.1, 0));
  WallMotion spin;
  spin.kind = WallMotion::Kind::rotation;
  spin.axis = Vec3(0, 1, 0);
  spin.center = Vec3(0.05, 0.0, 0.02);
  spin.omega = 3.0;
  spin.ramp_time = 0.4;
  WallMotion slide;
  slide.kind = WallMotion::Kind::translation;
  slide.velocity = Vec3(0.8, 0.0, -0.3);
  slide.ramp_time = 0.4;
  const Vec3 q(0.09, 0.03, -0.01);
  double worst = 0.0;
  for (const WallMotion& motion : {spin, slide}) {
    const MeshWall wall("w", m, 0, motion);
    for (double t : {0.1, 0.25, 0.6}) {  // during the ramp and after it
      const WallPose p = wall.pose(t);
      const Vec3 exact = p.acceleration_at(p.to_world(q));
      const Vec3 numeric = numeric_acceleration(wall, q, t, 1e-5);
      const double err = (exact - numeric).norm() / std::max(1.0, numeric.norm());
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-6) << "t = " << t << ": " << exact.transpose() << " vs "
                           << numeric.transpose();
    }
  }
  std::printf("pose acceleration against the rate of velocity: largest relative error %.2e\n",
              worst);
  // The ramp's angular acceleration: omega / ramp time about the axis, zero after it.
  const MeshWall drum("drum", m, 0, spin);
  EXPECT_NEAR(drum.pose(0.1).alpha.y(), 3.0 / 0.4, 1e-12);
  EXPECT_EQ(drum.pose(0.6).alpha.norm(), 0.0);
}

TEST(WallAcceleration, BoundaryPressureOfAnAcceleratingTankIsHydrostaticInItsFrame) {
  const double dx = 0.005, a = 2.0, g = 9.81, rho0 = 1000.0;
  const double L = 0.06, H = 0.05, W = 0.02;  // the water: [0, L] x [0, W] x [0, H]
  sph::FluidParams P;
  P.dx = dx;
  P.h = 1.3 * dx;
  P.kernel = "wendland_c2";
  P.eos.rho0 = rho0;
  P.eos.c0 = 20.0;
  const Vec3 gravity(0.0, 0.0, -g);
  const Box domain{Vec3(-0.1, -0.1, -0.1), Vec3(0.3, 0.2, 0.2)};
  sph::FluidSystem fs(P, gravity, domain, {false, false, false});
  // The tank: a floor (z = 0) and the wall behind the water (x = 0), accelerating along +x at a
  // (a ramp of 10 s to 20 m/s), looked at when it has moved by s.
  TriMesh tank = rectangle(Vec3(-0.03, -0.03, 0.0), Vec3(0.12, 0, 0), Vec3(0, 0.08, 0));
  const TriMesh back = rectangle(Vec3(0.0, -0.03, 0.0), Vec3(0, 0.08, 0), Vec3(0, 0, 0.08));
  for (const auto& t : back.triangles) tank.triangles.push_back({t[0] + 4, t[1] + 4, t[2] + 4});
  tank.vertices.insert(tank.vertices.end(), back.vertices.begin(), back.vertices.end());
  WallMotion motion;
  motion.kind = WallMotion::Kind::translation;
  motion.velocity = Vec3(20.0, 0.0, 0.0);
  motion.ramp_time = 10.0;
  auto wall = std::make_shared<MeshWall>("tank", tank, 0, motion);
  const double t = 0.2;
  const Vec3 s = wall->pose(t).shift;
  ASSERT_NEAR(wall->pose(t).acceleration.x(), a, 1e-12);
  // At rest in the tank: grad p = rho (g - a), zero at the far top corner (x = L, z = H).
  const Vec3 g_eff(-a, 0.0, -g);
  auto pressure = [&](const Vec3& x_tank) { return rho0 * g_eff.dot(x_tank - Vec3(L, 0.0, H)); };
  std::vector<Vec3> x;
  std::vector<double> rho, mass;
  for (int i = 0; i < static_cast<int>(L / dx); ++i)
    for (int j = 0; j < static_cast<int>(W / dx); ++j)
      for (int k = 0; k < static_cast<int>(H / dx); ++k) {
        const Vec3 q = dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        x.push_back(q + s);
        rho.push_back(P.eos.density(pressure(q)));
        mass.push_back(rho0 * dx * dx * dx);
      }
  fs.add_particles(x, rho, mass);
  // Three layers behind each face (reference frame: the tank at rest).
  std::vector<Vec3> xw;
  for (int l = 0; l < 3; ++l) {
    for (int i = -3; i < static_cast<int>(L / dx); ++i)
      for (int j = 0; j < static_cast<int>(W / dx); ++j)
        xw.push_back(dx * Vec3(i + 0.5, j + 0.5, -l - 0.5));
    for (int j = 0; j < static_cast<int>(W / dx); ++j)
      for (int k = 0; k < static_cast<int>(H / dx); ++k)
        xw.push_back(dx * Vec3(-l - 0.5, j + 0.5, k + 0.5));
  }
  fs.add_wall_particles(wall, xw);
  fs.compute(t);
  const auto& w = fs.wall_particles();
  double worst = 0.0, term = 0.0;
  int checked = 0;
  for (std::size_t q = 0; q < w.size(); ++q) {
    const Vec3 x_tank = w.x[q] - s;
    // Those with water within the kernel's support (not the third layers, nor the corner's
    // outer ones), away from the sides of the thin slab.
    const Vec3 nearest = x_tank.cwiseMax(Vec3::Constant(0.5 * dx))
                             .cwiseMin(Vec3(L - 0.5 * dx, W - 0.5 * dx, H - 0.5 * dx));
    if ((x_tank - nearest).norm() >= fs.support_radius() || x_tank.y() < 1.5 * dx ||
        x_tank.y() > W - 1.5 * dx)
      continue;
    const double want = pressure(x_tank);
    worst = std::max(worst, std::abs(w.p[q] - want));
    // The acceleration's share of the extrapolation behind the back wall: rho a times the
    // distance from the water (its nearest particles half a spacing in).
    if (x_tank.x() < 0.0 && x_tank.z() > 0.0)
      term = std::max(term, rho0 * a * (0.5 * dx - x_tank.x()));
    ++checked;
  }
  const double scale = rho0 * g * H;
  std::printf(
      "%d wall particles: largest pressure error %.3f Pa = %.2e of rho g H (%.0f Pa); "
      "the acceleration's part of the extrapolation up to %.1f Pa\n",
      checked, worst, worst / scale, scale, term);
  EXPECT_GT(checked, 60);
  EXPECT_LT(worst, 2e-3 * scale);
  EXPECT_GT(term, 10.0 * worst);  // (the check sees the acceleration's part)
}
