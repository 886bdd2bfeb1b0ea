// Accelerated tank: the shipped case cases/validation/accelerated_tank.toml (water 0.05 m deep in
// the paper's tank, the tank accelerating along +x at a = 2 m/s^2). In the tank's frame the water
// comes to rest under g - a, so its isobars, parallel to the free surface, tilt by
// tan(theta) = a / g (the classic analytic case). Measured: the pressure gradient of the water
// below the free surface, p = p0 + c . x fitted by least squares to the particles' pressure in the
// tank's frame, averaged over the last 0.25 s; tan(theta) = c_x / c_z, within 2 % of a / g
// (-1.3 % at dx = 5 mm, -2.1 % at 6.65 mm). The bulk's tilt is set by the momentum the walls
// give the water, and came out as close (-1.0 %) with the boundary pressure's centripetal part
// alone: the wall particles' pressure itself is checked in
// tests/unit/test_sph_wall_acceleration.cpp.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "support/fluid_cases.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

TEST(AcceleratedTank, FreeSurfaceTiltsToTheAccelerationOverGravity) {
  const Scene scene = test::load_validation_case("accelerated_tank");
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  const double g = 9.81;
  const MeshWall& tank = *sim.walls()[0];
  double sum_cx = 0.0, sum_cz = 0.0;
  int samples = 0, fitted = 0;
  double a = 0.0;
  while (sim.time() < scene.run.end_time) {
    sim.advance();
    if (sim.time() < scene.run.end_time - 0.25 || sim.steps() % 10 != 0) continue;
    const WallPose pose = tank.pose(sim.time());
    a = pose.acceleration.x();
    // The water below the lowest point of the tilted surface (0.040 m at the front wall) by more
    // than the kernel support (0.017 m), and away from the walls.
    const auto& f = sim.fluid().particles();
    Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
    Eigen::Vector4d atp = Eigen::Vector4d::Zero();
    int n = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const Vec3 q = pose.to_reference(f.x[i]);
      if (q.x() < 0.012 || q.x() > 0.088 || q.y() < 0.008 || q.y() > 0.032 || q.z() < 0.004 ||
          q.z() > 0.02)
        continue;
      const Eigen::Vector4d row(1.0, q.x(), q.y(), q.z());
      ata += row * row.transpose();
      atp += row * f.p[i];
      ++n;
    }
    const Eigen::Vector4d c = ata.ldlt().solve(atp);
    sum_cx += c[1];
    sum_cz += c[3];
    fitted += n;
    ++samples;
  }
  ASSERT_GT(samples, 10);
  const double tan_theta = sum_cx / sum_cz, want = a / g;
  const double err = tan_theta / want - 1.0;
  std::printf(
      "accelerated tank (a = %.3g m/s^2, dx = %.4g m, %zu particles, %lld steps): "
      "tan(theta) = %.4f against a / g = %.4f, error %+.2f %% (pressure gradient fitted "
      "to %.0f particles, %d times over the last 0.25 s; %lld lost)\n",
      a, scene.fluid->spacing, sim.fluid().particles().size(), sim.steps(), tan_theta, want,
      100.0 * err, static_cast<double>(fitted) / samples, samples, sim.fluid().removed());
  EXPECT_NEAR(a, 2.0, 1e-9);
  EXPECT_LT(std::abs(err), 0.02);
  EXPECT_EQ(sim.fluid().removed(), 0);
}
