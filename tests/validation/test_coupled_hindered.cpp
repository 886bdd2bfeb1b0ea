// Hindered settling of a porous block (cases/validation/hindered_settling.toml): spheres of
// 4 mm, density 1200, on a cubic lattice that moves as one rigid block through water, periodic in
// x, y, z, the mixture's weight carried by a mean pressure gradient. The slip velocity between
// the block and the mean fluid velocity, once steady, against the Di Felice solution of
// ../shared/reference/hindered_settling_block_difelice.csv for eps = 0.6, 0.7, 0.8, 0.9 (and the
// block velocity in a column with zero net volume flux, eps times the slip). The total momentum
// of the periodic box stays zero.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/fluid_cases.hpp"
#include "support/reference.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

struct Block {
  double slip = 0.0, eps = 0.0, momentum = 0.0, momentum_scale = 0.0;
  long long steps = 0;
  std::size_t solids = 0, fluid = 0;
};

// The block at porosity eps: n^3 spheres on a lattice of spacing s = d (pi/(6(1-eps)))^(1/3),
// the box n s wide, 10 fluid spacings across.
Block settle_block(double eps, int n, double t_end) {
  Scene s = load_case(test::validation_case_path("hindered_settling"));
  const double d = s.classes[0].size.diameter;
  const double sp = d * std::cbrt(kPi / (6.0 * (1.0 - eps)));
  const double L = n * sp;
  s.run.domain = Box{Vec3::Zero(), Vec3::Constant(L)};
  s.run.end_time = t_end;
  s.classes[0].count = n * n * n;
  s.classes[0].insertion.spacing = sp;
  s.classes[0].insertion.region = Box{Vec3::Zero(), Vec3::Constant(L * (1.0 + 1e-12))};
  s.fluid->fills[0].box = Box{Vec3::Zero(), Vec3::Constant(L)};
  s.fluid->spacing = L / 10.0;
  Logger log([](LogLevel, const std::string&) {});
  Simulation sim(s, log);
  RunOptions ro;
  ro.write_output = false;
  sim.initialize(ro);
  Block b;
  double p_max = 0.0, slip_sum = 0.0, span = 0.0;
  while (sim.time() < t_end) {
    const double t0 = sim.time();
    sim.advance();
    const auto& f = sim.fluid().particles();
    const auto& p = sim.solids().particles();
    double mf = 0.0;
    Vec3 pf = Vec3::Zero(), ps = Vec3::Zero();
    for (std::size_t a = 0; a < f.size(); ++a) mf += f.mass[a], pf += f.mass[a] * f.v[a];
    for (std::size_t i = 0; i < p.size(); ++i) ps += p.mass[i] * p.v[i];
    const double slip = p.v[0].z() - pf.z() / mf;
    b.momentum = std::max(b.momentum, (pf + ps).norm());
    p_max = std::max(p_max, ps.norm());
    if (sim.time() > 0.7 * t_end) {  // steady: the last 30 % of the run
      slip_sum += slip * (sim.time() - t0);
      span += sim.time() - t0;
    }
  }
  b.slip = -slip_sum / span;
  b.momentum_scale = p_max;
  b.eps = 1.0 - n * n * n * kPi * d * d * d / 6.0 / (L * L * L);
  b.steps = sim.steps();
  b.solids = sim.solids().particles().size();
  b.fluid = sim.fluid().particles().size();
  return b;
}

}  // namespace

TEST(CoupledHindered, BlockSlipVelocityAgainstDiFelice) {
  const test::Table ref = test::read_table("hindered_settling_block_difelice.csv");
  struct Case {
    double eps;
    int n;
  };
  // n: spheres across, the box at least twice the averaging support 2 h_c = 24 mm.
  for (const Case c : {Case{0.6, 11}, Case{0.7, 10}, Case{0.8, 9}, Case{0.9, 7}}) {
    double slip_ref = 0.0, v_block = 0.0;
    for (std::size_t r = 0; r < ref.rows.size(); ++r)
      if (ref.rows[r][ref.col("case")] == "markauskas_S1_heavy" &&
          std::abs(ref.num(r, "eps") - c.eps) < 1e-9)
        slip_ref = ref.num(r, "slip_m_s"), v_block = ref.num(r, "v_block_m_s");
    ASSERT_GT(slip_ref, 0.0) << "no reference row for eps = " << c.eps;
    const Block b = settle_block(c.eps, c.n, 0.3);
    const double err = b.slip / slip_ref - 1.0;
    std::printf(
        "hindered settling eps = %.3f (%zu spheres, %zu fluid, %lld steps): slip %.5f m/s against "
        "%.5f m/s: error %+.2f%% (block velocity at zero volume flux %.5f against %.5f m/s); "
        "largest |total momentum| %.2e kg m/s = %.1e of the block's\n",
        b.eps, b.solids, b.fluid, b.steps, b.slip, slip_ref, 100 * err, b.eps * b.slip, v_block,
        b.momentum, b.momentum / b.momentum_scale);
    EXPECT_NEAR(b.eps, c.eps, 1e-9);
    EXPECT_LE(std::abs(err), 0.05) << "eps = " << c.eps;
    EXPECT_LE(b.momentum, 1e-6 * b.momentum_scale) << "eps = " << c.eps;
  }
}
