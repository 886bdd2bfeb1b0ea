// Start-up plane Poiseuille flow against the series solution of Morris, Fox & Zhu (1997)
// (../shared/reference/morris1997_channel_analytic.csv): plates at z = 0 and z = L = 1 mm, body
// force F = 2e-4 m/s^2 along x, nu = 1e-6 m^2/s, periodic in x and y (the shipped case
// cases/validation/poiseuille.toml). The SPH profile (particle velocities averaged per lattice
// layer, interpolated to the tabulated points, zero at the plates) is compared at the tabulated
// times by its relative L2 error; three spacings give the observed order of convergence.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "support/fluid_cases.hpp"
#include "support/reference.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;

namespace {

constexpr double kL = 1e-3;

struct Reference {
  std::map<std::string, std::vector<std::pair<double, double>>> profile;  // t -> (y/L, u)
};

Reference reference() {
  const test::Table t = test::read_table("morris1997_channel_analytic.csv");
  Reference r;
  for (std::size_t i = 0; i < t.rows.size(); ++i)
    if (t.rows[i][t.col("flow")] == "poiseuille")
      r.profile[t.rows[i][t.col("t_s")]].push_back({t.num(i, "y_over_L"), t.num(i, "u_m_s")});
  return r;
}

// Mean x-velocity per lattice layer, interpolated to y/L (zero at the plates).
double profile_at(const std::vector<double>& layer_u, double s) {
  const int n = static_cast<int>(layer_u.size());
  const double k = s * n - 0.5;  // layer k is centred at (k + 1/2) / n
  if (k <= 0.0) return layer_u[0] * std::max(0.0, s * n / 0.5);
  if (k >= n - 1) return layer_u[n - 1] * std::max(0.0, (1.0 - s) * n / 0.5);
  const int i = static_cast<int>(k);
  return layer_u[i] + (layer_u[i + 1] - layer_u[i]) * (k - i);
}

std::vector<double> layers(const Simulation& sim, int n) {
  std::vector<double> sum(n, 0.0), cnt(n, 0.0);
  const auto& f = sim.fluid().particles();
  for (std::size_t i = 0; i < f.size(); ++i) {
    const int k = std::clamp(static_cast<int>(std::floor(f.x[i].z() / kL * n)), 0, n - 1);
    sum[k] += f.v[i].x();
    cnt[k] += 1.0;
  }
  for (int k = 0; k < n; ++k) sum[k] /= std::max(cnt[k], 1.0);
  return sum;
}

// Relative L2 error at each requested time (t as in the CSV; "inf" is compared at t_end).
std::map<std::string, double> run(int n, double t_end, const std::vector<std::string>& times) {
  const double dx = kL / n;
  auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.10g", v);
    return std::string(b);
  };
  const std::string lx = num(10 * dx), ly = num(8 * dx);
  const Scene scene = test::load_validation_case(
      "poiseuille",
      {{"end_time", num(t_end)},
       {"spacing", num(dx)},
       {"domain", "{ min = [0.0, 0.0, -0.5e-3], max = [" + lx + ", " + ly + ", 1.5e-3] }"},
       {"box", "{ min = [0.0, 0.0, 0.0], max = [" + lx + ", " + ly + ", 1.0e-3] }"}});
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  const Reference ref = reference();
  std::map<std::string, double> err;
  std::vector<double> prev = layers(sim, n);
  double t_prev = 0.0;
  std::size_t next = 0;
  while (next < times.size()) {
    sim.advance();
    const std::vector<double> now = layers(sim, n);
    while (next < times.size()) {
      const double t = times[next] == "inf" ? t_end : std::stod(times[next]);
      if (sim.time() < t - 1e-12) break;
      const double w = (t - t_prev) / (sim.time() - t_prev);  // linear in time between steps
      double e2 = 0.0, r2 = 0.0;
      for (const auto& [s, u] : ref.profile.at(times[next])) {
        const double u_sim = (1 - w) * profile_at(prev, s) + w * profile_at(now, s);
        e2 += (u_sim - u) * (u_sim - u);
        r2 += u * u;
      }
      err[times[next]] = std::sqrt(e2 / r2);
      ++next;
    }
    prev = now;
    t_prev = sim.time();
  }
  EXPECT_EQ(sim.fluid().removed(), 0);
  return err;
}

}  // namespace

TEST(Poiseuille, StartUpProfilesMatchTheSeriesSolution) {
  const std::vector<std::string> times = {"0.0225", "0.045", "0.1125", "0.225", "inf"};
  const auto e = run(20, 1.0, times);
  std::printf("Poiseuille, dx = L/20: relative L2 error");
  for (const auto& t : times) std::printf("  t = %s s: %.3f%%", t.c_str(), 100 * e.at(t));
  std::printf("  (inf compared at t = 1 s, 5e-5 from steady)\n");
  for (const auto& t : times) EXPECT_LT(e.at(t), 0.03) << "t = " << t;
}

TEST(Poiseuille, ErrorShrinksUnderRefinement) {
  const std::vector<std::string> times = {"0.1125", "0.225"};
  std::vector<double> err;
  const int ns[] = {10, 20, 40};
  for (int n : ns) err.push_back(run(n, 0.225, times).at("0.225"));
  const double p1 = std::log2(err[0] / err[1]), p2 = std::log2(err[1] / err[2]);
  std::printf(
      "Poiseuille at t = 0.225 s: relative L2 error L/10 %.3f%%, L/20 %.3f%%, L/40 %.3f%%; "
      "observed order %.2f, %.2f\n",
      100 * err[0], 100 * err[1], 100 * err[2], p1, p2);
  EXPECT_LT(err[1], err[0]);
  EXPECT_LT(err[2], err[1]);
  EXPECT_GT(p1, 0.8);
}
