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
#include "wetsep/validation/fluid_checks.hpp"

using namespace wetsep;

namespace {

// Relative L2 error at each requested time (t as in the CSV; "inf" is compared at t_end).
std::map<std::string, double> run(int n, double t_end, const std::vector<std::string>& times) {
  Scene scene = test::load_validation_case("poiseuille");
  validation::configure_poiseuille(scene, n, t_end);
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.write_output = false;
  sim.initialize(opt);
  const auto ref = validation::read_channel_profiles(
      test::reference_path("morris1997_channel_analytic.csv"), "poiseuille");
  const auto err = validation::poiseuille_errors(sim, ref, n, t_end, times);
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
