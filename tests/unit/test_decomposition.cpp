// The decomposition (lib/wetsep/decomposition): ranges that cover the particles and follow the
// measured busy times, the owner of a particle, and each part's halo against brute force on
// random points in cell-like order — its ghosts are exactly the partners of its owned particles
// that others own, and what a part sends to another is, entry by entry, what that one receives —
// with the partners from a list (as the DEM's) and from a cell walk within a radius (as the
// fluid's and the coupling's).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <set>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/decomposition/halo.hpp"
#include "wetsep/decomposition/partition.hpp"
#include "wetsep/neighbors/cell_grid.hpp"
#include "wetsep/neighbors/pair_driver.hpp"

using wetsep::Vec3;
namespace decomp = wetsep::decomp;

namespace {

// Points along x (sorted, as particles in cell order are) and their partners within r (CSR).
struct Points {
  std::vector<Vec3> x;
  std::vector<int> start, partner;
};

Points random_points(int n, double r, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Points p;
  for (int i = 0; i < n; ++i) p.x.push_back(Vec3(u(rng), 0.2 * u(rng), 0.2 * u(rng)));
  std::sort(p.x.begin(), p.x.end(), [](const Vec3& a, const Vec3& b) { return a.x() < b.x(); });
  p.start.push_back(0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j)
      if (j != i && (p.x[i] - p.x[j]).squaredNorm() < r * r) p.partner.push_back(j);
    p.start.push_back(static_cast<int>(p.partner.size()));
  }
  return p;
}

}  // namespace

TEST(Decomposition, EvenRangesCoverTheParticlesAndOwnersAreFound) {
  std::vector<int> split;
  decomp::even_split(split, 3, 10);
  EXPECT_EQ(split, (std::vector<int>{0, 3, 6, 10}));
  for (int g = 0; g < 10; ++g) {
    const int t = decomp::owner_of(split, g);
    EXPECT_GE(g, split[t]);
    EXPECT_LT(g, split[t + 1]);
  }
  // Empty ranges are skipped.
  const std::vector<int> gaps{0, 4, 4, 4, 9};
  EXPECT_EQ(decomp::owner_of(gaps, 3), 0);
  EXPECT_EQ(decomp::owner_of(gaps, 4), 3);
  EXPECT_EQ(decomp::owner_of(gaps, 8), 3);
}

TEST(Decomposition, RebalanceMovesWorkFromTheSlowPart) {
  // Part 0 took three times as long per particle: its range shrinks, the total stays, and the
  // ranges stay ordered; idle measurements leave the ranges as they are.
  std::vector<int> split;
  decomp::even_split(split, 2, 1000);
  std::vector<double> busy{3.0, 1.0};
  decomp::rebalance(split, busy);
  std::printf("ranges after one rebalance: [0, %d) [%d, %d)\n", split[1], split[1], split[2]);
  EXPECT_EQ(split.front(), 0);
  EXPECT_EQ(split.back(), 1000);
  // Half way from 500 to the equal-time size 250: 375.
  EXPECT_EQ(split[1], 375);
  EXPECT_EQ(busy, (std::vector<double>{0.0, 0.0}));
  std::vector<double> idle{0.0, 0.0};
  const std::vector<int> before = split;
  decomp::rebalance(split, idle);  // (no time measured: each range keeps its size)
  EXPECT_EQ(split, before);
}

TEST(Decomposition, HalosHoldThePartnersOfTheOwnedAndAgreeOnTheMessages) {
  const double r = 0.06;
  const Points p = random_points(600, r, 7);
  const int n = static_cast<int>(p.x.size());
  for (int parts : {1, 2, 3, 5}) {
    std::vector<int> split;
    decomp::even_split(split, parts, n);
    std::vector<decomp::Halo> halos(parts);
    for (int me = 0; me < parts; ++me)
      halos[me].build(split, me, [&](int g, auto&& visit) {
        for (int k = p.start[g]; k < p.start[g + 1]; ++k) visit(p.partner[k]);
      });
    long long ghosts = 0;
    for (int me = 0; me < parts; ++me) {
      const decomp::Halo& h = halos[me];
      // Brute force: the owned range and every partner of it.
      std::set<int> want;
      for (int g = split[me]; g < split[me + 1]; ++g) {
        want.insert(g);
        for (int j = 0; j < n; ++j)
          if (j != g && (p.x[g] - p.x[j]).squaredNorm() < r * r) want.insert(j);
      }
      ASSERT_EQ(std::vector<int>(want.begin(), want.end()), h.global) << "part " << me;
      EXPECT_EQ(h.owned_end - h.owned_begin, split[me + 1] - split[me]);
      for (int l = h.owned_begin; l < h.owned_end; ++l)
        EXPECT_EQ(decomp::owner_of(split, h.global[l]), me);
      ghosts += h.ghosts();
      for (int u = 0; u < parts; ++u) {
        if (u == me) {
          EXPECT_TRUE(h.send[u].empty() && h.recv[u].empty());
          continue;
        }
        // Part u receives from me, in order, what me sends to it.
        const decomp::Halo& o = halos[u];
        ASSERT_EQ(h.send[u].size(), o.recv[me].size()) << me << " -> " << u;
        for (std::size_t a = 0; a < h.send[u].size(); ++a)
          EXPECT_EQ(h.global[h.send[u][a]], o.global[o.recv[me][a]]);
      }
    }
    std::printf("%d parts: %lld ghosts for %d particles\n", parts, ghosts, n);
    if (parts == 1) {
      EXPECT_EQ(ghosts, 0);
    } else {
      EXPECT_GT(ghosts, 0);
    }
  }
}

TEST(Decomposition, GatherAndScatterRoundTripTheOwnedParticles) {
  const Points p = random_points(200, 0.08, 3);
  std::vector<int> split;
  decomp::even_split(split, 3, 200);
  std::vector<double> field(200), back(200, -1.0);
  for (int g = 0; g < 200; ++g) field[g] = 0.5 * g;
  for (int me = 0; me < 3; ++me) {
    decomp::Halo h;
    h.build(split, me, [&](int g, auto&& visit) {
      for (int k = p.start[g]; k < p.start[g + 1]; ++k) visit(p.partner[k]);
    });
    std::vector<double> mine;
    decomp::gather(h, mine, field);
    for (int l = 0; l < h.size(); ++l) EXPECT_EQ(mine[l], field[h.global[l]]);
    decomp::scatter_owned(h, back, mine);
  }
  EXPECT_EQ(back, field);
}

TEST(Decomposition, HalosFromACellWalkAreThoseFromTheList) {
  // The fluid's relation: partners within a radius, found by the pair driver's cell walk (in the
  // grid's order, the query itself included), gives the same halos as the sorted list.
  const double r = 0.05;
  const Points p = random_points(800, r, 11);
  wetsep::CellGrid grid;
  grid.setup(wetsep::Box{Vec3(0, 0, 0), Vec3(1, 0.2, 0.2)}, r, {false, false, false});
  grid.build(p.x);
  std::vector<int> split;
  decomp::even_split(split, 3, 800);
  for (int me = 0; me < 3; ++me) {
    decomp::Halo from_list, from_cells;
    from_list.build(split, me, [&](int g, auto&& visit) {
      for (int k = p.start[g]; k < p.start[g + 1]; ++k) visit(p.partner[k]);
    });
    from_cells.build(split, me, [&](int g, auto&& visit) {
      wetsep::pairs::for_each_partner(grid, p.x.data(), p.x[g], r * r,
                                      [&](int j, const Vec3&, double) { visit(j); });
    });
    EXPECT_EQ(from_list.global, from_cells.global) << "part " << me;
    EXPECT_EQ(from_list.send, from_cells.send) << "part " << me;
    EXPECT_EQ(from_list.recv, from_cells.recv) << "part " << me;
    std::printf("part %d: %d owned, %d ghosts\n", me, from_cells.owned_end - from_cells.owned_begin,
                from_cells.ghosts());
  }
}
