// SPHERIC benchmark 2 (Kleefsman et al. 2005; ../shared/reference/spheric2_kleefsman_2005.csv):
// the MARIN dam break onto a box, cases/validation/spheric2.toml at its `coarse` profile (dx =
// 0.05 m, 2 s: the surge passes the gauges H3 and H2, hits the box and runs up the far wall).
// Printed for every probe: the mean deviation from the measured series as a share of the
// measured peak, the peaks and their times, and the front's arrival. Checked at this spacing:
// the front reaches H3 and H2 within 0.06 s of the experiment, the surge hits the box's face
// (P1 above a quarter of its measured peak) within 0.07 s of it, and the reservoir (H4) and H2
// follow the measured heights within 6 % and 10 % of their peaks. (Measured here: +0.038,
// +0.042 and +0.051 s, 1.4 % and 5.6 %. With the artificial viscosity's no-slip wall term and
// alpha 0.1, the surge hit the box 0.125 s late.) The finer spacings' figures are in
// docs/models.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "support/files.hpp"
#include "support/fluid_cases.hpp"
#include "support/reference.hpp"
#include "wetsep/analysis/probe_compare.hpp"
#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/solver/simulation.hpp"
#include "wetsep/sph/fluid_system.hpp"

using namespace wetsep;
namespace fs = std::filesystem;

namespace {

// The first time a column of a table is above `level` (-1: never).
double first_above(const analysis::ReferenceTable& t, const std::string& time,
                   const std::string& column, double level) {
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.number(r, column) > level) return t.number(r, time);
  return -1.0;
}

}  // namespace

TEST(Spheric2, DamBreakOntoABoxAgainstTheMeasuredHeightsAndPressures) {
  const std::string measured = test::reference_path("spheric2_kleefsman_2005.csv");
  if (!fs::exists(measured)) GTEST_SKIP() << "no " << measured << " (../shared/reference)";
  const fs::path dir = test::temp_dir("spheric2");
  const Scene scene = test::load_validation_case("spheric2", {}, "coarse");
  Logger log;
  Simulation sim(scene, log);
  RunOptions opt;
  opt.output_directory = dir.string();
  ASSERT_EQ(sim.run(opt), RunStatus::finished);
  const auto rows = analysis::compare_probes((dir / "probes.csv").string(), measured,
                                             analysis::spheric2_columns(), 1e300);
  std::map<std::string, analysis::ProbeComparison> by;
  std::printf("SPHERIC 2 at dx = %.3f m, %.1f s (%zu fluid particles, %lld left the domain):\n",
              scene.fluid->spacing, scene.run.end_time, sim.fluid().particles().size(),
              sim.fluid().removed());
  for (const auto& r : rows) {
    by[r.probe] = r;
    std::printf(
        "  %-5s mean deviation %5.1f %% of the measured peak; peak %9.3f (measured %9.3f) "
        "at %.3f s (%.3f s)",
        r.probe.c_str(), 100 * r.mean_deviation, r.peak, r.measured_peak, r.peak_time,
        r.measured_peak_time);
    if (r.measured_arrival >= 0.0)
      std::printf("; arrival %.3f s (%.3f s, %+.3f s)", r.arrival, r.measured_arrival,
                  r.arrival - r.measured_arrival);
    std::printf("\n");
  }
  const analysis::ReferenceTable run =
      analysis::read_reference_table((dir / "probes.csv").string());
  const analysis::ReferenceTable exp = analysis::read_reference_table(measured);
  const double p1_level = 0.25 * by["P1_Pa"].measured_peak;
  const double hit = first_above(run, "time", "P1_Pa", p1_level);
  const double hit_measured = first_above(exp, "time_s", "P1_Pa", p1_level);
  std::printf("  the surge hits the box (P1 above %.0f Pa) at %.3f s (measured %.3f s, %+.3f s)\n",
              p1_level, hit, hit_measured, hit - hit_measured);
  // The gauges and the box see the surge when the experiment's do (the front's speed).
  for (const char* h : {"H3_m", "H2_m"}) {
    ASSERT_GE(by[h].arrival, 0.0) << h;
    EXPECT_NEAR(by[h].arrival, by[h].measured_arrival, 0.06) << h;
  }
  ASSERT_GE(hit, 0.0);
  EXPECT_NEAR(hit, hit_measured, 0.07);
  // The reservoir drains and the surge passes H2 as measured.
  EXPECT_LE(by["H4_m"].mean_deviation, 0.06);
  EXPECT_LE(by["H2_m"].mean_deviation, 0.10);
  // At rest the gauge in the reservoir reads the column's height.
  EXPECT_NEAR(run.number(0, "H4_m"), 0.55, 0.005);
  fs::remove_all(dir);
}
