// Single sphere, d = 4 mm, released from rest in still water (cases/validation/settling_sphere.
// toml, two-way coupled, Di Felice drag): the plateau velocity against the terminal velocity of
// ../shared/reference/terminal_velocity_difelice.csv for 1200 and 1100 (sinking) and 900 and 800
// (rising), and the time to 95 % of it against the reference's value without added mass; the
// plateau error for averaging lengths h_c = 1.5, 2 and 3 d; a sphere of the fluid's density
// stays where it is released; coupling.undisturbed takes the sphere's own share out of the drag.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "support/fluid_cases.hpp"
#include "support/reference.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/validation/settling.hpp"

using namespace wetsep;

namespace {

// 1.5 d: 1025 fluid particles in the column. The plateau error is set by the averaging length
// h_c = 3 d, not by the fluid's spacing (wetsep bench --suite settling: 1.06 % at 6 mm, 0.82 % at
// 4 mm, 0.74 % at 3 mm, for 1, 9 and 27 times the CPU time).
constexpr double kCiSpacing = 0.006;
constexpr double kWindow = 0.15;  // s: the plateau is averaged over [t99, t99 + kWindow]

struct Outcome {
  double v = 0.0, err = 0.0, t95 = 0.0, t95_err = 0.0;
  validation::TerminalReference ref;
  validation::SettlingHistory h;
};

Outcome settle(double rho_p, double dx, std::optional<double> h_c = std::nullopt,
               double period = 0.048, bool undisturbed = false) {
  Outcome o;
  o.ref = validation::read_terminal_velocity(test::reference_path("terminal_velocity_difelice.csv"),
                                             rho_p);
  Scene scene = load_case(test::validation_case_path("settling_sphere"));
  validation::SettlingOptions opt;
  opt.density = rho_p;
  opt.spacing = dx;
  opt.averaging_length = h_c;
  opt.period = period;
  opt.end_time = o.ref.t99 + kWindow + 0.005;
  validation::configure_settling(scene, opt);
  scene.coupling.undisturbed = undisturbed;
  Logger log([](LogLevel, const std::string&) {});
  Simulation sim(scene, log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  o.h = validation::record_settling(sim, opt.end_time);
  o.v = validation::plateau_velocity(o.h, o.ref.t99, o.ref.t99 + kWindow);
  const double signed_ref = o.ref.sinks ? -o.ref.v_t : o.ref.v_t;
  o.err = o.v / signed_ref - 1.0;
  o.t95 = validation::time_to_fraction(o.h, o.ref.v_t, 0.95);
  o.t95_err = o.t95 / o.ref.t95 - 1.0;
  return o;
}

}  // namespace

TEST(CoupledSettling, TerminalVelocityOfFourDensities) {
  std::map<double, double> err;
  for (double rho : {1200.0, 1100.0, 900.0, 800.0}) {
    const Outcome o = settle(rho, kCiSpacing);
    err[rho] = o.err;
    std::printf(
        "settling sphere rho_p = %.0f, dx = %.4g m (%zu fluid, %lld steps, %.1f s): plateau "
        "%.5f m/s over [t99, t99 + %.2f s] against %.5f m/s: error %+.2f%%; t95 %.4f s against "
        "%.4f s (no added mass): %+.1f%%\n",
        rho, kCiSpacing, o.h.fluid_particles, o.h.steps, o.h.wall_seconds, o.v, kWindow,
        o.ref.sinks ? -o.ref.v_t : o.ref.v_t, 100 * o.err, o.t95, o.ref.t95, 100 * o.t95_err);
    EXPECT_LE(std::abs(o.err), 0.03) << "rho_p = " << rho;
    EXPECT_LE(std::abs(o.t95_err), 0.15) << "rho_p = " << rho;
  }
  // coupling.undisturbed (the drag without the sphere's own share of the averaged fluid fraction
  // and flux) against the same runs without it. Each pair of the same buoyant weight, heavy and
  // light (1200/800, 1100/900), splits into a symmetric part (e_heavy + e_light)/2, both too
  // slow or both too fast: what the sphere's own share does, and an antisymmetric part (e_light -
  // e_heavy)/2, the light too fast and the heavy too slow: an upward push the correction does
  // not touch. Measured at 6 mm: symmetric -0.48/-0.56 % without, +0.08/0.00 % with;
  // antisymmetric 0.59/1.07 % with and without (docs/models.md, "The sphere's own
  // disturbance").
  for (auto [heavy, light] : {std::pair{1200.0, 800.0}, std::pair{1100.0, 900.0}}) {
    const double on_h = settle(heavy, kCiSpacing, std::nullopt, 0.048, true).err;
    const double on_l = settle(light, kCiSpacing, std::nullopt, 0.048, true).err;
    const double sym_off = 0.5 * (err[heavy] + err[light]), sym_on = 0.5 * (on_h + on_l);
    const double anti_off = 0.5 * (err[light] - err[heavy]), anti_on = 0.5 * (on_l - on_h);
    std::printf(
        "%.0f/%.0f with coupling.undisturbed: errors %+.2f%%/%+.2f%%; symmetric part %+.2f%% "
        "(without: %+.2f%%), antisymmetric %+.2f%% (without: %+.2f%%)\n",
        heavy, light, 100 * on_h, 100 * on_l, 100 * sym_on, 100 * sym_off, 100 * anti_on,
        100 * anti_off);
    EXPECT_LE(std::abs(on_h), 0.03);
    EXPECT_LE(std::abs(on_l), 0.03);
    EXPECT_LE(std::abs(sym_on), 0.0025) << heavy << "/" << light;
    EXPECT_LT(std::abs(sym_on), 0.5 * std::abs(sym_off)) << heavy << "/" << light;
    EXPECT_NEAR(anti_on, anti_off, 0.002) << heavy << "/" << light;
  }
}

TEST(CoupledSettling, AveragingLengthTable) {
  // The plateau error of the 1200 sphere for h_c = 1.5, 2 and 3 d at the CI spacing (1.5 d is
  // the smallest h_c with 4 fluid particles across the averaging volume 4 h_c there). The table
  // of docs/models.md, at dx = d, comes from `wetsep bench --suite terms`.
  const double d = 0.004;
  double err3 = 1.0;
  std::vector<double> errs;
  for (double ratio : {1.5, 2.0, 3.0}) {
    // 3 d is the default: the row of TerminalVelocityOfFourDensities, run again here so that the
    // table stands on its own.
    const Outcome o = settle(1200.0, kCiSpacing, ratio * d, 0.048);
    char t95[32] = "never reaches 95 %";
    if (o.t95 > 0) std::snprintf(t95, sizeof t95, "%+.1f%%", 100 * o.t95_err);
    std::printf(
        "averaging length h_c = %.1f d (dx = %.4g m): plateau %.5f m/s, error %+.2f%%, "
        "t95 %s\n",
        ratio, kCiSpacing, o.v, 100 * o.err, t95);
    if (ratio == 3.0) err3 = o.err;
    errs.push_back(std::abs(o.err));
  }
  // The default (3 d) within the CI tolerance; each smaller h_c is worse.
  EXPECT_LE(std::abs(err3), 0.03);
  for (std::size_t k = 1; k < errs.size(); ++k) EXPECT_LT(errs[k], errs[k - 1]);
}

TEST(CoupledSettling, NeutralSphereStaysPut) {
  // A sphere of the water's density, released at rest at mid-depth, for 1 s.
  Scene scene = load_case(test::validation_case_path("settling_sphere"));
  validation::SettlingOptions opt;
  opt.density = scene.fluid->density;
  opt.spacing = kCiSpacing;
  opt.end_time = 1.0;
  opt.start_z = 0.05;
  validation::configure_settling(scene, opt);
  Logger log([](LogLevel, const std::string&) {});
  Simulation sim(scene, log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  const double z0 = sim.solids().particles().x[0].z();
  const validation::SettlingHistory h = validation::record_settling(sim, opt.end_time);
  double vmax = 0.0;
  for (double v : h.v) vmax = std::max(vmax, std::abs(v));
  const double drift = std::abs(h.z.back() - z0) / h.t.back();
  const double limit = 0.01 * 0.08061;  // 1 % of the smallest terminal velocity
  std::printf(
      "neutral sphere (rho_p = rho_f) over %.2f s: drift %.3g m/s = %.2f%% of 0.0806 "
      "m/s (displacement %.3g m), largest |v| %.3g m/s\n",
      h.t.back(), drift, 100 * drift / 0.08061, h.z.back() - z0, vmax);
  EXPECT_GE(h.t.back(), 1.0);
  EXPECT_LE(drift, limit);
}

namespace {

struct Track {
  validation::SettlingHistory h;
  double level = 0.0, radius = 0.0, h_c = 0.0;
};

Track release(double rho_p, double z0, double t_end) {
  Scene scene = load_case(test::validation_case_path("settling_sphere"));
  validation::SettlingOptions opt;
  opt.density = rho_p;
  opt.spacing = kCiSpacing;
  opt.end_time = t_end;
  opt.start_z = z0;
  opt.period = 0.048;
  validation::configure_settling(scene, opt);
  Track tr;
  tr.level = scene.fluid->fills[0].box.max.z();
  tr.radius = 0.5 * scene.classes[0].size.diameter;
  Logger log([](LogLevel, const std::string&) {});
  Simulation sim(scene, log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  tr.h_c = sim.coupling().params().h_c;
  tr.h = validation::record_settling(sim, t_end);
  return tr;
}

}  // namespace

TEST(CoupledSettling, LightSphereFloatsHeavySphereRestsOnTheFloor) {
  // 800: released 35 mm under the surface, it rises, reaches the surface after ~0.3 s and
  // floats there; 1200: released 35 mm above the floor, it comes to rest on it.
  const Track up = release(800.0, 0.065, 1.0);
  double zmin = 1e9, zmax = -1e9, vmax = 0.0;
  for (std::size_t k = 0; k < up.h.t.size(); ++k)
    if (up.h.t[k] >= 0.7) {
      zmin = std::min(zmin, up.h.z[k]);
      zmax = std::max(zmax, up.h.z[k]);
      vmax = std::max(vmax, std::abs(up.h.v[k]));
    }
  std::printf(
      "light sphere (800) over 0.7-%.2f s: centre between %.4f and %.4f m (surface at "
      "%.4f m, h_c = %.4f m), largest |v| %.3g m/s\n",
      up.h.t.back(), zmin, zmax, up.level, up.h_c, vmax);
  EXPECT_GE(up.h.t.back(), 1.0);
  EXPECT_LT(zmax, up.level + up.radius);     // still in the water
  EXPECT_GT(zmin, up.level - 2.0 * up.h_c);  // at the surface, not under it
  EXPECT_LT(zmax - zmin, 2.0 * up.radius);   // no growing oscillation
  EXPECT_LT(vmax, 0.02);

  const Track down = release(1200.0, 0.035, 0.6);
  const double z_end = down.h.z.back(), v_end = std::abs(down.h.v.back());
  std::printf("heavy sphere (1200) at %.2f s: centre at %.5f m (radius %.4f m), |v| %.3g m/s\n",
              down.h.t.back(), z_end, down.radius, v_end);
  EXPECT_NEAR(z_end, down.radius, 0.1 * down.radius);
  EXPECT_LT(v_end, 1e-3);
}

TEST(CoupledSettling, MomentumOfFluidAndSolidsChangesOnlyByGravityAndWalls) {
  // Eight spheres settling in the column (periodic in x and y) for 0.15 s, none reaching the
  // floor: fluid plus solid momentum against its initial value plus gravity's and the walls'
  // impulse on the fluid, every step.
  Scene scene = load_case(test::validation_case_path("settling_sphere"));
  validation::SettlingOptions opt;
  opt.period = 0.048;
  opt.end_time = 0.15;
  validation::configure_settling(scene, opt);
  scene.classes[0].count = 8;
  scene.classes[0].insertion.region = Box{Vec3(0.012, 0.012, 0.062), Vec3(0.036, 0.036, 0.084)};
  Logger log([](LogLevel, const std::string&) {});
  Simulation sim(scene, log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  auto total = [&]() {
    Vec3 p = sim.fluid().momentum();
    const auto& s = sim.solids().particles();
    for (std::size_t i = 0; i < s.size(); ++i) p += s.mass[i] * s.v[i];
    return p;
  };
  double mass = 0.0;
  for (double m : sim.fluid().particles().mass) mass += m;
  for (double m : sim.solids().particles().mass) mass += m;
  const Vec3 p0 = total();
  double worst = 0.0, p_solids = 0.0, exchanged = 0.0;
  int contacts = 0;
  while (sim.time() < opt.end_time) {
    sim.advance();
    const Vec3 expected = p0 + mass * scene.run.gravity * sim.time() + sim.fluid().wall_impulse();
    worst = std::max(worst, (total() - expected).norm());
    const auto& s = sim.solids().particles();
    Vec3 ps = Vec3::Zero();
    for (std::size_t i = 0; i < s.size(); ++i) {
      ps += s.mass[i] * s.v[i];
      contacts += s.contacts[i];
    }
    p_solids = std::max(p_solids, ps.norm());
    exchanged =
        std::max(exchanged,
                 (sim.coupling().total_solid_force() + sim.coupling().total_fluid_force()).norm());
  }
  std::printf(
      "momentum (8 spheres, %zu fluid particles, %lld steps): largest deviation from "
      "p0 + M g t + wall impulse %.3g kg m/s = %.2g of the solids' momentum %.3g kg m/s; "
      "largest |sum of exchanged forces| %.3g N; %d contacts\n",
      sim.fluid().particles().size(), sim.steps(), worst, worst / p_solids, p_solids, exchanged,
      contacts);
  EXPECT_EQ(contacts, 0);
  EXPECT_LE(worst, 1e-6 * p_solids);
  EXPECT_LE(exchanged, 1e-12);
}
