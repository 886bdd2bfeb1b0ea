// Insertion at a rate over a time window, random non-overlapping placement with a seed, and
// removal zones counted per class and time (removed.csv).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"

using namespace wetsep;
namespace fs = std::filesystem;

namespace {
std::string feed_case(const fs::path& out, std::uint64_t seed) {
  std::ostringstream s;
  s << "[run]\nend_time = 0.3\nseed = " << seed << "\n\n"
    << "[[materials]]\nname = \"m\"\n\n"
    << "[[solids.class]]\nname = \"light\"\ndensity = 800.0\ndiameter = 0.004\nmaterial = \"m\"\n"
    << "count = 60\n"
    << "insertion = { region = { min = [0.0, 0.0, 0.1], max = [0.05, 0.04, 0.14] }, rate = 400.0, "
       "start = 0.02, end = 0.2 }\n\n"
    << "[[solids.class]]\nname = \"heavy\"\ndensity = 1200.0\ndiameter = 0.004\nmaterial = \"m\"\n"
    << "count = 40\n"
    << "insertion = { region = { min = [0.05, 0.0, 0.1], max = [0.1, 0.04, 0.14] }, rate = 400.0, "
       "start = 0.0, end = 0.1 }\n\n"
    << "[[walls]]\nname = \"tank\"\nmesh = \"" << WETSEP_SOURCE_DIR << "/geometry/tank.stl\"\n"
    << "material = \"m\"\n\n"
    << "[[removal]]\nname = \"drain\"\nbox = { min = [-0.01, -0.01, -0.01], max = [0.11, 0.05, "
       "0.06] }\n\n"
    << "[output]\ndirectory = \"" << out.string() << "\"\ninterval = 0.01\n";
  return s.str();
}
}  // namespace

TEST(InsertionRemoval, RateWindowAndRemovalCountsPerClass) {
  const fs::path out = fs::temp_directory_path() / ("wetsep_feed_" + std::to_string(getpid()));
  fs::remove_all(out);
  Logger log;
  Simulation sim(
      load_case_from_string(feed_case(out, 3), (out.parent_path() / "feed.toml").string()), log);
  RunOptions opt;
  opt.end_time_override = 0.05;
  sim.initialize(opt);
  // Heavy: 400 /s from t = 0 -> at t = 0.05 about 20 inserted (plus the one at t = 0).
  while (sim.time() < 0.05 - 0.5 * sim.time_step()) sim.advance();
  long long heavy = 0, light = 0;
  for (int c : sim.solids().particles().cls) (c == 1 ? heavy : light)++;
  EXPECT_NEAR(heavy, 21, 1);
  EXPECT_NEAR(light, 13, 1);  // 400 /s from t = 0.02
  // Both classes complete their counts, fall through the open top into the drain (the lower
  // 6 cm of the tank), and every one is counted there.
  while (sim.time() < 0.3 - 0.5 * sim.time_step()) sim.advance();
  sim.finish();
  const auto& removed = sim.removed_per_class();
  EXPECT_EQ(sim.solids().particles().size(), 0u);
  EXPECT_EQ(removed[0], 60);
  EXPECT_EQ(removed[1], 40);
  // removed.csv: the per-row counts of each class add up to the totals.
  std::ifstream f(out / "removed.csv");
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line, "time,zone,class,count,class_total");
  std::map<std::string, long long> sum;
  double last_t = 0.0;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string t, zone, cls, count;
    std::getline(ss, t, ',');
    std::getline(ss, zone, ',');
    std::getline(ss, cls, ',');
    std::getline(ss, count, ',');
    EXPECT_EQ(zone, "drain");
    EXPECT_GE(std::stod(t), last_t);
    last_t = std::stod(t);
    sum[cls] += std::stoll(count);
  }
  EXPECT_EQ(sum["light"], 60);
  EXPECT_EQ(sum["heavy"], 40);
  fs::remove_all(out);
}

TEST(InsertionRemoval, PlacementIsSeededAndNonOverlapping) {
  Logger log;
  auto positions = [&](std::uint64_t seed) {
    const fs::path out = fs::temp_directory_path() / "wetsep_feed_unused";
    Simulation sim(
        load_case_from_string(feed_case(out, seed), (out.parent_path() / "feed.toml").string()),
        log);
    RunOptions opt;
    opt.write_output = false;
    opt.end_time_override = 0.1;
    sim.initialize(opt);
    while (sim.time() < 0.1 - 0.5 * sim.time_step()) sim.advance();
    return sim.solids().particles();
  };
  const SolidParticles a = positions(3), b = positions(3), c = positions(4);
  ASSERT_EQ(a.size(), b.size());
  bool differ = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.x[i], b.x[i]);
    if (i < c.size() && a.x[i] != c.x[i]) differ = true;
  }
  EXPECT_TRUE(differ) << "another seed must place particles differently";
  ASSERT_GT(a.size(), 40u);
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j)
      EXPECT_GE((a.x[i] - a.x[j]).norm(), 0.99 * (a.radius[i] + a.radius[j])) << i << " " << j;
}
