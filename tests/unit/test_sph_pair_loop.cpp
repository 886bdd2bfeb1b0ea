// The fluid pair loop (FluidSystem::compute, vectorised in batches of neighbours) against a
// direct sum over all pairs written out here from the equations (fluid_system.hpp, the paper's
// eq. 1-2) with the kernels' reference functions (kernels.hpp): a jittered block of water with
// random densities, fluid fractions and velocities over a moving floor of wall particles, for both
// kernels, both pressure forms, each diffusion and with and without artificial viscosity.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/sph/physics.hpp"

using namespace wetsep;
using namespace wetsep::sph;

namespace {

constexpr double kDx = 0.01;
const Vec3 kGravity(0.0, 0.0, -9.81);

struct Sums {
  std::vector<Vec3> a;
  std::vector<double> drho;
};

// The derivatives of every fluid particle by a loop over all particles, from the state that
// compute() left (the wall particles' pressure, density, wet weight and ghost velocity are the
// boundary pass's, which this test does not check).
Sums direct_sums(const FluidSystem& fs, const FluidParams& P) {
  const auto& f = fs.particles();
  const auto& w = fs.wall_particles();
  const KernelInfo& k = kernel(P.kernel);
  const double h = P.h, support = k.support * h, eta2 = 0.01 * h * h;
  const double nu = P.viscosity / P.eos.rho0, vol0 = P.dx * P.dx * P.dx;
  const bool volume = P.pressure_form == FluidParams::PressureForm::volume;
  const std::size_t n = f.size();
  Sums s{std::vector<Vec3>(n, Vec3::Zero()), std::vector<double>(n, 0.0)};
  // Morris et al. (1997), the paper's eq. 2:
  //   m_b nu (rho_a + rho_b) / (rho_a rho_b) (r_ab . grad W) / (r_ab^2 + 0.01 h^2) u_ab.
  auto morris = [&](double m_b, double rho_a, double rho_b, const Vec3& r, const Vec3& gw,
                    const Vec3& u) -> Vec3 {
    return m_b * nu * (rho_a + rho_b) / (rho_a * rho_b) * r.dot(gw) / (r.squaredNorm() + eta2) * u;
  };
  // Monaghan's artificial viscosity: -m_b Pi_ab grad W, Pi = -alpha c0 mu / rho_mean for
  // approaching pairs, mu = h u.r / (r^2 + eta^2).
  auto viscosity = [&](double m_b, double rho_a, double rho_b, const Vec3& r, const Vec3& u,
                       const Vec3& gw) -> Vec3 {
    const double ur = u.dot(r);
    if (!(P.alpha > 0.0) || ur >= 0.0) return Vec3::Zero();
    const double mu = h * ur / (r.squaredNorm() + eta2);
    const double pi = -P.alpha * P.eos.c0 * mu / (0.5 * (rho_a + rho_b));
    return -m_b * pi * gw;
  };
  for (std::size_t a = 0; a < n; ++a) {
    const double rho_a = f.rho[a], eps_a = f.eps[a];
    const double p_a = P.eos.pressure(rho_a / eps_a);
    Vec3 acc = kGravity;
    double drho = 0.0;
    for (std::size_t b = 0; b < n; ++b) {
      const Vec3 r = f.x[a] - f.x[b];
      if (b == a || !(r.norm() < support)) continue;
      const Vec3 gw = k.f(r.norm(), h) * r;
      const Vec3 u = f.v[a] - f.v[b];
      const double m_b = f.mass[b], rho_b = f.rho[b];
      const double p_b = P.eos.pressure(rho_b / f.eps[b]);
      drho += m_b * u.dot(gw);  // continuity
      if (volume)
        acc -= (m_b / rho_b) * (p_a + p_b) / rho_a * gw;
      else
        acc -= m_b * (p_a / (rho_a * rho_a) + p_b / (rho_b * rho_b)) * gw;
      acc += morris(m_b, rho_a, rho_b, r, gw, u);
      acc += viscosity(m_b, rho_a, rho_b, r, u, gw);
      if (P.diffusion != "none") {
        // delta-SPH on the true density, less (Fourtakas) the hydrostatic difference.
        double d_true = rho_b / f.eps[b] - rho_a / eps_a;
        if (P.diffusion == "fourtakas") {
          const double dp = P.eos.rho0 * kGravity.dot(f.x[b] - f.x[a]);
          d_true -= P.eos.rho0 * (std::pow(1.0 + dp / P.eos.b(), 1.0 / P.eos.gamma) - 1.0);
        }
        const Vec3 psi = 2.0 * d_true * (f.x[b] - f.x[a]) / (r.squaredNorm() + eta2);
        drho += eps_a * P.delta * h * P.eos.c0 * psi.dot(gw) * m_b / rho_b;
      }
    }
    for (std::size_t q = 0; q < w.size(); ++q) {
      const Vec3 r = f.x[a] - w.x[q];
      if (!(r.norm() < support)) continue;
      const Vec3 gw = k.f(r.norm(), h) * r;
      const double volume_w = vol0 * w.wet[q], m_w = w.rho[q] * volume_w, rho_w = w.rho[q];
      drho += m_w * (f.v[a] - w.v_wall[q]).dot(gw);
      if (volume)
        acc -= volume_w * (p_a + w.p[q]) / rho_a * gw;
      else
        acc -= m_w * (p_a / (rho_a * rho_a) + w.p[q] / (rho_w * rho_w)) * gw;
      const Vec3 u = f.v[a] - w.v_ghost[q];
      acc += morris(m_w, rho_a, rho_w, r, gw, u);
      acc += viscosity(m_w, rho_a, rho_w, r, u, gw);
    }
    s.a[a] = acc;
    s.drho[a] = drho;
  }
  return s;
}

struct Setting {
  std::string kernel;
  double h_ratio;
  FluidParams::PressureForm form;
  const char* diffusion;  // (the registry's name)
  double alpha;
  double c0;  // (a low one takes Fourtakas' term beyond its series, to std::pow)
  // Within the pair loop's rounding; with a low c0 the series (exact to 1.5e-9 of the value
  // for |x| <= 0.01, physics.hpp) differs from the direct sum's std::pow by more.
  double tolerance;
};

// A jittered block of water with random densities, fluid fractions and velocities over a floor
// of wall particles sliding along x, evaluated once (compute).
std::unique_ptr<FluidSystem> water_block(const Setting& c, FluidParams& P) {
  P.dx = kDx;
  P.h = c.h_ratio * kDx;
  P.kernel = c.kernel;
  P.eos.rho0 = 1000.0;
  P.eos.c0 = c.c0;
  P.pressure_form = c.form;
  P.diffusion = c.diffusion;
  P.alpha = c.alpha;
  const Box domain{Vec3(-0.05, -0.05, -0.05), Vec3(0.15, 0.15, 0.15)};
  auto block = std::make_unique<FluidSystem>(P, kGravity, domain, std::array<bool, 3>{});
  FluidSystem& fs = *block;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), unit(-1.0, 1.0), frac(0.6, 1.0);
  std::vector<Vec3> x;
  std::vector<double> rho, mass;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j)
      for (int k = 0; k < 6; ++k) {
        x.emplace_back(kDx * (i + 0.5 + jitter(rng)), kDx * (j + 0.5 + jitter(rng)),
                       kDx * (k + 0.5 + jitter(rng)));
        rho.push_back(1000.0 * (1.0 + 0.01 * unit(rng)));
        mass.push_back(1000.0 * kDx * kDx * kDx);
      }
  fs.add_particles(x, rho, mass);
  // Three layers of wall particles below a floor at z = 0 that slides along x.
  TriMesh floor;
  floor.name = "floor";
  floor.vertices = {Vec3(-0.05, -0.05, 0.0), Vec3(0.12, -0.05, 0.0), Vec3(0.12, 0.12, 0.0),
                    Vec3(-0.05, 0.12, 0.0)};
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  WallMotion motion;
  motion.kind = WallMotion::Kind::translation;
  motion.velocity = Vec3(0.05, 0.0, 0.0);
  auto wall = std::make_shared<MeshWall>("floor", floor, 0, motion);
  std::vector<Vec3> xw;
  for (int i = -3; i < 10; ++i)
    for (int j = -3; j < 10; ++j)
      for (int k = 0; k < 3; ++k)
        xw.emplace_back(kDx * (i + 0.5), kDx * (j + 0.5), -kDx * (k + 0.5));
  fs.add_wall_particles(wall, xw);
  auto& f = fs.particles();
  for (std::size_t a = 0; a < f.size(); ++a) {
    f.v[a] = Vec3(0.3 * unit(rng), 0.3 * unit(rng), 0.3 * unit(rng));
    f.eps[a] = frac(rng);
    f.rho[a] *= f.eps[a];  // superficial density
  }
  fs.compute(0.0);
  return block;
}

// The largest difference of the pair loop's accelerations and density rates from the direct
// sums, relative to the largest of each.
std::pair<double, double> difference(const Setting& c) {
  FluidParams P;
  const std::unique_ptr<FluidSystem> block = water_block(c, P);
  const FluidSystem& fs = *block;
  const auto& f = fs.particles();
  const Sums ref = direct_sums(fs, P);
  double da = 0.0, sa = 0.0, dr = 0.0, sr = 0.0;
  for (std::size_t a = 0; a < f.size(); ++a) {
    da = std::max(da, (f.a[a] - ref.a[a]).norm());
    sa = std::max(sa, ref.a[a].norm());
    dr = std::max(dr, std::abs(f.drho[a] - ref.drho[a]));
    sr = std::max(sr, std::abs(ref.drho[a]));
  }
  EXPECT_GT(sa, 1.0);   // pressures, viscosity and gravity at work
  EXPECT_GT(sr, 1e-3);  // density rates at work
  return {da / sa, dr / sr};
}

}  // namespace

TEST(SphPairLoop, EqualsTheDirectSumOverAllPairs) {
  using F = FluidParams;
  const std::vector<Setting> settings = {
      {"wendland_c2", 1.7, F::PressureForm::density, "fourtakas", 0.1, 20.0, 1e-12},
      {"wendland_c2", 1.7, F::PressureForm::volume, "molteni_colagrossi", 0.0, 20.0, 1e-12},
      {"cubic_spline", 1.3, F::PressureForm::density, "none", 0.05, 20.0, 1e-12},
      {"cubic_spline", 1.3, F::PressureForm::volume, "fourtakas", 0.1, 20.0, 1e-12},
      {"wendland_c2", 1.7, F::PressureForm::volume, "fourtakas", 0.1, 3.0, 1e-9},
  };
  for (const Setting& c : settings) {
    const auto [da, dr] = difference(c);
    std::printf(
        "[pair loop] %s, h = %.1f dx, c0 = %g m/s: accelerations within %.1e, density rates "
        "within %.1e of the direct sums (relative to the largest)\n",
        c.kernel.c_str(), c.h_ratio, c.c0, da, dr);
    EXPECT_LT(da, c.tolerance) << c.kernel;
    EXPECT_LT(dr, c.tolerance) << c.kernel;
  }
}

TEST(SphPairLoop, TheForceCriterionSeesTheExternalAcceleration) {
  // The coupling's reaction is applied in the kicks: the time step's force criterion, 0.25
  // sqrt(h / |a|max), must take it with the pair loop's acceleration.
  FluidParams P;
  P.dx = kDx;
  P.h = 1.7 * kDx;
  P.eos.rho0 = 1000.0;
  P.eos.c0 = 20.0;
  const Box domain{Vec3(-0.05, -0.05, -0.05), Vec3(0.15, 0.15, 0.15)};
  FluidSystem fs(P, kGravity, domain, {false, false, false});
  std::vector<Vec3> x;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) x.emplace_back(kDx * (i + 0.5), kDx * (j + 0.5), kDx * (k + 0.5));
  fs.add_particles(x, std::vector<double>(x.size(), 1000.0),
                   std::vector<double>(x.size(), 1000.0 * kDx * kDx * kDx));
  fs.compute(0.0);
  double a_max = 0.0;
  for (const Vec3& a : fs.particles().a) a_max = std::max(a_max, a.norm());
  const double before = fs.stable_time_step().force;
  // One particle pushed at 1e5 m/s^2 (far above the pair loop's accelerations).
  std::vector<Vec3> ext(x.size(), Vec3::Zero());
  ext[7] = Vec3(0.0, 0.0, 1e5);
  fs.swap_external_acceleration(ext);
  fs.compute(0.0);
  const Vec3 total = fs.particles().a[7] + Vec3(0.0, 0.0, 1e5);
  const double after = fs.stable_time_step().force;
  std::printf(
      "[time step] force criterion %.4g s without, %.4g s with an external 1e5 m/s^2 "
      "(pair loop's largest %.3g m/s^2)\n",
      before, after, a_max);
  EXPECT_NEAR(after / before, std::sqrt(a_max / total.norm()), 1e-2 * std::sqrt(a_max / 1e5));
  EXPECT_LT(after, 0.1 * before);
}

// The fluid step pass by pass (FluidSystem::profile_passes, `wetsep bench --passes`): every
// pass is evaluated again at the state as it is, and the state is left as the step's own
// evaluation made it, bit for bit; the partners it reports are those within the support
// (fluid, and wall particles), counted here directly.
TEST(SphPairLoop, TheProfileByPassLeavesTheStateAsTheStepsEvaluation) {
  FluidParams P;
  const Setting c{"wendland_c2", 1.7, FluidParams::PressureForm::density, "fourtakas", 0.1,
                  20.0,          0};
  const std::unique_ptr<FluidSystem> block = water_block(c, P);
  FluidSystem& fs = *block;
  const FluidParticles before = fs.particles();
  const FluidSystem::PassProfile prof = fs.profile_passes(3);
  const FluidParticles& after = fs.particles();
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t a = 0; a < after.size(); ++a) {
    EXPECT_EQ(after.a[a], before.a[a]);
    EXPECT_EQ(after.a_p[a], before.a_p[a]);
    EXPECT_EQ(after.drho[a], before.drho[a]);
    EXPECT_EQ(after.p[a], before.p[a]);
  }
  const double support = fs.support_radius();
  long long fluid = 0, wall = 0;
  const auto& w = fs.active_wall_particles();
  for (std::size_t a = 0; a < after.size(); ++a) {
    for (std::size_t b = 0; b < after.size(); ++b)
      fluid += a != b && (after.x[a] - after.x[b]).norm() < support;
    for (std::size_t k = 0; k < w.size(); ++k) wall += (after.x[a] - w.x[k]).norm() < support;
  }
  std::printf(
      "[passes] %lld fluid and %lld wall particles, %lld and %lld partners; the fastest of 3: "
      "neighbours %.2e s, equation of state %.2e s, walls %.2e s, pair loop %.2e s (the walk "
      "alone %.2e s)\n",
      prof.particles, prof.wall_particles, prof.fluid_pairs, prof.wall_pairs, prof.neighbours,
      prof.eos, prof.walls, prof.pair_loop[5], prof.pair_loop[0]);
  EXPECT_EQ(prof.reps, 3);
  EXPECT_EQ(prof.particles, static_cast<long long>(after.size()));
  EXPECT_EQ(prof.fluid_pairs, fluid);
  EXPECT_EQ(prof.wall_pairs, wall);
  EXPECT_GT(wall, 0);
  EXPECT_GT(prof.pair_loop[5], 0.0);
  EXPECT_THROW(fs.profile_passes(0), Error);
}
