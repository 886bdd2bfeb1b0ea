// Stability on hard cases (cases/hard/*.toml, CI-sized): fast impacts on the water, a dense
// clump, a packed bed under flowing water, a near-neutral mixture, very light particles released
// under water, and a wall thinner than the fluid's kernel support. Each run must end without the
// stability monitor stopping it (no non-finite value, no runaway velocity), keep every particle
// inside its walls and every fluid particle in the domain, and keep its energy bounded; each
// test prints what it measured.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>

#include "wetsep/core/error.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

std::string hard_case(const std::string& name) {
  return std::string(WETSEP_SOURCE_DIR) + "/cases/hard/" + name + ".toml";
}

// The paper's tank (geometry/tank.stl): 0.1 x 0.04 m floor at z = 0.
constexpr double kTankX = 0.1, kTankY = 0.04;

double fluid_potential(const sph::FluidParticles& f, const Vec3& g) {
  double e = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i) e -= f.mass[i] * g.dot(f.x[i]);
  return e;
}

// Mechanical energy of both phases: kinetic plus potential (the fluid's compression and the
// contacts' elastic energy are small and left out).
double mechanical_energy(Simulation& sim) {
  const Vec3 g = sim.scene().run.gravity;
  double e = 0.0;
  if (sim.has_solids()) e += sim.solids().kinetic_energy() + sim.solids().potential_energy();
  if (sim.has_fluid()) {
    const sph::FluidSystem& f = sim.fluid();
    e += f.kinetic_energy() + fluid_potential(f.particles(), g);
  }
  return e;
}

struct Watch {
  long long steps = 0;
  double e0 = 0.0, e_max = -1e300, e_end = 0.0;
  double solid_clearance = 1e300;  // least (distance of a centre inside the tank) / radius
  double fluid_outside = 0.0;      // farthest a fluid centre got outside the tank (m)
  double vmax_solid = 0.0, vmax_fluid = 0.0;
  std::string failure;
};

// Run `sim` to its end time, calling `each` after every step; the tank checks when `tank`.
Watch run(Simulation& sim, bool tank, const std::function<void(Simulation&)>& each = {}) {
  Watch w;
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  w.e0 = mechanical_energy(sim);
  const double end = sim.scene().run.end_time;
  try {
    while (sim.time() < end - 0.5 * sim.time_step()) {
      sim.advance();
      ++w.steps;
      const double e = mechanical_energy(sim);
      w.e_max = std::max(w.e_max, e);
      w.e_end = e;
      if (sim.has_solids()) {
        const SolidParticles& p = sim.solids().particles();
        for (std::size_t i = 0; i < p.size(); ++i) {
          w.vmax_solid = std::max(w.vmax_solid, p.v[i].norm());
          if (!tank) continue;
          const Vec3& x = p.x[i];
          const double inside = std::min({x.x(), kTankX - x.x(), x.y(), kTankY - x.y(), x.z()});
          w.solid_clearance = std::min(w.solid_clearance, inside / p.radius[i]);
        }
      }
      if (sim.has_fluid()) {
        const sph::FluidParticles& f = sim.fluid().particles();
        for (std::size_t i = 0; i < f.size(); ++i) {
          w.vmax_fluid = std::max(w.vmax_fluid, f.v[i].norm());
          if (!tank) continue;
          const Vec3& x = f.x[i];
          const double out =
              std::max({-x.x(), x.x() - kTankX, -x.y(), x.y() - kTankY, -x.z(), 0.0});
          w.fluid_outside = std::max(w.fluid_outside, out);
        }
      }
      if (each) each(sim);
    }
  } catch (const InstabilityError& e) {
    w.failure = e.what();
  }
  return w;
}

double solids_mean(const Simulation& sim, int cls, int axis) {
  const SolidParticles& p = sim.solids().particles();
  double s = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.cls[i] == cls) s += p.x[i][axis], ++n;
  return n ? s / n : NAN;
}

Logger quiet() {
  return Logger([](LogLevel, const std::string&) {});
}

// Energy released by the solids falling to the floor plus their kinetic energy at the start:
// the scale against which a rise of the total mechanical energy is judged.
double solids_energy_scale(const Simulation& sim) {
  const SolidParticles& p = sim.solids().particles();
  const double g = sim.scene().run.gravity.norm();
  double e = sim.solids().kinetic_energy();
  for (std::size_t i = 0; i < p.size(); ++i) e += p.mass[i] * g * p.x[i].z();
  return e;
}

void impact(const std::string& profile, int expected_solids) {
  Logger log = quiet();
  Simulation sim(load_case(hard_case("impact"), profile), log);
  double scale = 0.0;
  const Watch w = run(sim, true, [&](Simulation& s) {
    if (scale == 0.0) scale = solids_energy_scale(s);
  });
  const double rise = (w.e_max - w.e0) / scale;
  std::printf(
      "impact%s: %zu spheres at 2.43 m/s, %lld steps; fastest solid %.3f m/s, fastest fluid "
      "%.3f m/s; closest approach to a wall %.3f r; fluid outside the tank by %.2e m, %lld fluid "
      "particles lost; mechanical energy: largest rise %.4f, end %.4f of the solids' energy %.3e "
      "J\n",
      profile.empty() ? "" : (" (" + profile + ")").c_str(), sim.solids().particles().size(),
      w.steps, w.vmax_solid, w.vmax_fluid, w.solid_clearance, w.fluid_outside,
      sim.fluid().removed(), rise, (w.e_end - w.e0) / scale, scale);
  ASSERT_TRUE(w.failure.empty()) << w.failure;
  EXPECT_EQ(static_cast<int>(sim.solids().particles().size()), expected_solids);
  EXPECT_GT(w.solid_clearance, 0.5) << "a sphere went more than half its radius into a wall";
  EXPECT_LT(w.fluid_outside, 1e-9);
  EXPECT_EQ(sim.fluid().removed(), 0);
  EXPECT_LT(rise, 0.02) << "the mechanical energy rose above its start";
  EXPECT_LT(w.e_end, w.e0) << "the impact must dissipate energy";
  // Nothing is faster than a free fall from the top of the insertion region to the surface.
  double z_top = 0.0;
  for (const auto& c : sim.scene().classes)
    if (c.count > 0) z_top = std::max(z_top, c.insertion.region.max.z());
  const double v_fall = std::sqrt(2.43 * 2.43 + 2.0 * 9.81 * (z_top - 0.05));
  EXPECT_LT(w.vmax_solid, 1.01 * v_fall) << "faster than the impact and a free fall";
  // The tank's walls are thicker than the layers everywhere: no one-sided wall particles.
  EXPECT_EQ(sim.fluid().wall_particles().one_sided, 0u);
}

}  // namespace

TEST(HardCases, SpheresHitTheWaterAtTheSpeedOfADropFrom30cm) {
  impact("", 40);
}

TEST(HardCases, ADenseClumpOf500HitsTheWaterAtOnce) {
  impact("clump", 500);
}

TEST(HardCases, WaterFlowsOverAPackedBedNearTheClamp) {
  Logger log = quiet();
  Simulation sim(load_case(hard_case("bed_flow")), log);
  std::map<std::uint64_t, Vec3> x0;  // by id: the solids are renumbered in cell order
  const Watch w = run(sim, false, [&](Simulation& s) {
    if (!x0.empty()) return;
    const SolidParticles& p = s.solids().particles();
    for (std::size_t i = 0; i < p.size(); ++i) x0[p.id[i]] = p.x[i];
  });
  ASSERT_TRUE(w.failure.empty()) << w.failure;
  const SolidParticles& p = sim.solids().particles();
  const sph::FluidParticles& f = sim.fluid().particles();
  const double t = sim.time(), gx = sim.scene().run.gravity.x();
  // Displacements of the bed, unwrapped across the periodic sides.
  const double L = 0.048;
  double lift = 0.0, shift = 0.0, below = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i) {
    Vec3 d = p.x[i] - x0.at(p.id[i]);
    for (int a = 0; a < 2; ++a) d[a] -= L * std::round(d[a] / L);
    lift = std::max(lift, d.z());
    shift = std::max(shift, std::hypot(d.x(), d.y()));
    below = std::min(below, p.x[i].z() / p.radius[i]);
  }
  double mass = 0.0, ux = 0.0;
  for (std::size_t i = 0; i < f.size(); ++i) mass += f.mass[i], ux += f.mass[i] * f.v[i].x();
  ux /= mass;
  const double ke_free = 0.5 * mass * (gx * t) * (gx * t);
  const double ke = sim.fluid().kinetic_energy();
  std::printf(
      "bed flow: %zu bed spheres, %zu fluid particles, %lld steps to %.2f s; lowest fluid "
      "fraction %.3f (clamp %.2f, %lld clamps); mean fluid velocity %.4f m/s down the slope (free "
      "acceleration: %.4f m/s); fluid kinetic energy %.3e J = %.3f of free acceleration's; bed: "
      "largest lift %.3f mm, largest horizontal shift %.3f mm, lowest centre %.3f r above the "
      "floor\n",
      p.size(), f.size(), w.steps, t, sim.coupling().min_fluid_fraction_seen(),
      sim.coupling().params().min_fluid_fraction, sim.coupling().clamped_total(), ux, gx * t, ke,
      ke / ke_free, 1e3 * lift, 1e3 * shift, below);
  EXPECT_LT(sim.coupling().min_fluid_fraction_seen(), 0.6) << "the bed is not packed";
  EXPECT_GT(ux, 0.2 * gx * t) << "the water does not flow";
  EXPECT_LT(ke, 1.05 * ke_free) << "more kinetic energy than free acceleration gives";
  EXPECT_LT(lift, 0.5e-3) << "a bed particle was lifted";
  EXPECT_LT(shift, 0.5 * 0.004) << "a bed particle moved by half a diameter";
  EXPECT_GT(below, 0.9) << "a bed particle went into the floor";
  EXPECT_EQ(sim.fluid().removed(), 0);
}

TEST(HardCases, ANearNeutralMixtureSeparatesSlowlyWithoutDrift) {
  Logger log = quiet();
  Simulation sim(load_case(hard_case("near_neutral")), log);
  double z0[2] = {0, 0}, x0[2] = {0, 0}, y0[2] = {0, 0};
  bool first = true;
  const Watch w = run(sim, true, [&](Simulation& s) {
    if (!first) return;
    first = false;
    for (int c = 0; c < 2; ++c)
      z0[c] = solids_mean(s, c, 2), x0[c] = solids_mean(s, c, 0), y0[c] = solids_mean(s, c, 1);
  });
  ASSERT_TRUE(w.failure.empty()) << w.failure;
  double dz[2], drift = 0.0;
  for (int c = 0; c < 2; ++c) {
    dz[c] = solids_mean(sim, c, 2) - z0[c];
    drift = std::max({drift, std::abs(solids_mean(sim, c, 0) - x0[c]),
                      std::abs(solids_mean(sim, c, 1) - y0[c])});
  }
  std::printf(
      "near-neutral 990 / 1010 kg/m^3: %lld steps to %.2f s; mean height change light %+.3f mm, "
      "heavy %+.3f mm; largest horizontal drift of a class's mean %.3f mm; fastest solid %.4f "
      "m/s, fastest fluid %.4f m/s; closest approach to a wall %.2f r\n",
      w.steps, sim.time(), 1e3 * dz[0], 1e3 * dz[1], 1e3 * drift, w.vmax_solid, w.vmax_fluid,
      w.solid_clearance);
  EXPECT_GT(dz[0], 0.0) << "the 990 kg/m^3 spheres must rise";
  EXPECT_LT(dz[1], 0.0) << "the 1010 kg/m^3 spheres must sink";
  EXPECT_LT(drift, 0.5 * std::min(std::abs(dz[0]), std::abs(dz[1])))
      << "sideways drift from noise as large as the separation";
  EXPECT_LT(w.vmax_solid, 0.05) << "faster than buoyancy can make them";
  EXPECT_GT(w.solid_clearance, 0.5);
  EXPECT_EQ(sim.fluid().removed(), 0);
}

TEST(HardCases, VeryLightSpheresReleasedUnderWaterComeToRestFloating) {
  Logger log = quiet();
  Simulation sim(load_case(hard_case("near_neutral"), "light"), log);
  const double level = 0.05, d = 0.004, rho_f = 1000.0, g = 9.81;
  // Under water the spheres' weight is offset by buoyancy: the energy that is conserved or lost
  // is the kinetic energy of both phases plus the spheres' potential energy of their reduced
  // weight (m - rho_f V) g z. The scale is what the rise to the still level releases.
  auto buoyant_energy = [&](Simulation& s) {
    const SolidParticles& p = s.solids().particles();
    double e = s.solids().kinetic_energy() + s.fluid().kinetic_energy();
    for (std::size_t i = 0; i < p.size(); ++i)
      e += (p.mass[i] - rho_f * 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3)) * g * p.x[i].z();
    return e;
  };
  double top = -1e300, scale = 0.0, e0 = 0.0, e_max = -1e300;
  const Watch w = run(sim, true, [&](Simulation& s) {
    const double e = buoyant_energy(s);
    if (scale == 0.0) {
      const SolidParticles& p = s.solids().particles();
      for (std::size_t i = 0; i < p.size(); ++i)
        scale += (rho_f * 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3) - p.mass[i]) * g *
                 (level - p.x[i].z());
      e0 = e;
    }
    e_max = std::max(e_max, e);
    for (const Vec3& x : s.solids().particles().x) top = std::max(top, x.z());
  });
  ASSERT_TRUE(w.failure.empty()) << w.failure;
  const SolidParticles& p = sim.solids().particles();
  double low = 1e300, v_end = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    low = std::min(low, p.x[i].z());
    v_end = std::max(v_end, p.v[i].norm());
  }
  std::printf(
      "light 300 kg/m^3 released at 8-25 mm depth: %zu spheres, %lld steps to %.2f s; fastest "
      "%.3f m/s; highest centre %.2f mm above the still level, lowest at the end %.2f mm (level "
      "%.0f mm); fastest at the end %.4f m/s; energy (kinetic + buoyant weight's potential): "
      "largest rise %.4f, end %+.4f of the %.3e J the rise releases\n",
      p.size(), w.steps, sim.time(), w.vmax_solid, 1e3 * (top - level), 1e3 * low, 1e3 * level,
      v_end, (e_max - e0) / scale, (buoyant_energy(sim) - e0) / scale, scale);
  EXPECT_GT(low, level - 1.5 * d) << "a light sphere did not surface";
  EXPECT_LT(top, level + 2.0 * d) << "a light sphere was thrown out of the water";
  EXPECT_LT(v_end, 0.05) << "not at rest at the surface";
  EXPECT_LT((e_max - e0) / scale, 0.05) << "the energy rose above its start";
  EXPECT_GT(w.solid_clearance, 0.5);
  EXPECT_EQ(sim.fluid().removed(), 0);
}

TEST(HardCases, AWallThinnerThanTheKernelSupportHoldsTheWater) {
  Logger log = quiet();
  Simulation sim(load_case(hard_case("thin_wall")), log);
  constexpr double kDividerFace = 0.051;  // the dry side of the 2 mm plate
  double farthest = -1e300;
  const Watch w = run(sim, true, [&](Simulation& s) {
    for (const Vec3& x : s.fluid().particles().x) farthest = std::max(farthest, x.x());
  });
  ASSERT_TRUE(w.failure.empty()) << w.failure;
  const sph::FluidSystem& f = sim.fluid();
  const double support = 2.0 * f.params().h;
  double top = -1e300;
  for (const Vec3& x : f.particles().x) top = std::max(top, x.z());
  std::printf(
      "thin wall: plate 2 mm thick, kernel support %.1f mm; %zu fluid particles, %lld steps to "
      "%.2f s; farthest fluid centre x = %.2f mm (dry side from %.0f mm); %lld put back from a "
      "wall, %lld lost; fastest fluid %.4f m/s (sqrt(g H) = %.3f); highest centre %.1f mm\n",
      1e3 * support, f.particles().size(), w.steps, sim.time(), 1e3 * farthest, 1e3 * kDividerFace,
      f.pushed_back(), f.removed(), w.vmax_fluid, std::sqrt(9.81 * 0.08), 1e3 * top);
  EXPECT_LT(farthest, kDividerFace - 1e-4) << "water leaked through the thin wall";
  // Held by pressure, by the one-sided wall particles behind the plate, not by the keep-out.
  EXPECT_GT(f.wall_particles().one_sided, 0u);
  EXPECT_EQ(f.pushed_back(), 0);
  EXPECT_EQ(f.removed(), 0);
  EXPECT_LT(w.vmax_fluid, 0.1 * std::sqrt(9.81 * 0.08)) << "the water does not stand still";
}

TEST(HardCases, TheDrumTurnsTenSecondsWithBoundedEnergyAndMemory) {
  Logger log = quiet();
  Simulation sim(load_case(hard_case("drum_long")), log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  constexpr double kR = 0.1, kHalfDepth = 0.025, kOmega = 1.5, kG = 9.81;
  const double v_bound = kOmega * kR + std::sqrt(2.0 * kG * 2.0 * kR);  // wall + a fall across
  double ke_a = 0.0, ke_b = 0.0, v_max = 0.0, outside = -1e300;
  int n_a = 0, n_b = 0;
  // The arrays keep their largest size (a high-water mark as the packing changes): what must
  // not happen is growth that goes on, so the most in 6-10 s is compared with the most in 2-6 s.
  std::size_t bytes_early = 0, bytes_late = 0;
  long long k = 0;
  std::string failure;
  try {
    while (sim.time() < 10.0 - 0.5 * sim.time_step()) {
      sim.advance();
      if (++k % 50 != 0) continue;
      const SolidParticles& p = sim.solids().particles();
      for (std::size_t i = 0; i < p.size(); ++i) {
        v_max = std::max(v_max, p.v[i].norm());
        const double r = std::hypot(p.x[i].x(), p.x[i].z());
        // How far a sphere's surface got past the drum's wall (positive) or its end plates.
        outside = std::max(
            {outside, r + p.radius[i] - kR, std::abs(p.x[i].y()) + p.radius[i] - kHalfDepth});
      }
      const double t = sim.time(), ke = sim.solids().kinetic_energy();
      if (t > 4.0 && t <= 7.0) ke_a += ke, ++n_a;
      if (t > 7.0) ke_b += ke, ++n_b;
      const std::size_t bytes = sim.solids().memory_bytes();
      if (t >= 2.0 && t <= 6.0) bytes_early = std::max(bytes_early, bytes);
      if (t > 6.0) bytes_late = std::max(bytes_late, bytes);
    }
  } catch (const InstabilityError& e) {
    failure = e.what();
  }
  ASSERT_TRUE(failure.empty()) << failure;
  ke_a /= std::max(n_a, 1);
  ke_b /= std::max(n_b, 1);
  const MemoryReport m = sim.memory();
  std::printf(
      "drum 10 s at %.1f rad/s: %lld steps, %zu spheres; fastest %.3f m/s (bound %.3f); deepest "
      "into the wall %.3f mm; mean kinetic energy %.4e J over 4-7 s, %.4e J over 7-10 s (ratio "
      "%.3f); solids' memory at most %zu bytes in 2-6 s, %zu in 6-10 s (%.0f bytes per "
      "particle); "
      "resident %.1f MB after set-up, %.1f MB at the end\n",
      kOmega, sim.steps(), sim.solids().particles().size(), v_max, v_bound, 1e3 * outside, ke_a,
      ke_b, ke_b / ke_a, bytes_early, bytes_late, m.bytes_per_solid(), m.resident_at_start / 1e6,
      m.resident_now / 1e6);
  EXPECT_EQ(sim.solids().particles().size(), 300u) << "the drum lost spheres";
  EXPECT_LT(v_max, v_bound);
  EXPECT_LT(outside, 0.5 * 0.002) << "a sphere went half its radius into the drum's wall";
  EXPECT_GT(ke_b, 0.6 * ke_a);
  EXPECT_LT(ke_b, 1.6 * ke_a) << "the kinetic energy drifts";
  // One array doubling its capacity is up to about 5 % of the total: a quarter more is growth.
  EXPECT_LE(bytes_late, bytes_early + bytes_early / 4) << "the solids' memory keeps growing";
}
