// `wetsep bench --suite`: the speed-against-error tables (CSV, Markdown) and the log-log chart,
// on the two cheapest families at their quick resolutions; an unknown family is refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "support/command.hpp"
#include "support/files.hpp"
#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/render/render.hpp"

namespace fs = std::filesystem;

namespace {

using wetsep::test::read_text;
using wetsep::test::temp_dir;

}  // namespace

TEST(BenchSuite, WritesTablesAndChartWithErrorsFallingUnderRefinement) {
  const fs::path dir = temp_dir("bench_suite");
  const auto r = wetsep::test::run_command(
      "OMP_NUM_THREADS=1", WETSEP_CLI,
      "bench --suite impact poiseuille --quick -o " + (dir / "out").string());
  std::printf("%s", r.out.c_str());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto t = wetsep::analysis::read_reference_table((dir / "out/speed_error.csv").string());
  std::map<std::string, std::vector<double>> errors, cpu, work;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const std::string f = t.text(i, "family");
    errors[f].push_back(t.number(i, "error"));
    cpu[f].push_back(t.number(i, "cpu_s"));
    work[f].push_back(t.number(i, "particles") * t.number(i, "steps"));
    EXPECT_GT(t.number(i, "steps"), 0) << f;
    EXPECT_GT(t.number(i, "particle_steps_per_cpu_s"), 0) << f;
    EXPECT_GT(t.number(i, "arrays_mb"), 0) << f;
    EXPECT_GT(t.number(i, "peak_rss_mb"), 1) << f;
  }
  ASSERT_EQ(errors.size(), 2u);
  for (const auto& [family, e] : errors) {
    ASSERT_EQ(e.size(), 2u) << family;
    std::printf("%s: error %.3g -> %.3g, CPU %.3g -> %.3g s\n", family.c_str(), e[0], e[1],
                cpu[family][0], cpu[family][1]);
    EXPECT_GT(e[0], 0.0) << family;
    EXPECT_LT(e[1], e[0]) << family << ": the finer run must be closer to the reference";
    // (The cost as work, particle-steps: the impact's runs take half a millisecond of CPU, less
    // than the noise of a loaded machine.)
    EXPECT_GT(work[family][1], work[family][0]) << family << ": and cost more";
  }
  const std::string md = read_text(dir / "out/speed_error.md");
  EXPECT_NE(md.find("| impact | dt = 0.5 t_R |"), std::string::npos) << md;
  EXPECT_NE(md.find("| poiseuille | L/dx = 10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("cores"), std::string::npos) << "the machine is named";
  const auto s = wetsep::render::image_statistics((dir / "out/speed_error.png").string());
  EXPECT_FALSE(s.blank()) << s.colours << " colours";
  EXPECT_EQ(s.width, 1000);
  fs::remove_all(dir);
}

TEST(BenchSuite, UnknownFamilyIsRefusedAndWritesNothing) {
  const fs::path dir = temp_dir("bench_unknown");
  const auto r = wetsep::test::run_command("", WETSEP_CLI,
                                           "bench --suite dambreak -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--suite"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dam-break"), std::string::npos) << "the known families are listed";
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}
