// Dam break against Martin & Moyce (1952), n^2 = 2 (../shared/reference/martin_moyce_1952.csv,
// MM Table 2): the surge front Z = x_front / a against T = t sqrt(2 g / a), for T up to 3, from
// the shipped case cases/validation/dam_break.toml (quasi-2-D slab, periodic in y). The error is
// the relative deviation (Z_sim - Z_exp) / Z_exp, as mean of its magnitude and maximum, raw
// (simulation released at T = 0, the target) and with the gate-lag treatment of the CSV header
// (simulated time shifted by +0.175 in T, as Lethe does), printed for information.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "support/fluid_cases.hpp"
#include "support/reference.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

constexpr double kA = 0.05715;  // column width, m (2.25 in)

struct Front {
  std::vector<double> T, Z;
  double at(double t) const {  // linear interpolation in T
    if (t <= T.front()) return Z.front();
    for (std::size_t i = 1; i < T.size(); ++i)
      if (T[i] >= t) return Z[i - 1] + (Z[i] - Z[i - 1]) * (t - T[i - 1]) / (T[i] - T[i - 1]);
    return Z.back();
  }
};

// Surge front: the largest x of the water, the lattice particle's half spacing included, so
// that Z(0) = 1.
Front run_front(const Scene& scene, double t_end) {
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  const double dx = scene.fluid->spacing;
  const double g = -scene.run.gravity.z();
  Front f;
  auto record = [&]() {
    double xmax = -1e300;
    for (const Vec3& x : sim.fluid().particles().x) xmax = std::max(xmax, x.x());
    f.T.push_back(sim.time() * std::sqrt(2.0 * g / kA));
    f.Z.push_back((xmax + 0.5 * dx) / kA);
  };
  record();
  while (sim.time() < t_end) {
    sim.advance();
    record();
  }
  EXPECT_EQ(sim.fluid().removed(), 0) << "water left the domain";
  return f;
}

struct Deviation {
  double mean = 0.0, max = 0.0;
  int points = 0;
};

Deviation compare(const Front& f, double shift) {
  const test::Table t = test::read_table("martin_moyce_1952.csv");
  Deviation d;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    if (t.rows[r][t.col("n_squared")] != "2" || t.rows[r][t.col("quantity")] != "front_Z" ||
        t.rows[r][t.col("source")] != "MM_T2")
      continue;
    const double T = t.num(r, "time_value"), Z = t.num(r, "value");
    if (T > 3.0) continue;
    const double z = f.at(T - shift);
    const double e = std::abs(z - Z) / Z;
    d.mean += e;
    d.max = std::max(d.max, e);
    ++d.points;
  }
  d.mean /= std::max(d.points, 1);
  return d;
}

}  // namespace

TEST(DamBreak, SurgeFrontFollowsMartinMoyce) {
  const Scene scene = test::load_validation_case("dam_break");
  const double t3 = 3.0 / std::sqrt(2.0 * 9.81 / kA);  // T = 3
  const Front f = run_front(scene, t3 + 0.002);
  const Deviation raw = compare(f, 0.0), lag = compare(f, 0.175);
  std::printf(
      "dam break (dx = a/%.0f, %d points of MM Table 2, T <= 3): raw mean %.2f%% max "
      "%.2f%%; with gate lag +0.175: mean %.2f%% max %.2f%%\n",
      kA / scene.fluid->spacing, raw.points, 100 * raw.mean, 100 * raw.max, 100 * lag.mean,
      100 * lag.max);
  for (double T : {0.5, 1.0, 1.5, 2.0, 2.5, 3.0}) std::printf("  T = %.1f: Z = %.3f\n", T, f.at(T));
  ASSERT_GE(raw.points, 10);
  EXPECT_LE(raw.mean, 0.08);
  // The front moves out and keeps accelerating towards the experiment's slope.
  EXPECT_GT(f.at(3.0), 3.0);
}
