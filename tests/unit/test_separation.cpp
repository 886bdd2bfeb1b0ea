// Float-sink measures on arrangements whose answers are known by counting: products by density,
// purity and recovery, the separation criterion at its threshold, the free surface of a lattice
// column with splashes and floaters, the partition curve's rho50 and Ep by interpolation, and
// the separation time read back from a stats.csv.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>

#include "wetsep/analysis/separation.hpp"
#include "wetsep/core/error.hpp"

using namespace wetsep;
using namespace wetsep::analysis;

namespace {

SeparationSetup two_classes() {
  return make_separation_setup({"light", "heavy", "neutral"}, {800, 1200, 1000}, 1000.0, 0.0, 0.1,
                               std::nullopt, 0.004);
}

// n particles of class c at height z.
void add(std::vector<Vec3>& x, std::vector<int>& cls, int n, int c, double z) {
  for (int i = 0; i < n; ++i) {
    x.emplace_back(0.001 * i, 0.0, z);
    cls.push_back(c);
  }
}

}  // namespace

TEST(Separation, ProductsFollowTheDensityAndTheHeightDefaultsToMidDepth) {
  const SeparationSetup s = two_classes();
  EXPECT_EQ(s.product[0], Product::float_product);
  EXPECT_EQ(s.product[1], Product::sink_product);
  EXPECT_EQ(s.product[2], Product::neither);
  EXPECT_DOUBLE_EQ(s.height, 0.05);
  EXPECT_DOUBLE_EQ(make_separation_setup({"a"}, {900}, 1000, 0.01, 0.11, 0.03, 0.004).height, 0.03);
}

TEST(Separation, PurityRecoveryAndTheCriterion) {
  const SeparationSetup s = two_classes();
  std::vector<Vec3> x;
  std::vector<int> c;
  add(x, c, 96, 0, 0.099);  // floating light
  add(x, c, 4, 0, 0.02);    // light trapped low
  add(x, c, 90, 1, 0.01);   // heavy on the floor
  add(x, c, 10, 1, 0.07);   // heavy carried up: 90 % below, short of 95 %
  add(x, c, 5, 2, 0.06);    // neutral, in the float product
  SeparationState st = evaluate_separation(s, x, c, 0.1);
  EXPECT_EQ(st.cls[0].above, 96);
  EXPECT_EQ(st.cls[0].floating, 96);
  EXPECT_EQ(st.cls[0].top, 96);
  EXPECT_EQ(st.cls[1].bottom, 90);
  EXPECT_NEAR(st.cls[0].mean_z, (96 * 0.099 + 4 * 0.02) / 100, 1e-15);
  const double m = (96 * 0.099 + 4 * 0.02) / 100;
  EXPECT_NEAR(st.cls[0].std_z,
              std::sqrt((96 * (0.099 - m) * (0.099 - m) + 4 * (0.02 - m) * (0.02 - m)) / 100),
              1e-15);
  // Float product: 96 light + 10 heavy + 5 neutral; sink product: 4 light + 90 heavy.
  EXPECT_NEAR(st.float_purity, 96.0 / 111.0, 1e-15);
  EXPECT_NEAR(st.float_recovery, 0.96, 1e-15);
  EXPECT_NEAR(st.sink_purity, 90.0 / 94.0, 1e-15);
  EXPECT_NEAR(st.sink_recovery, 0.90, 1e-15);
  EXPECT_FALSE(st.separated);
  // Five heavy particles settle: 95 % of heavy below, 96 % of light above: separated.
  for (std::size_t i = 0; i < x.size(); ++i)
    if (c[i] == 1 && x[i].z() > 0.05 && x[i].x() < 0.0045) x[i].z() = 0.01;
  st = evaluate_separation(s, x, c, 0.1);
  EXPECT_EQ(st.cls[1].above, 5);
  EXPECT_TRUE(st.separated);
}

TEST(Separation, EmptyProductsAreUndefinedNotZero) {
  const SeparationSetup s = two_classes();
  std::vector<Vec3> x;
  std::vector<int> c;
  add(x, c, 10, 0, 0.09);
  add(x, c, 10, 1, 0.09);  // all above: the sink product is empty
  const SeparationState st = evaluate_separation(s, x, c, 0.1);
  EXPECT_TRUE(std::isnan(st.sink_purity));
  EXPECT_DOUBLE_EQ(st.sink_recovery, 0.0);
  EXPECT_DOUBLE_EQ(st.float_purity, 0.5);
  EXPECT_FALSE(st.separated);
  // A class with no particles (not inserted yet, or all removed) is not separated.
  std::vector<Vec3> y;
  std::vector<int> d;
  add(y, d, 10, 0, 0.09);
  EXPECT_FALSE(evaluate_separation(s, y, d, 0.1).separated);
}

TEST(Separation, FreeSurfaceOfALatticeColumnIgnoresSplashesAndFloaters) {
  const double dx = 0.004, floor = 0.0;
  std::vector<double> z;
  for (int k = 0; k < 25; ++k)     // a column 0.1 m deep, 100 particles a layer
    for (int i = 0; i < 100; ++i)  // (the top layer 60 % full, between floating spheres)
      if (k < 24 || i % 5 < 3) z.push_back((k + 0.5) * dx);
  for (int i = 0; i < 5; ++i) z.push_back(0.13 + 0.01 * i);  // splashed drops
  EXPECT_NEAR(free_surface_level(z, floor, dx, 0.05), 0.1, 1e-12);
  // A surface that rose by a third of a spacing (the lattice moved up).
  for (double& v : z) v += dx / 3;
  EXPECT_NEAR(free_surface_level(z, floor, dx, 0.05), 0.1 + dx / 3, 1e-12);
  // A shallow pool under many splash layers: the drops outnumber the water's layers.
  std::vector<double> pool;
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 100; ++i) pool.push_back((k + 0.5) * dx);
  for (int k = 0; k < 20; ++k) pool.push_back(0.02 + k * dx);
  EXPECT_NEAR(free_surface_level(pool, floor, dx, 0.006), 3 * dx, 1e-12);
}

TEST(Separation, PartitionCurveCutDensityAndEcartProbable) {
  // Ten classes, 850 ... 1150 kg/m^3; fractions to sink rising linearly from 0 at 925 to 1 at
  // 1075: rho25 = 962.5, rho50 = 1000, rho75 = 1037.5, Ep = 37.5 kg/m^3.
  std::vector<std::string> names;
  std::vector<double> rho;
  for (int k = 0; k < 10; ++k) {
    names.push_back("c" + std::to_string(k));
    rho.push_back(850 + 300.0 * k / 9);
  }
  const SeparationSetup s = make_separation_setup(names, rho, 1000, 0.0, 0.1, 0.05, 0.004);
  std::vector<Vec3> x;
  std::vector<int> c;
  for (int k = 0; k < 10; ++k) {
    const double f = std::clamp((rho[k] - 925.0) / 150.0, 0.0, 1.0);
    const int sink = static_cast<int>(std::lround(1000 * f));
    add(x, c, sink, k, 0.01);
    add(x, c, 1000 - sink, k, 0.09);
  }
  const PartitionCurve pc = partition_curve(s, evaluate_separation(s, x, c, 0.1));
  ASSERT_EQ(pc.points.size(), 10u);
  ASSERT_TRUE(pc.rho50 && pc.rho25 && pc.rho75 && pc.ep);
  // The lattice of densities and the rounding to whole particles cost ~1 kg/m^3 at most.
  EXPECT_NEAR(*pc.rho50, 1000.0, 0.5);
  EXPECT_NEAR(*pc.rho25, 962.5, 1.0);
  EXPECT_NEAR(*pc.rho75, 1037.5, 1.0);
  EXPECT_NEAR(*pc.ep, 37.5, 1.0);
  std::printf(
      "partition: rho25 %.2f rho50 %.2f rho75 %.2f Ep %.2f kg/m^3 (exact 962.5, 1000, "
      "1037.5, 37.5)\n",
      *pc.rho25, *pc.rho50, *pc.rho75, *pc.ep);
  // A class without particles leaves the curve running between its neighbours.
  std::vector<Vec3> x2;
  std::vector<int> c2;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (c[i] != 4) x2.push_back(x[i]), c2.push_back(c[i]);
  const PartitionCurve gap = partition_curve(s, evaluate_separation(s, x2, c2, 0.1));
  ASSERT_TRUE(gap.rho50.has_value());
  EXPECT_NEAR(*gap.rho50, 1000.0, 1.0);
  // A feed not yet split: no cut density.
  std::vector<Vec3> y;
  std::vector<int> d;
  for (int k = 0; k < 10; ++k) add(y, d, 10, k, 0.09);
  EXPECT_FALSE(partition_curve(s, evaluate_separation(s, y, d, 0.1)).rho50.has_value());
}

TEST(Separation, SeparationTimeIsTheFirstSeparatedRow) {
  const auto p =
      std::filesystem::temp_directory_path() /
      ("wetsep_sep_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + ".csv");
  {
    std::ofstream f(p);
    f << "time,a,separated\n0,1,0\n0.5,1,0\n0.75,2,1\n1.0,2,1\n";
  }
  EXPECT_DOUBLE_EQ(separation_time(p.string()).value(), 0.75);
  {
    std::ofstream f(p);
    f << "time,a,separated\n0,1,0\n";
  }
  EXPECT_FALSE(separation_time(p.string()).has_value());
  {
    std::ofstream f(p);
    f << "time,a\n0,1\n";
  }
  EXPECT_THROW(separation_time(p.string()), Error);
  std::filesystem::remove(p);
}
