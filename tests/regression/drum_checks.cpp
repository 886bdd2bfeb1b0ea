// The rotating drum with lifters (cases/drum_separation.toml) at the CI resolution, checked from
// what a user gets. The run is the ctest fixture Drum.RunCoarse (tests/CMakeLists.txt:
// drum_run.sh, `wetsep run cases/drum_separation.toml --profile coarse` and the products' charts).
//   - mass is conserved: what was fed is in the drum or in a product at every row, and the mass
//     flow columns integrate to the products' mass;
//   - the lifters carry sink-product particles out into the chute and the floats reach the
//     skimmer, each product mostly of its own kind;
//   - no particle leaves the drum through its wall or a lifter, and the water keeps its particles.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kRun = WETSEP_DRUM_DIR;

struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return static_cast<int>(i);
    return -1;
  }
  double at(std::size_t row, const std::string& name) const {
    const int c = col(name);
    EXPECT_GE(c, 0) << "no column " << name;
    return c < 0 ? NAN : std::stod(rows[row][static_cast<std::size_t>(c)]);
  }
};

Table read_table(const fs::path& p) {
  Table t;
  std::ifstream f(p);
  EXPECT_TRUE(f.good()) << p;
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream ss(l);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    return out;
  };
  if (std::getline(f, line)) t.head = split(line);
  while (std::getline(f, line))
    if (!line.empty()) t.rows.push_back(split(line));
  return t;
}

constexpr double kD = 0.004;
double particle_mass(double density) {
  return density * M_PI / 6.0 * kD * kD * kD;
}

}  // namespace

TEST(Drum, MassIsConservedAndTheFlowsIntegrateToTheProducts) {
  const Table s = read_table(kRun / "stats.csv");
  ASSERT_GT(s.rows.size(), 10u);
  double integral[2] = {0.0, 0.0}, worst = 0.0;
  for (std::size_t r = 0; r < s.rows.size(); ++r) {
    const double in_drum = s.at(r, "light_count") * particle_mass(800.0) +
                           s.at(r, "heavy_count") * particle_mass(1200.0);
    const double out = s.at(r, "sink_product_mass") + s.at(r, "float_product_mass");
    const double fed = s.at(r, "fed_mass");
    if (fed > 0) worst = std::max(worst, std::abs(in_drum + out - fed) / fed);
    if (r > 0) {
      const double dt = s.at(r, "time") - s.at(r - 1, "time");
      integral[0] += dt * s.at(r, "sink_product_mass_flow");
      integral[1] += dt * s.at(r, "float_product_mass_flow");
    }
  }
  const std::size_t last = s.rows.size() - 1;
  std::printf(
      "[drum] fed %.3f g; mass balance off by %.2e at worst; sink %.3f g (flows sum to "
      "%.3f g), float %.3f g (%.3f g)\n",
      1e3 * s.at(last, "fed_mass"), worst, 1e3 * s.at(last, "sink_product_mass"), 1e3 * integral[0],
      1e3 * s.at(last, "float_product_mass"), 1e3 * integral[1]);
  EXPECT_LT(worst, 1e-9);
  // Equal but for the ten significant digits stats.csv keeps of each time and flow.
  EXPECT_NEAR(integral[0], s.at(last, "sink_product_mass"), 1e-6 * s.at(last, "fed_mass"));
  EXPECT_NEAR(integral[1], s.at(last, "float_product_mass"), 1e-6 * s.at(last, "fed_mass"));
}

TEST(Drum, LiftersCarryTheSinksOutAndTheFloatsAreSkimmed) {
  const Table s = read_table(kRun / "stats.csv");
  ASSERT_FALSE(s.rows.empty());
  const std::size_t last = s.rows.size() - 1;
  const double sink = s.at(last, "sink_product_mass"), flt = s.at(last, "float_product_mass");
  const double sp = s.at(last, "sink_product_purity"), sr = s.at(last, "sink_product_recovery");
  const double fp = s.at(last, "float_product_purity"), fr = s.at(last, "float_product_recovery");
  std::printf(
      "[drum] at %.2f s: sink product %.3f g, purity %.3f, recovery %.3f; float product "
      "%.3f g, purity %.3f, recovery %.3f\n",
      s.at(last, "time"), 1e3 * sink, sp, sr, 1e3 * flt, fp, fr);
  EXPECT_GT(sink, 0.0) << "the lifters carried nothing into the chute";
  EXPECT_GT(flt, 0.0) << "no float reached the skimmer";
  EXPECT_GE(sp, WETSEP_DRUM_MIN_PURITY);
  EXPECT_GE(fp, WETSEP_DRUM_MIN_PURITY);
  // How many heavy spheres the lifters have lifted out by 3 s at the CI resolution is chaotic:
  // two builds of the same code (-march=native, two hosts) carried 15 and 10 of the 100.
  EXPECT_GE(sr, 0.05);
  EXPECT_GT(fr, 0.1);
}

TEST(Drum, NothingLeavesThroughTheWallAndTheWaterStays) {
  std::ifstream removed(kRun / "removed.csv");
  ASSERT_TRUE(removed.good());
  std::map<std::string, long long> by_zone;
  std::string line;
  std::getline(removed, line);  // header
  while (std::getline(removed, line)) {
    std::stringstream ss(line);
    std::string time, zone, cls, count;
    std::getline(ss, time, ',');
    std::getline(ss, zone, ',');
    std::getline(ss, cls, ',');
    std::getline(ss, count, ',');
    by_zone[zone] += std::stoll(count);
  }
  for (const auto& [zone, n] : by_zone)
    std::printf("[drum] removed by %s: %lld\n", zone.c_str(), n);
  EXPECT_EQ(by_zone.count("outside_domain"), 0u) << "particles left the drum";
  const Table f = read_table(kRun / "fluid.csv");
  ASSERT_FALSE(f.rows.empty());
  const std::size_t last = f.rows.size() - 1;
  const double lost = f.at(last, "fluid_removed"), n0 = f.at(0, "fluid_particles");
  double vmax = 0.0;
  for (std::size_t r = 0; r < f.rows.size(); ++r) vmax = std::max(vmax, f.at(r, "max_speed"));
  std::printf("[drum] fluid: %g of %g particles lost, fastest %.3f m/s\n", lost, n0, vmax);
  EXPECT_EQ(lost, 0.0);
  EXPECT_TRUE(std::isfinite(vmax));
  EXPECT_LT(vmax, 3.0);  // bounded: a fall across the drum is 2 m/s
  if (WETSEP_DRUM_PLOTS) {
    EXPECT_TRUE(fs::exists(kRun / "products_mass.png"));
    EXPECT_TRUE(fs::exists(kRun / "products_quality.png"));
  }
}
