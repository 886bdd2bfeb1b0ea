// ExactSum (core/exact_sum.hpp): the sum of the same terms is the same bits in any order and
// split in any parts (a run across ranks sums its parts' integer words), and it is exact where
// a sum of doubles is not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "wetsep/core/exact_sum.hpp"

using wetsep::ExactSum;

namespace {

std::vector<double> terms(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> v(n);
  // Magnitudes from 1e-12 to 1e6, both signs: the cancellations a plain sum rounds.
  for (double& x : v) x = u(rng) * std::pow(10.0, 18.0 * std::abs(u(rng)) - 12.0);
  return v;
}

}  // namespace

TEST(ExactSum, TheSameBitsInAnyOrderAndSplit) {
  std::vector<double> v = terms(20000, 7);
  ExactSum whole;
  double plain = 0.0;
  for (const double x : v) whole.add(x), plain += x;
  std::mt19937_64 rng(3);
  int plain_differs = 0;
  for (int trial = 0; trial < 5; ++trial) {
    std::shuffle(v.begin(), v.end(), rng);
    // Three parts, summed as ranks sum them: their words element by element.
    ExactSum part[3];
    double shuffled = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) part[i % 3].add(v[i]), shuffled += v[i];
    long long w[3][ExactSum::kWords], total[ExactSum::kWords] = {};
    for (int k = 0; k < 3; ++k) part[k].to_words(w[k]);
    for (int j = 0; j < ExactSum::kWords; ++j) total[j] = w[0][j] + w[1][j] + w[2][j];
    ExactSum joined;
    joined.from_words(total);
    EXPECT_EQ(joined.value(), whole.value()) << "trial " << trial;
    plain_differs += shuffled != plain;
  }
  std::printf("sum of %zu terms: %.17g; the plain sum in another order differed %d times of 5\n",
              v.size(), whole.value(), plain_differs);
}

TEST(ExactSum, ExactWhereDoublesRound) {
  ExactSum s;
  s.add(1e16);
  s.add(1.0);
  s.add(-1e16);
  EXPECT_EQ(s.value(), 1.0);  // (a double sum in this order gives 0)
  // 0.1 as a double is 0.1000000000000000055511151231257827...: ten of them, exactly and rounded
  // once, are 1; added as doubles, 0.9999999999999999.
  ExactSum t;
  double plain = 0.0;
  for (int i = 0; i < 10; ++i) t.add(0.1), plain += 0.1;
  EXPECT_EQ(t.value(), 1.0);
  EXPECT_NE(plain, 1.0);
  ExactSum u;
  u.add(-2.5);
  u.add(0.75);
  EXPECT_EQ(u.value(), -1.75);
  ExactSum tiny;
  tiny.add(0x1p-150);
  tiny.add(0x1p-150);
  EXPECT_EQ(tiny.value(), 0x1p-149);
}

TEST(ExactSum, ANonFiniteOrTooLargeTermMakesTheSumNotFinite) {
  ExactSum a;
  a.add(1.0);
  a.add(std::nan(""));
  EXPECT_TRUE(std::isnan(a.value()));
  ExactSum b;
  b.add(0x1p70);
  EXPECT_TRUE(std::isnan(b.value()));
  ExactSum c, d;
  c.add(2.0);
  d.add(std::numeric_limits<double>::infinity());
  c.add(d);
  EXPECT_TRUE(std::isnan(c.value()));
}
