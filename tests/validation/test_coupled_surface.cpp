// The coupling at the free surface, where the floats collect, with coupling.free_surface =
// "submerged" (docs/models.md, "At the free surface"): a sphere of 800 and one of 900 kg/m^3 put on
// still water come to rest with their centres at the depth Archimedes gives (a submerged share
// rho_p / rho_f of a 4 mm sphere: 0.85 and 1.20 mm below the surface), at dx = d and at the CI
// spacing; and the spheres of S1 held in the air above the water leave it as it is: eps = 1 at
// every fluid particle, the water's mass unchanged, its pressure that of the run without them, bit
// for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "wetsep/core/log.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/dem/particles.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

Logger quiet() {
  return Logger([](LogLevel, const std::string&) {});
}

// One sphere of `rho` with its centre at the water level of the paper's tank (geometry/tank.stl,
// 0.1 x 0.04 m) filled to 0.05 m, at rest, in the middle of the floor.
std::string float_case(double rho, double dx, double end_time) {
  std::ostringstream s;
  s << "[case]\nname = \"float\"\n[run]\nend_time = " << end_time << "\n"
    << "[[materials]]\nname = \"particle\"\nyoung_modulus = 1.0e7\npoisson_ratio = 0.3\n"
    << "restitution = 0.5\nfriction = 0.5\n"
    << "[[solids.class]]\nname = \"float\"\ndensity = " << rho << "\ndiameter = 0.004\n"
    << "material = \"particle\"\ncount = 1\n"
    << "insertion = { kind = \"lattice\", spacing = 0.004, region = { min = [0.048, 0.018, "
       "0.048], max = [0.0521, 0.0221, 0.0521] } }\n"
    << "[fluid]\ndensity = 1000.0\nviscosity = 1.0e-3\nspacing = " << dx << "\n"
    << "density_diffusion = \"fourtakas\"\nmax_velocity = 1.0\n"
    << "[[fluid.fill]]\nbox = { min = [0.0, 0.0, 0.0], max = [0.1, 0.04, 0.05] }\n"
    << "[coupling]\ndrag = \"di_felice\"\nfree_surface = \"submerged\"\n"
    << "[[walls]]\nname = \"tank\"\nmesh = \"../geometry/tank.stl\"\nmaterial = \"particle\"\n";
  return s.str();
}

// The water's kernel sum at x (fluid and wet wall particles, the fluid's kernel).
double water_sum(const sph::FluidSystem& fluid, const Vec3& x) {
  const sph::FluidParams& fp = fluid.params();
  const sph::KernelInfo& k = sph::kernel(fp.kernel);
  const double reach = k.support * fp.h;
  double c = 0.0;
  const sph::FluidParticles& f = fluid.particles();
  for (std::size_t a = 0; a < f.size(); ++a) {
    const double r = (x - f.x[a]).norm();
    if (r < reach) c += f.mass[a] / f.rho[a] * k.w(r, fp.h);
  }
  const sph::WallParticles& w = fluid.active_wall_particles();
  for (std::size_t b = 0; b < w.size(); ++b) {
    const double r = (x - w.x[b]).norm();
    if (r < reach && !w.hidden(b, x - w.x[b])) c += fp.dx * fp.dx * fp.dx * w.wet[b] * k.w(r, fp.h);
  }
  return c;
}

// The free surface above (x, y): the lowest height from 0.02 m up where the water's kernel sum
// falls under 1/2 (interpolated between samples 0.05 mm apart), as the coupling finds it.
double surface_height(const sph::FluidSystem& fluid, double x, double y) {
  double z = 0.02, c = water_sum(fluid, Vec3(x, y, z));
  for (; z < 0.1; z += 5e-5) {
    const double c1 = water_sum(fluid, Vec3(x, y, z + 5e-5));
    if (c1 < 0.5) return z + 5e-5 * (c - 0.5) / (c - c1);
    c = c1;
  }
  return z;
}

// The depth of the centre of a sphere below the surface at which the cap below the surface holds
// the share `phi` of its volume (x^2 (3 - x) / 4 = phi, x the cap's height in radii).
double archimedes_depth(double phi, double r) {
  double lo = 0.0, hi = 2.0;
  for (int it = 0; it < 100; ++it) {
    const double x = 0.5 * (lo + hi);
    (x * x * (3.0 - x) / 4.0 < phi ? lo : hi) = x;
  }
  return r * (0.5 * (lo + hi) - 1.0);
}

}  // namespace

TEST(CoupledSurface, FloatsRestAtTheArchimedesDepth) {
  const double d = 0.004, r = 0.5 * d;
  constexpr double kEnd = 0.6, kWindow = 0.2;  // run; averaged over its last 0.2 s
  // dx = d, and the CI spacing of S1 (its coarse profile, 6.67 mm: h = 11.3 mm, support 22.7 mm).
  for (double dx : {0.004, 0.0066666666666667}) {
    for (double rho : {800.0, 900.0}) {
      Logger log = quiet();
      const std::string path = std::string(WETSEP_SOURCE_DIR) + "/cases/float.toml";
      Simulation sim(load_case_from_string(float_case(rho, dx, kEnd), path), log);
      RunOptions ro;
      ro.write_output = false;
      sim.initialize(ro);
      ASSERT_TRUE(sim.has_coupling());
      // The sphere starts in the air, out of the water's reach: put it on the water, its centre
      // at the surface (half submerged), where the lattice's surface is at this spacing.
      Vec3& x0 = sim.solids().particles().x[0];
      x0.z() = surface_height(sim.fluid(), x0.x(), x0.y());
      double z_sum = 0.0, phi_sum = 0.0, zs_sum = 0.0, z_lo = 1e9, z_hi = -1e9;
      int n = 0, ns = 0;
      while (sim.time() < kEnd - 0.5 * sim.time_step()) {
        sim.advance();
        if (sim.time() < kEnd - kWindow) continue;  // the heave has died out (period ~0.1 s)
        const double z = sim.solids().particles().x[0].z();
        z_sum += z, ++n;
        z_lo = std::min(z_lo, z), z_hi = std::max(z_hi, z);
        phi_sum += sim.coupling().submerged_shares()[0];
        // The surface away from the sphere, 35 mm from it on either side (15 mm from the end
        // walls): their mean leaves out the tank's first sloshing mode, whose node it is.
        if (n % 20 == 1)
          zs_sum += 0.5 * (surface_height(sim.fluid(), 0.015, 0.02) +
                           surface_height(sim.fluid(), 0.085, 0.02)),
              ++ns;
      }
      ASSERT_GT(n, 0);
      const double z_mean = z_sum / n;
      const double z_s = zs_sum / ns;
      const double depth = z_s - z_mean;
      const double expected = archimedes_depth(rho / 1000.0, r);
      const double err = depth - expected;
      std::printf(
          "rho_p %.0f, dx %.2f mm: surface at %.3f mm, centre %.3f mm (%.3f to %.3f over the "
          "last 0.2 s), depth %.3f mm against Archimedes' %.3f mm: error %+.3f mm = "
          "%+.3f d; submerged share %.3f (rho_p / rho_f %.3f)\n",
          rho, dx * 1e3, z_s * 1e3, z_mean * 1e3, z_lo * 1e3, z_hi * 1e3, depth * 1e3,
          expected * 1e3, err * 1e3, err / d, phi_sum / n, rho / 1000.0);
      EXPECT_LT(std::abs(err), 0.25 * d) << "rho " << rho << ", dx " << dx;
      // At rest but for the water's own motion (at the CI spacing, 5 particles across the
      // tank, the water's surface itself moves by a diameter: only the mean is held there).
      if (dx <= d) {
        EXPECT_LT(z_hi - z_lo, 0.5 * d) << "the float is still moving";
      }
    }
  }
}

namespace {

// cases/s1_separation.toml at its CI spacing, with `count` spheres per class.
Scene s1_coarse(int count) {
  const std::string path = std::string(WETSEP_SOURCE_DIR) + "/cases/s1_separation.toml";
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = std::regex_replace(ss.str(), std::regex("\ncount = 500"),
                                        "\ncount = " + std::to_string(count));
  text = std::regex_replace(text, std::regex("\n\\[coupling\\]\n"),
                            "\n[coupling]\nfree_surface = \"submerged\"\n");
  return load_case_from_string(text, path, "coarse");
}

}  // namespace

TEST(CoupledSurface, SpheresInTheAirLeaveTheWaterAsItIs) {
  // S1's 1000 spheres start 5-45 mm above the water (their bottoms at least 5 mm above it),
  // here held where they are; the same water without spheres beside it.
  Logger log = quiet();
  Simulation held(s1_coarse(500), log), alone(s1_coarse(0), log);
  RunOptions ro;
  ro.write_output = false;
  held.initialize(ro);
  alone.initialize(ro);
  ASSERT_TRUE(held.has_coupling());
  ASSERT_TRUE(alone.has_coupling());
  ASSERT_EQ(held.solids().particles().size(), 1000u);
  ASSERT_EQ(alone.solids().particles().size(), 0u);
  const SolidParticles start = held.solids().particles();
  const auto hold = [&] {
    SolidParticles& p = held.solids().particles();
    p.x = start.x;
    for (auto& v : p.v) v.setZero();
    for (auto& w : p.omega) w.setZero();
  };
  const auto compare = [&](const char* when) {
    const sph::FluidParticles& a = held.fluid().particles();
    const sph::FluidParticles& b = alone.fluid().particles();
    ASSERT_EQ(a.size(), b.size());
    long long eps_off = 0, mass_off = 0, p_off = 0;
    double mass_a = 0.0, mass_b = 0.0, dp = 0.0, p_scale = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      eps_off += a.eps[i] != 1.0;
      mass_off += a.mass[i] != b.mass[i];
      p_off += a.p[i] != b.p[i] || a.x[i] != b.x[i];
      mass_a += a.mass[i], mass_b += b.mass[i];
      dp = std::max(dp, std::abs(a.p[i] - b.p[i]));
      p_scale = std::max(p_scale, std::abs(b.p[i]));
    }
    double phi_max = 0.0;
    for (double s : held.coupling().submerged_shares()) phi_max = std::max(phi_max, s);
    std::printf(
        "%s (t = %.4f s): %zu fluid particles; eps != 1 at %lld, mass changed at %lld "
        "(water %.9g kg against %.9g), pressure or position differing at %lld (largest %.3g Pa "
        "of %.3g); largest submerged share %.3g\n",
        when, held.time(), a.size(), eps_off, mass_off, mass_a, mass_b, p_off, dp, p_scale,
        phi_max);
    EXPECT_EQ(eps_off, 0);
    EXPECT_EQ(mass_off, 0);
    EXPECT_EQ(p_off, 0);
    EXPECT_EQ(phi_max, 0.0);
  };
  compare("at the start");
  while (held.time() < 0.05) {
    held.advance();
    hold();
    alone.advance();
    ASSERT_EQ(held.time(), alone.time());
  }
  compare("after 0.05 s");
}
