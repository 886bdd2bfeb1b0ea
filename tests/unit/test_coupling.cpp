// The coupling's pieces: the Di Felice drag law against the reference terminal velocities and
// the hindered-settling balance, the registry, the fluid fraction of an isolated sphere (the
// eps_self table of the reference notes), the exchange of momentum summing to zero, and bad
// [coupling] input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "support/fluid_cases.hpp"
#include "support/reference.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/dem/particles.hpp"
#include "wetsep/models/drag.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

TEST(DragLaw, DiFeliceBalancesTheBuoyantWeightAtTheReferenceTerminalVelocity) {
  const test::Table t = test::read_table("terminal_velocity_difelice.csv");
  ASSERT_GE(t.rows.size(), 4u);
  const double d = 0.004, g = 9.81, rho_f = 1000.0, V = kPi / 6 * d * d * d;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const double rho_p = t.num(r, "rho_p_kg_m3"), v = t.num(r, "v_t_m_s");
    coupling::DragInput in;
    in.diameter = d;
    in.u_rel = Vec3(0, 0, v);  // fluid moving up past the particle = particle sinking at v
    const coupling::DragResult res = coupling::di_felice_drag(in);
    const double weight = std::abs(rho_p - rho_f) * V * g;
    EXPECT_NEAR(res.force.z() / weight, 1.0, 2e-4) << "rho_p = " << rho_p;
    EXPECT_NEAR(res.reynolds / t.num(r, "Re_t"), 1.0, 2e-4) << "rho_p = " << rho_p;
    EXPECT_NEAR(coupling::dallavalle_cd(res.reynolds), t.num(r, "Cd_t"), 1e-4);
    EXPECT_NEAR(coupling::di_felice_chi(res.reynolds), t.num(r, "chi_t"), 1e-4);
  }
}

TEST(DragLaw, DiFeliceBalancesTheHinderedWeightAtTheReferenceSlip) {
  // In a suspension of porosity eps the drag balances eps (rho_p - rho_f) V g.
  const test::Table t = test::read_table("hindered_settling_block_difelice.csv");
  int rows = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const double d = t.num(r, "d_m"), eps = t.num(r, "eps"), rho_f = t.num(r, "rho_f");
    coupling::DragInput in;
    in.diameter = d;
    in.rho_f = rho_f;
    in.mu = t.num(r, "mu_Pa_s");
    in.eps = eps;
    in.u_rel = Vec3(t.num(r, "slip_m_s"), 0, 0);
    const coupling::DragResult res = coupling::di_felice_drag(in);
    const double target = eps * std::abs(t.num(r, "rho_p") - rho_f) * kPi / 6 * d * d * d * 9.81;
    EXPECT_NEAR(res.force.x() / target, 1.0, 2e-3) << t.rows[r][0] << " eps = " << eps;
    EXPECT_NEAR(res.reynolds / t.num(r, "Re"), 1.0, 2e-3);
    ++rows;
  }
  EXPECT_GE(rows, 20);
}

// Schiller & Naumann: Stokes' law as Re -> 0 (the correction 0.15 Re^0.687 is 0.64 % at
// Re = 0.01), Newton's constant Cd = 0.44 above Re = 1000, nearly continuous there (the formula
// gives 0.438 at Re = 1000), a force that grows with the slip, and a terminal velocity of the
// paper's heavy sphere (4 mm, 1200 kg/m^3) above Di Felice's but within 20 % (Dallavalle's Cd lies
// above the standard curve at Re ~ 500).
TEST(DragLaw, SchillerNaumannSpansStokesToNewton) {
  const double d = 0.004, rho = 1000.0, mu = 1e-3;
  auto drag_at = [&](double re) {
    coupling::DragInput in;
    in.diameter = d;
    in.rho_f = rho;
    in.mu = mu;
    in.u_rel = Vec3(re * mu / (rho * d), 0.0, 0.0);
    return in;
  };
  const coupling::DragInput slow = drag_at(0.01);
  const double stokes = coupling::stokes_drag(slow).force.x();
  const double sn = coupling::schiller_naumann_drag(slow).force.x();
  std::printf("[schiller-naumann] Re = 0.01: %.4f x Stokes\n", sn / stokes);
  EXPECT_NEAR(sn / stokes, 1.0, 0.007);
  EXPECT_GT(sn, stokes);
  for (double re : {1500.0, 1e4, 1e5}) {
    const coupling::DragInput in = drag_at(re);
    const double u = in.u_rel.x();
    const double cd =
        coupling::schiller_naumann_drag(in).force.x() / (0.125 * rho * kPi * d * d * u * u);
    EXPECT_NEAR(cd, 0.44, 1e-12) << re;
  }
  const double below = coupling::schiller_naumann_cd(999.999),
               above = coupling::schiller_naumann_cd(1000.0);
  EXPECT_LT(std::abs(below - above) / above, 0.005);
  double last = 0.0;
  for (double re = 0.1; re < 2e4; re *= 1.3) {
    const double f = coupling::schiller_naumann_drag(drag_at(re)).force.x();
    EXPECT_GT(f, last) << re;
    last = f;
  }
  // Terminal velocity: drag = buoyant weight, by bisection on the slip.
  const double w = (1200.0 - rho) * kPi / 6.0 * d * d * d * 9.81;
  double lo = 0.0, hi = 1.0;
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    coupling::DragInput in = drag_at(1.0);
    in.u_rel = Vec3(mid, 0.0, 0.0);
    (coupling::schiller_naumann_drag(in).force.x() < w ? lo : hi) = mid;
  }
  const test::Table t = test::read_table("terminal_velocity_difelice.csv");
  double v_ref = 0.0;
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.num(r, "rho_p_kg_m3") == 1200.0) v_ref = t.num(r, "v_t_m_s");
  ASSERT_GT(v_ref, 0.0);
  std::printf("[schiller-naumann] terminal velocity %.4f m/s, Di Felice %.4f m/s (%+.1f %%)\n", lo,
              v_ref, 100.0 * (lo / v_ref - 1.0));
  EXPECT_GT(lo, v_ref);
  EXPECT_LT(lo / v_ref - 1.0, 0.2);
}

TEST(DragLaw, RegistryAndStokes) {
  EXPECT_STREQ(coupling::drag_law("di_felice").name, "di_felice");
  coupling::DragInput in;
  in.diameter = 1e-4;
  in.u_rel = Vec3(1e-3, 0, 0);
  const auto s = coupling::drag_law("stokes").fn(in);
  EXPECT_NEAR(s.force.x(), 3 * kPi * 1e-3 * 1e-4 * 1e-3, 1e-18);
  EXPECT_NEAR(s.reynolds, 0.1, 1e-12);
  try {
    coupling::drag_law("beetstra_typo");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("di_felice"), std::string::npos) << e.what();
  }
  // No relative velocity, no drag (and no division by zero).
  in.u_rel.setZero();
  EXPECT_EQ(coupling::di_felice_drag(in).force.norm(), 0.0);
}

namespace {

// A cube of fluid particles on a lattice (at rest, uniform density) and some spheres.
struct Scenario {
  sph::FluidParticles f;
  sph::WallParticles w;
  SolidParticles s;
};

Scenario lattice_and_spheres(int n, double dx, const std::vector<Vec3>& centres, double d) {
  Scenario u;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        u.f.x.push_back(dx * Vec3(i + 0.5, j + 0.5, k + 0.5));
        u.f.v.push_back(Vec3(jitter(rng), jitter(rng), jitter(rng)));
        u.f.a.push_back(Vec3::Zero());
        u.f.a_p.push_back(Vec3(jitter(rng), jitter(rng), 9.81 + jitter(rng)));
        u.f.rho.push_back(1000.0);
        u.f.drho.push_back(0.0);
        u.f.p.push_back(100.0 * jitter(rng));
        u.f.mass.push_back(1000.0 * dx * dx * dx);
        u.f.eps.push_back(1.0);
        u.f.id.push_back(u.f.id.size());
      }
  for (std::size_t i = 0; i < centres.size(); ++i)
    u.s.add(i, 0, 0, 0.5 * d, 1200.0, centres[i], Vec3(0.01 * i, 0.0, -0.05));
  return u;
}

}  // namespace

TEST(Coupling, FluidFractionOfAnIsolatedSphere) {
  // eps at the sphere's centre = 1 - (pi d^3/6) W(0, h_c): 0.935 at h_c = 1.5 d, 0.973 at 2 d.
  const double d = 0.004, dx = 0.002;
  for (double ratio : {1.5, 2.0, 3.0}) {
    Scenario u = lattice_and_spheres(24, dx, {Vec3(0.024, 0.024, 0.024)}, d);
    coupling::CouplingParams cp;
    cp.h_c = ratio * d;
    coupling::Coupling c(cp, Box{Vec3::Zero(), Vec3::Constant(24 * dx)});
    c.update_fluid_fraction(u.s, u.f);
    u.f.eps = c.fluid_fraction();
    const double expected = 1.0 - kPi / 6 * d * d * d * sph::WendlandC2::w(0.0, cp.h_c);
    double at_centre = 0.0, lowest = 1.0, deficit = 0.0;
    for (std::size_t a = 0; a < u.f.size(); ++a) {
      lowest = std::min(lowest, u.f.eps[a]);
      deficit += (1.0 - u.f.eps[a]) * dx * dx * dx;
      if ((u.f.x[a] - Vec3::Constant(0.025)).norm() < 1e-9) at_centre = u.f.eps[a];
    }
    // A lattice point one spacing from the centre: eps there is above the centre's value.
    (void)at_centre;
    std::printf(
        "h_c = %.1f d: eps at the centre %.4f, lowest on the lattice %.4f; solid volume "
        "recovered %.5f of pi d^3 / 6\n",
        ratio, expected, lowest, deficit / (kPi / 6 * d * d * d));
    EXPECT_GT(lowest, expected);
    EXPECT_NEAR(deficit / (kPi / 6 * d * d * d), 1.0, 2e-3);  // sum of (1 - eps) dV = V
  }
  EXPECT_NEAR(1.0 - kPi / 6 * 0.064 * sph::WendlandC2::w(0.0, 1.5 * 0.4), 0.935, 1e-3);
}

// An isolated sphere sinking at v through water that carries only its own return flow (the
// fluid's volume flux eps_a u_a = -(1 - eps_a) v balances the sphere's): `undisturbed` takes the
// sphere's own share out of the averaged fluid fraction and flux, so its drag is the isolated
// sphere's in still water (Di Felice at eps = 1, slip v) whatever h_c; without it the drag sees
// eps below 1 and the return flow as slip, more drag the smaller h_c. (Exact for one sphere:
// eps_a = 1 - V W_ai, so the averaged flux is -sigma v.)
TEST(Coupling, UndisturbedDragIsTheIsolatedSpheresAtAnyAveragingLength) {
  const double d = 0.004, dx = 0.002;
  const Vec3 v(0.0, 0.0, -0.12);
  coupling::DragInput still;
  still.diameter = d;
  still.u_rel = -v;
  const double isolated = coupling::di_felice_drag(still).force.z();
  for (double ratio : {1.0, 1.5, 3.0}) {
    for (bool undisturbed : {false, true}) {
      Scenario u = lattice_and_spheres(24, dx, {Vec3(0.0241, 0.0237, 0.0243)}, d);
      u.s.v[0] = v;
      for (Vec3& a_p : u.f.a_p) a_p = Vec3(0.0, 0.0, 9.81);
      coupling::CouplingParams cp;
      cp.h_c = ratio * d;
      cp.undisturbed = undisturbed;
      coupling::Coupling c(cp, Box{Vec3::Zero(), Vec3::Constant(24 * dx)});
      c.update_fluid_fraction(u.s, u.f);
      u.f.eps = c.fluid_fraction();
      for (std::size_t a = 0; a < u.f.size(); ++a) {
        u.f.rho[a] = 1000.0 * u.f.eps[a];  // superficial density, the lattice at rest
        u.f.mass[a] = u.f.rho[a] * dx * dx * dx;
        u.f.v[a] = -(1.0 - u.f.eps[a]) / u.f.eps[a] * v;
      }
      c.compute_forces(u.s, u.f, sph::WallParticles{});
      const double drag = c.state().drag[0].z() / isolated - 1.0;
      std::printf("h_c = %.1f d, undisturbed %s: drag %+.3f%% of the isolated sphere's, eps %.4f\n",
                  ratio, undisturbed ? "on " : "off", 100 * drag, c.state().eps[0]);
      if (undisturbed) {
        EXPECT_LT(std::abs(drag), 1e-12) << "h_c = " << ratio << " d";
      } else {
        EXPECT_GT(drag, 0.005);  // the own share seen as denser, faster-flowing fluid
      }
    }
  }
}

TEST(Coupling, ExchangedMomentumSumsToZero) {
  const double d = 0.004, dx = 0.003;
  std::vector<Vec3> centres;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u01(0.01, 0.05);
  for (int i = 0; i < 40; ++i) centres.push_back(Vec3(u01(rng), u01(rng), u01(rng)));
  for (bool periodic : {false, true}) {
    Scenario u = lattice_and_spheres(20, dx, centres, d);
    coupling::CouplingParams cp;
    cp.h_c = 2.0 * d;
    cp.wall_volume = dx * dx * dx;
    if (periodic) {
      cp.periodic = {true, true, true};
      cp.mean_pressure_gradient = true;
      cp.gravity = Vec3(0, 0, -9.81);
    }
    const Box box{Vec3::Zero(), Vec3::Constant(20 * dx)};
    coupling::Coupling c(cp, box);
    c.update_fluid_fraction(u.s, u.f);
    u.f.eps = c.fluid_fraction();
    c.compute_forces(u.s, u.f, u.w);
    const std::vector<Vec3>& accel = c.fluid_acceleration();
    Vec3 on_fluid = Vec3::Zero(), on_solids = Vec3::Zero();
    double scale = 0.0;
    for (std::size_t a = 0; a < u.f.size(); ++a) on_fluid += u.f.mass[a] * accel[a];
    for (const Vec3& F : c.state().force) on_solids += F, scale += F.norm();
    Vec3 weight = Vec3::Zero();  // what the mean gradient balances
    if (periodic) {
      double m = 0.0;
      for (double x : u.f.mass) m += x;
      for (double x : u.s.mass) m += x;
      weight = m * cp.gravity;
    }
    std::printf("%s: forces on the solids %.3e N in all; sum of the exchange %.2e N\n",
                periodic ? "periodic, mean gradient" : "open", scale,
                (on_fluid + on_solids + weight).norm());
    EXPECT_GT(scale, 0.0);
    EXPECT_LE((on_fluid + on_solids + weight).norm(), 1e-12 * std::max(scale, weight.norm()));
  }
}

// The coupling's sums against the direct sums over every pair: the fluid fraction at each fluid
// particle (eq. 4), at each solid the interpolated fluid velocity and fraction and the forces'
// fade from the completeness (fluid and wet wall particles), and the reaction on each fluid
// particle, while both phases move from call to call (some by less than the searches' skin,
// some by more: their kept rows of cells are taken or made anew). Agreement to round-off: the
// searches visit the pairs in another order than a direct sum does.
TEST(Coupling, SumsMatchTheDirectSumsOverAllPairsAsTheParticlesMove) {
  const double d = 0.004, dx = 0.003;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u01(0.005, 0.052), step(-1.0, 1.0);
  std::vector<Vec3> centres;
  for (int i = 0; i < 60; ++i) centres.push_back(Vec3(u01(rng), u01(rng), u01(rng)));
  Scenario u = lattice_and_spheres(16, dx, centres, d);
  // A floor of wall particles under the water, half of them wet.
  for (int j = 0; j < 16; ++j)
    for (int i = 0; i < 16; ++i) {
      u.w.x.push_back(dx * Vec3(i + 0.5, j + 0.5, -0.5));
      u.w.wet.push_back((i + j) % 2 ? 1.0 : 0.5);
      u.w.side_n.push_back(Vec3::Zero());
      u.w.side_d.push_back(Vec3::Zero());
    }
  coupling::CouplingParams cp;
  cp.h_c = 1.5 * d;
  cp.wall_volume = dx * dx * dx;
  const Box box{Vec3(-0.01, -0.01, -0.01), Vec3::Constant(0.06)};
  coupling::Coupling c(cp, box);
  const double support = 2.0 * cp.h_c;
  const auto w = [&](const Vec3& r) {
    return r.norm() < support ? sph::WendlandC2::w(r.norm(), cp.h_c) : 0.0;
  };
  double worst_eps = 0.0, worst_u = 0.0, worst_fade = 0.0, worst_reaction = 0.0;
  for (int round = 0; round < 6; ++round) {
    // Moves of up to 0.04 (rounds 1-3) or 0.4 (rounds 4-5) mm: within and beyond the skin
    // (2 % of the 12 mm support).
    const double move = round == 0 ? 0.0 : (round < 4 ? 4e-5 : 4e-4);
    for (Vec3& x : u.f.x) x += move * Vec3(step(rng), step(rng), step(rng));
    for (Vec3& x : u.s.x) x += move * Vec3(step(rng), step(rng), step(rng));
    c.update_fluid_fraction(u.s, u.f, u.w);
    u.f.eps = c.fluid_fraction();
    c.compute_forces(u.s, u.f, u.w);
    const coupling::SolidCouplingState& st = c.state();
    const std::size_t nf = u.f.size(), ns = u.s.size();
    for (std::size_t a = 0; a < nf; ++a) {
      double e = 1.0;
      for (std::size_t i = 0; i < ns; ++i) e -= kPi / 6 * d * d * d * w(u.f.x[a] - u.s.x[i]);
      worst_eps = std::max(worst_eps, std::abs(std::max(e, cp.min_fluid_fraction) - u.f.eps[a]));
    }
    // At the solids, and the reaction from them.
    std::vector<double> S(ns, 0.0), share(ns, 0.0);
    Vec3 residual = Vec3::Zero();
    for (std::size_t i = 0; i < ns; ++i) {
      double s = 0.0, s_eps = 0.0, s_rho = 0.0, cw = 0.0;
      Vec3 s_u = Vec3::Zero(), s_grad = Vec3::Zero();
      for (std::size_t a = 0; a < nf; ++a) {
        const double wv = u.f.mass[a] / u.f.rho[a] * w(u.s.x[i] - u.f.x[a]);
        s += wv, s_u += wv * u.f.v[a], s_eps += wv * u.f.eps[a];
        s_rho += wv * u.f.rho[a] / u.f.eps[a];
        s_grad += wv * u.f.rho[a] * u.f.a_p[a];
      }
      for (std::size_t q = 0; q < u.w.size(); ++q)
        cw += cp.wall_volume * u.w.wet[q] * w(u.s.x[i] - u.w.x[q]);
      S[i] = s;
      if (s > 0.0) {
        worst_u = std::max(worst_u, (s_u / s - st.fluid_velocity[i]).norm());
        worst_u = std::max(worst_u, std::abs(s_eps / s - st.eps[i]));
        const double fade = std::min(1.0, (s + cw) / 0.95);
        worst_fade = std::max(worst_fade, std::abs(fade - st.submerged[i]));
        share[i] = kPi / 6 * d * d * d * st.submerged[i] / s;
        const Vec3 given = share[i] * s_grad;
        residual += (1000.0 * s / s_rho) * given - given;
      }
    }
    double mass = 0.0;
    for (double m : u.f.mass) mass += m;
    double scale = 0.0;
    for (std::size_t a = 0; a < nf; ++a) {
      const double va = u.f.mass[a] / u.f.rho[a];
      Vec3 f = Vec3::Zero();
      double sh = 0.0;
      for (std::size_t i = 0; i < ns; ++i)
        if (S[i] > 0.0) {
          const double wv = va * w(u.f.x[a] - u.s.x[i]);
          f -= wv / S[i] * st.drag[i];
          sh += share[i] * wv;
        }
      f -= sh * u.f.rho[a] * u.f.a_p[a];
      const Vec3 expected = f / u.f.mass[a] - residual / mass;
      scale = std::max(scale, expected.norm());
      worst_reaction = std::max(worst_reaction, (expected - c.fluid_acceleration()[a]).norm());
    }
    worst_reaction /= scale;
  }
  std::printf(
      "largest differences from the direct sums: eps %.2e, at the solids %.2e (velocity "
      "and fraction), fade %.2e, reaction %.2e of the largest\n",
      worst_eps, worst_u, worst_fade, worst_reaction);
  EXPECT_LT(worst_eps, 1e-13);
  EXPECT_LT(worst_u, 1e-13);
  EXPECT_LT(worst_fade, 1e-13);
  EXPECT_LT(worst_reaction, 1e-11);
}

namespace {
InputError case_error(const std::vector<std::pair<std::string, std::string>>& set) {
  try {
    Scene s = test::load_validation_case("settling_sphere", set);
    Logger log;
    Simulation sim(s, log);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("", 0, 0, "", "");
}
}  // namespace

TEST(CouplingInput, UnknownDragLawNamesTheKey) {
  const InputError e = case_error({{"drag", "\"di_felise\""}});
  EXPECT_EQ(e.key(), "coupling.drag");
  EXPECT_NE(std::string(e.what()).find("di_felice"), std::string::npos) << e.what();
}

TEST(CouplingInput, MixtureWeightNeedsGravityAlongAPeriodicAxis) {
  const InputError e =
      case_error({{"drag", "\"di_felice\"\nmean_pressure_gradient = \"mixture_weight\""}});
  EXPECT_EQ(e.key(), "coupling.mean_pressure_gradient");
  EXPECT_NE(std::string(e.what()).find("periodic"), std::string::npos) << e.what();
}

TEST(CouplingInput, CouplingWithoutFluidIsAnError) {
  const std::string text = R"([run]
end_time = 0.1
[[materials]]
name = "m"
[[solids.class]]
name = "a"
density = 1200.0
diameter = 0.004
material = "m"
count = 1
insertion = { region = { min = [0, 0, 0], max = [0.01, 0.01, 0.01] } }
[coupling]
drag = "stokes"
)";
  try {
    load_case_from_string(text, "dry.toml");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "coupling");
    EXPECT_EQ(e.line(), 12);
    EXPECT_NE(std::string(e.what()).find("[fluid]"), std::string::npos) << e.what();
  }
}

TEST(CouplingInput, SmallAveragingLengthWarnsWithTheRecommendation) {
  std::vector<std::string> warnings;
  Logger log([&](LogLevel l, const std::string& m) {
    if (l == LogLevel::warning) warnings.push_back(m);
  });
  Simulation sim(test::load_validation_case("settling_sphere",
                                            {{"drag", "\"di_felice\"\naveraging_length = 0.004"}}),
                 log);
  ASSERT_TRUE(sim.has_coupling());
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("0.0066"), std::string::npos) << warnings[0];  // 1.65 d
  EXPECT_NE(warnings[0].find("0.78"), std::string::npos) << warnings[0];    // eps_self at 1 d
}

TEST(CouplingInput, LatticeInsertionChecksSpacingAndCount) {
  auto err = [](const std::string& text) {
    try {
      load_case_from_string(text, "lattice.toml");
    } catch (const InputError& e) {
      return std::string(e.key()) + ": " + e.what();
    }
    return std::string("no error");
  };
  const std::string base = R"([run]
end_time = 0.1
[[materials]]
name = "m"
[[solids.class]]
name = "a"
density = 1200.0
diameter = 0.004
material = "m"
)";
  EXPECT_NE(err(base + "count = 8\ninsertion = { kind = \"lattice\", spacing = 0.003, region = { "
                       "min = [0, 0, 0], max = [0.02, 0.02, 0.02] } }")
                .find("solids.class[0].insertion.spacing"),
            std::string::npos);
  EXPECT_NE(err(base + "count = 200\ninsertion = { spacing = 0.005, region = { min = [0, 0, 0], "
                       "max = [0.02, 0.02, 0.02] } }")
                .find("holds 64"),
            std::string::npos);
  EXPECT_NE(err(base + "count = 8\ninsertion = { spacing = 0.005, rate = 10.0, end = 1.0, region "
                       "= { min = [0, 0, 0], max = [0.02, 0.02, 0.02] } }")
                .find("spacing"),
            std::string::npos);
}
