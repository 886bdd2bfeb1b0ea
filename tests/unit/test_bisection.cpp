// Recursive coordinate bisection (decomposition/bisection.hpp): the boxes tile the domain on cell
// boundaries and hold their particles, equal weights give equal parts, weights move the cuts
// (water below, air above: the cut goes through the water), and the halo counts are those of a
// brute-force search.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/core/types.hpp"
#include "wetsep/decomposition/bisection.hpp"

using wetsep::Box;
using wetsep::Vec3;
namespace decomp = wetsep::decomp;

namespace {

std::vector<Vec3> uniform(int n, const Box& b, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Vec3> x(n);
  for (Vec3& p : x)
    for (int a = 0; a < 3; ++a)
      p[a] = std::uniform_real_distribution<double>(b.min[a], b.max[a])(rng);
  return x;
}

double volume(const Box& b) {
  return b.size().prod();
}

bool on_grid(double v, double origin, double cell, double end) {
  const double k = (v - origin) / cell;
  return std::abs(k - std::round(k)) < 1e-9 || std::abs(v - end) < 1e-12;
}

}  // namespace

TEST(Bisection, BoxesTileTheDomainOnCellsAndEqualWeightsGiveEqualParts) {
  const Box domain{Vec3(0, 0, 0), Vec3(0.4, 0.2, 0.1)};
  const double cell = 0.002;  // (fine enough that one slab of cells is ~1 % of a part)
  const auto x = uniform(100000, domain, 5);
  const std::vector<double> w(x.size(), 1.0);
  for (int parts : {1, 2, 3, 4, 5, 7, 8}) {
    const decomp::Bisection b = decomp::bisect(domain, cell, parts, x, w);
    ASSERT_EQ(static_cast<int>(b.boxes.size()), parts);
    double v = 0.0;
    for (const Box& box : b.boxes) {
      v += volume(box);
      for (int a = 0; a < 3; ++a) {
        EXPECT_TRUE(on_grid(box.min[a], domain.min[a], cell, domain.max[a]));
        EXPECT_TRUE(on_grid(box.max[a], domain.min[a], cell, domain.max[a]));
      }
    }
    EXPECT_NEAR(v, volume(domain), 1e-12) << parts << " parts";
    for (std::size_t i = 0; i < x.size(); ++i) ASSERT_TRUE(b.boxes[b.part[i]].contains(x[i]));
    std::printf("%d parts: slowest over the mean %.4f\n", parts, b.imbalance());
    EXPECT_LT(b.imbalance(), 1.05) << parts << " parts";
  }
}

TEST(Bisection, WeightsMoveTheCutIntoTheWater) {
  // A tank 0.1 m high: water (cost 1) below 0.04 m, solids (cost 0.01) above it. Two parts split
  // across the height (the longest side): the cut where the cost halves, inside the water at
  // about 0.02 m, not at the middle of the box.
  const Box domain{Vec3(0, 0, 0), Vec3(0.04, 0.04, 0.1)};
  auto water = uniform(8000, Box{Vec3(0, 0, 0), Vec3(0.04, 0.04, 0.04)}, 1);
  const auto air = uniform(1000, Box{Vec3(0, 0, 0.05), Vec3(0.04, 0.04, 0.1)}, 2);
  std::vector<double> w(water.size(), 1.0);
  water.insert(water.end(), air.begin(), air.end());
  w.insert(w.end(), air.size(), 0.01);
  const decomp::Bisection b = decomp::bisect(domain, 0.0005, 2, water, w);
  const double cut = b.boxes[0].max.z();
  std::printf("cut at z = %.4f m, costs %.1f and %.1f\n", cut, b.cost[0], b.cost[1]);
  EXPECT_EQ(b.boxes[0].min.z(), 0.0);
  EXPECT_EQ(b.boxes[1].min.z(), cut);
  EXPECT_GT(cut, 0.015);
  EXPECT_LT(cut, 0.025);
  EXPECT_LT(b.imbalance(), 1.03);
}

TEST(Bisection, ABedOnTheFloorOfATallBoxIsCutUpright) {
  // Particles in a layer 1 cm deep on the floor of a box 0.1 x 0.04 x 0.15 m (the dry drop's
  // tank after the drop): the longest side of the box is its height, that of the particles the
  // length. Two parts cut across the length, where the border (and the halo) is smallest.
  const Box domain{Vec3(0, 0, 0), Vec3(0.1, 0.04, 0.15)};
  const auto x = uniform(4000, Box{Vec3(0, 0, 0), Vec3(0.1, 0.04, 0.01)}, 5);
  const decomp::Bisection b = decomp::bisect(domain, 0.0048, 2, x, std::vector<double>(4000, 1.0));
  std::printf("cut: part 0 up to x = %.4f, z = %.4f m\n", b.boxes[0].max.x(), b.boxes[0].max.z());
  EXPECT_EQ(b.boxes[0].max.z(), domain.max.z());
  EXPECT_NEAR(b.boxes[0].max.x(), 0.05, 0.005);
  EXPECT_LT(b.imbalance(), 1.05);
}

TEST(Bisection, HaloCountsAreTheParticlesNearASharedFace) {
  const Box domain{Vec3(0, 0, 0), Vec3(1, 0.1, 0.1)};
  const auto x = uniform(5000, domain, 9);
  const decomp::Bisection b = decomp::bisect(domain, 0.05, 2, x, std::vector<double>(5000, 1.0));
  const double cut = b.boxes[0].max.x(), range = 0.03;
  long long want[2] = {0, 0};
  for (const Vec3& p : x) {
    if (p.x() < cut && cut - p.x() < range) ++want[0];
    if (p.x() >= cut && p.x() - cut < range) ++want[1];
  }
  const auto got = decomp::halo_counts(b, domain, x, range);
  EXPECT_EQ(got[0], want[0]);
  EXPECT_EQ(got[1], want[1]);
  EXPECT_GT(want[0], 0);
}

TEST(Bisection, BadArgumentsAreErrors) {
  const Box domain{Vec3(0, 0, 0), Vec3(1, 1, 1)};
  EXPECT_THROW(decomp::bisect(domain, 0.0, 2, {}, {}), wetsep::Error);
  EXPECT_THROW(decomp::bisect(domain, 0.1, 0, {}, {}), wetsep::Error);
  EXPECT_THROW(decomp::bisect(domain, 0.1, 2, {Vec3(0, 0, 0)}, {}), wetsep::Error);
}
