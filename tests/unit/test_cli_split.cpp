// `wetsep validate --ranks N`: how the domain would be split over N ranks, at the start of the run
// (by the particle count) and weighted by the measured costs (the rebalancing's). Every particle
// is in exactly one rank's box in both (the counts add up to the case's), the weighted split is
// balanced by the measured costs, and a coupled case reports the three particle types.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>
#include <sstream>
#include <string>

#include "support/command.hpp"

namespace {

struct RankLine {
  long long fluid, wall, solids;
};

// The split at the start (section 0) or the one weighted by the measured costs (1).
std::string section(const std::string& out, int k) {
  const std::size_t at = out.find("split weighted by the measured costs");
  if (at == std::string::npos) return k == 0 ? out : std::string();
  return k == 0 ? out.substr(0, at) : out.substr(at);
}

std::vector<RankLine> rank_lines(const std::string& all, int k) {
  const std::string out = section(all, k);
  std::vector<RankLine> r;
  const std::regex line(R"(rank (\d+): .* (\d+) fluid, (\d+) wall, (\d+) solids,)");
  std::istringstream in(out);
  std::string l;
  while (std::getline(in, l)) {
    std::smatch m;
    if (std::regex_search(l, m, line))
      r.push_back({std::stoll(m[2]), std::stoll(m[3]), std::stoll(m[4])});
  }
  return r;
}

double imbalance(const std::string& all, int k) {
  const std::string out = section(all, k);
  const std::size_t at = out.find("slowest rank over the mean: ");
  return at == std::string::npos ? -1.0 : std::stod(out.substr(at + 28));
}

}  // namespace

TEST(CliSplit, EveryParticleIsInOneRankAndTheSplitIsBalanced) {
  const auto r = wetsep::test::run_command(
      "", WETSEP_CLI,
      "validate " + std::string(WETSEP_SOURCE_DIR) + "/cases/dry_drop.toml --ranks 3");
  std::printf("%s", r.out.c_str());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const int s : {0, 1}) {
    const auto ranks = rank_lines(r.out, s);
    ASSERT_EQ(ranks.size(), 3u) << r.out;
    long long solids = 0;
    for (const auto& k : ranks) {
      EXPECT_EQ(k.fluid + k.wall, 0);
      EXPECT_GT(k.solids, 0);
      solids += k.solids;
    }
    EXPECT_EQ(solids, 1000) << "split " << s;  // (the dry drop's two classes of 500)
    const double imb = imbalance(r.out, s);
    EXPECT_GE(imb, 1.0);
    EXPECT_LT(imb, 1.25) << "split " << s;
  }
}

TEST(CliSplit, ACoupledCaseSplitsFluidWallsAndSolids) {
  const auto one =
      wetsep::test::run_command("", WETSEP_CLI,
                                "validate " + std::string(WETSEP_SOURCE_DIR) +
                                    "/cases/s1_separation.toml --profile coarse --ranks 1");
  const auto two =
      wetsep::test::run_command("", WETSEP_CLI,
                                "validate " + std::string(WETSEP_SOURCE_DIR) +
                                    "/cases/s1_separation.toml --profile coarse --ranks 2");
  std::printf("%s", two.out.c_str());
  ASSERT_EQ(one.code, 0) << one.out;
  ASSERT_EQ(two.code, 0) << two.out;
  for (const int s : {0, 1}) {
    const auto a = rank_lines(one.out, s), b = rank_lines(two.out, s);
    ASSERT_EQ(a.size(), 1u);
    ASSERT_EQ(b.size(), 2u);
    EXPECT_GT(a[0].fluid, 0);
    EXPECT_GT(a[0].wall, 0);
    EXPECT_EQ(a[0].solids, 1000);
    EXPECT_EQ(b[0].fluid + b[1].fluid, a[0].fluid) << "split " << s;
    EXPECT_EQ(b[0].wall + b[1].wall, a[0].wall) << "split " << s;
    EXPECT_EQ(b[0].solids + b[1].solids, a[0].solids) << "split " << s;
    EXPECT_DOUBLE_EQ(imbalance(one.out, s), 1.0);
  }
}

TEST(CliSplit, ZeroRanksIsAnError) {
  const auto r = wetsep::test::run_command(
      "", WETSEP_CLI,
      "validate " + std::string(WETSEP_SOURCE_DIR) + "/cases/dry_drop.toml --ranks 0");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("--ranks"), std::string::npos) << r.out;
}
