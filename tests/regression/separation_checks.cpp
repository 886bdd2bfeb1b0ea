// The paper's separation cases S1 and S2 at the CI resolution (`--profile coarse`), checked from
// what a user gets: stats.csv, run.json, partition.csv and the VTK series. The runs themselves
// are ctest fixtures (tests/CMakeLists.txt: Separation.RunS1, Separation.RunS2, each `wetsep run
// cases/sN_separation.toml --profile coarse`), so both run at once and every check here reads
// the same output.
//   - heavy ends below light, the separation criterion is met (95 % of each class on its side
//     of z = 0.05 m), floats at the surface and sinks on the floor;
//   - S2 (900/1100) separates later than S1 (800/1200), the paper's conclusion;
//   - no particle is lost or duplicated, the water keeps its particles;
//   - a restart from a midway checkpoint writes the same stats.csv rows as the uninterrupted
//     run (bit for bit: the runs use one thread).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "support/files.hpp"
#include "wetsep/analysis/separation.hpp"
#include "wetsep/io/vtk_series.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kRuns = WETSEP_SEPARATION_DIR;

struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  std::size_t col(const std::string& name) const {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double at(std::size_t row, const std::string& name) const {
    return std::stod(rows[row][col(name)]);
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

Table read_table(const fs::path& p) {
  Table t;
  std::ifstream f(p);
  EXPECT_TRUE(f.good()) << p;
  std::string line;
  if (std::getline(f, line)) t.head = split(line);
  while (std::getline(f, line))
    if (!line.empty()) t.rows.push_back(split(line));
  return t;
}

using wetsep::test::read_text;

double separation_time(const std::string& run) {
  const auto t = wetsep::analysis::separation_time((kRuns / run / "stats.csv").string());
  EXPECT_TRUE(t.has_value()) << run << " never met the separation criterion";
  return t.value_or(1e9);
}

void expect_separated_at_end(const std::string& run, double light_rho, double heavy_rho) {
  const Table s = read_table(kRuns / run / "stats.csv");
  ASSERT_GT(s.rows.size(), 10u);
  const std::size_t last = s.rows.size() - 1;
  const double zl = s.at(last, "light_mean_z"), zh = s.at(last, "heavy_mean_z");
  const double level = s.at(last, "water_level");
  std::printf(
      "%s (%.0f/%.0f): at t = %.3f s light mean z %.4f m, heavy %.4f m, water level "
      "%.4f m; floating %g of 500, heavy below %g of 500; float purity %.3f recovery "
      "%.3f, sink purity %.3f recovery %.3f\n",
      run.c_str(), light_rho, heavy_rho, s.at(last, "time"), zl, zh, level,
      s.at(last, "light_floating"), 500 - s.at(last, "heavy_above"), s.at(last, "float_purity"),
      s.at(last, "float_recovery"), s.at(last, "sink_purity"), s.at(last, "sink_recovery"));
  EXPECT_LT(zh, zl);
  EXPECT_EQ(s.at(last, "separated"), 1.0);
  EXPECT_GE(s.at(last, "float_recovery"), 0.95);
  EXPECT_GE(s.at(last, "sink_recovery"), 0.95);
  EXPECT_GE(s.at(last, "float_purity"), 0.95);
  EXPECT_GE(s.at(last, "sink_purity"), 0.95);
  // Floats at the surface: on average within two diameters of it, as most of them are (they pile
  // up in more than one layer). Sinks in the lower quarter of the water.
  EXPECT_GT(zl, level - 0.008);
  EXPECT_LT(zh, 0.025);
  EXPECT_GE(s.at(last, "light_floating"), 0.8 * 500);
  // The partition curve's history: the last row's cut density and écart probable are run.json's,
  // the line through the two classes' sink shares s_l, s_h (below the separating height) gives
  // rho50 = rho_l + (rho_h - rho_l)(1/2 - s_l)/(s_h - s_l), Ep = (rho_h - rho_l)/(4 (s_h - s_l)),
  // and the first row has no cut (nothing has sunk).
  const double rho50 = s.at(last, "cut_density"), ep = s.at(last, "ecart_probable");
  const double s_l = 1.0 - s.at(last, "light_above") / s.at(last, "light_count");
  const double s_h = 1.0 - s.at(last, "heavy_above") / s.at(last, "heavy_count");
  const double span = heavy_rho - light_rho;
  std::printf("%s: cut density %.2f kg/m^3, ecart probable %.2f kg/m^3 (sink shares %.3f, %.3f)\n",
              run.c_str(), rho50, ep, s_l, s_h);
  EXPECT_NEAR(rho50, light_rho + span * (0.5 - s_l) / (s_h - s_l), 1e-6 * rho50);
  EXPECT_NEAR(ep, span / (4.0 * (s_h - s_l)), 1e-6 * rho50);
  EXPECT_TRUE(std::isnan(s.at(0, "cut_density")));
  const std::string j = read_text(kRuns / run / "run.json");
  for (auto [key, value] : {std::pair{"cut_density", rho50}, std::pair{"ecart_probable", ep}}) {
    const auto p = j.find(std::string("\"") + key + "\": ");
    ASSERT_NE(p, std::string::npos) << key;
    EXPECT_NEAR(std::stod(j.substr(p + std::string(key).size() + 4)), value, 1e-6 * value) << key;
  }
}

}  // namespace

TEST(Separation, S1HeavyEndsBelowLightAndTheCriterionIsMet) {
  expect_separated_at_end("s1", 800, 1200);
}

TEST(Separation, S2HeavyEndsBelowLightAndTheCriterionIsMet) {
  expect_separated_at_end("s2", 900, 1100);
}

TEST(Separation, S2SeparatesLaterThanS1) {
  const double t1 = separation_time("s1"), t2 = separation_time("s2");
  std::printf(
      "separation time (95 %% of each class on its side of z = 0.05 m): S1 %.3f s, S2 "
      "%.3f s (ratio %.2f)\n",
      t1, t2, t2 / t1);
  EXPECT_GT(t2, t1 * 1.1);
  // And it is what run.json reports.
  for (auto [run, t] : {std::pair{"s1", t1}, std::pair{"s2", t2}}) {
    const std::string j = read_text(kRuns / run / "run.json");
    const auto p = j.find("\"separation\": {");
    ASSERT_NE(p, std::string::npos) << run;
    const auto q = j.find("\"time\": ", p);
    ASSERT_NE(q, std::string::npos);
    EXPECT_NEAR(std::stod(j.substr(q + 8)), t, 1e-9) << run;
  }
}

TEST(Separation, TheReadmeGivesTheSeparationTimesOfTheseRuns) {
  // The README's first screen gives S1's and S2's separation times at the CI resolution,
  // "(T1 and T2 s at the CI resolution)": they are these runs' (to the README's two decimals).
  const std::string readme = read_text(fs::path(WETSEP_SOURCE_DIR) / "README.md");
  const std::string tail = " s at the CI resolution)";
  const auto end = readme.find(tail);
  ASSERT_NE(end, std::string::npos) << "README.md gives no separation times at the CI resolution";
  const auto open = readme.rfind('(', end);
  ASSERT_NE(open, std::string::npos);
  std::istringstream in(readme.substr(open + 1, end - open - 1));
  double r1 = 0.0, r2 = 0.0;
  std::string word;
  in >> r1 >> word >> r2;
  ASSERT_EQ(word, "and") << readme.substr(open, end - open + tail.size());
  const double t1 = separation_time("s1"), t2 = separation_time("s2");
  std::printf("README: S1 %.2f s, S2 %.2f s at the CI resolution; these runs: %.3f and %.3f s\n",
              r1, r2, t1, t2);
  // (The README's are one host's: -march=native vectorises the sums for the CPU at hand, and a
  // change of rounding moves the times by a few output intervals: the README had 0.99 and
  // 1.65 s, these runs gave 0.98 and 1.60 s when this check was added. Allowed: 4 %.)
  EXPECT_NEAR(r1, t1, 0.04 * t1) << "README.md's S1 separation time at the CI resolution";
  EXPECT_NEAR(r2, t2, 0.04 * t2) << "README.md's S2 separation time at the CI resolution";
}

TEST(Separation, NoParticleIsLostOrDuplicated) {
  for (const char* run : {"s1", "s2"}) {
    const Table s = read_table(kRuns / run / "stats.csv");
    for (std::size_t r = 0; r < s.rows.size(); ++r)
      for (const char* c : {"light", "heavy"})
        ASSERT_EQ(s.at(r, std::string(c) + "_count") + s.at(r, std::string(c) + "_removed"), 500)
            << run << " row " << r << " " << c;
    // The last frame: 1000 distinct ids; the water: every particle there, mass unchanged.
    std::string solids, fluid, first_fluid;
    double ts = -1, tf = -1, tf0 = 1e300;
    for (const auto& e :
         wetsep::io::read_pvd((kRuns / run / (std::string(run) + "_separation.pvd")).string())) {
      if (e.part == "solids" && e.time > ts) ts = e.time, solids = e.file;
      if (e.part == "fluid" && e.time > tf) tf = e.time, fluid = e.file;
      if (e.part == "fluid" && e.time < tf0) tf0 = e.time, first_fluid = e.file;
    }
    const auto sol = wetsep::io::read_vtp((kRuns / run / solids).string());
    std::set<long long> ids;
    for (const auto& a : sol.arrays)
      if (a.name == "id")
        for (double v : a.values) ids.insert(static_cast<long long>(v));
    EXPECT_EQ(ids.size(), 1000u) << run;
    // The water: as many distinct particles as at the start, less those counted as leaving
    // (each carries a fixed mass, so its mass is kept too).
    auto fluid_ids = [&](const std::string& file) {
      std::set<long long> out;
      for (const auto& a : wetsep::io::read_vtp((kRuns / run / file).string()).arrays)
        if (a.name == "id")
          for (double v : a.values) out.insert(static_cast<long long>(v));
      return out;
    };
    const std::set<long long> f0 = fluid_ids(first_fluid), f1 = fluid_ids(fluid);
    const Table fl = read_table(kRuns / run / "fluid.csv");
    const double removed = fl.at(fl.rows.size() - 1, "fluid_removed");
    std::printf(
        "%s: %zu distinct solid ids; fluid particles %zu -> %zu distinct (%g counted as "
        "leaving)\n",
        run, ids.size(), f0.size(), f1.size(), removed);
    EXPECT_EQ(static_cast<double>(f1.size()) + removed, static_cast<double>(f0.size())) << run;
    EXPECT_EQ(static_cast<double>(f1.size()), fl.at(fl.rows.size() - 1, "fluid_particles"));
  }
}

TEST(Separation, RestartFromAMidwayCheckpointWritesTheSameRows) {
  // Separation.RestartS1 continued a copy of the S1 output from its midway checkpoint.
  const Table a = read_table(kRuns / "s1" / "stats.csv");
  const Table b = read_table(kRuns / "s1_restart" / "stats.csv");
  ASSERT_EQ(a.head, b.head);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  const std::string from = read_text(kRuns / "s1_restart" / "restarted_from");
  std::size_t compared = 0;
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    EXPECT_EQ(a.rows[r], b.rows[r]) << "row " << r << " (t = " << a.rows[r][0] << ")";
    compared += std::stod(a.rows[r][0]) > std::stod(from) ? 1 : 0;
  }
  std::printf("restart from t = %s s: %zu rows after it identical to the uninterrupted run\n",
              from.c_str(), compared);
  EXPECT_GT(compared, 10u);
}
