// CellGrid against brute force: every pair closer than the cell size is found by for_each_near
// (points outside the domain included, clamped into the border cells), sorted() is a permutation
// in cell order, and a huge domain with tiny cells keeps the grid bounded and still correct.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/neighbors/cell_grid.hpp"
#include "wetsep/neighbors/pair_driver.hpp"

using wetsep::Box;
using wetsep::CellGrid;
using wetsep::Vec3;

namespace {

using Pairs = std::set<std::pair<int, int>>;

Pairs brute_force_pairs(const std::vector<Vec3>& pts, double r) {
  Pairs out;
  const double r2 = r * r;
  for (int i = 0; i < static_cast<int>(pts.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(pts.size()); ++j)
      if ((pts[i] - pts[j]).squaredNorm() < r2) out.insert({i, j});
  return out;
}

// Pairs closer than r among the candidates for_each_near offers; also checks that no point is
// offered twice for one query.
Pairs grid_pairs(const CellGrid& grid, const std::vector<Vec3>& pts, double r) {
  Pairs out;
  const double r2 = r * r;
  std::vector<int> seen(pts.size(), -1);
  for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
    bool self = false;
    grid.for_each_near(pts[i], [&](int j) {
      EXPECT_GE(j, 0);
      EXPECT_LT(j, static_cast<int>(pts.size()));
      EXPECT_NE(seen[j], i) << "point " << j << " offered twice to " << i;
      seen[j] = i;
      if (j == i) self = true;
      if (j > i && (pts[i] - pts[j]).squaredNorm() < r2) out.insert({i, j});
    });
    EXPECT_TRUE(self) << "point " << i << " is not among its own neighbours";
  }
  return out;
}

void check_sorted(const CellGrid& grid, const std::vector<Vec3>& pts) {
  const auto& dims = grid.dims();
  const int ncell = dims[0] * dims[1] * dims[2];
  const auto& sorted = grid.sorted();
  ASSERT_EQ(sorted.size(), pts.size());
  std::vector<int> perm(sorted);
  std::sort(perm.begin(), perm.end());
  for (int i = 0; i < static_cast<int>(perm.size()); ++i)
    ASSERT_EQ(perm[i], i) << "not a permutation";
  EXPECT_EQ(grid.cell_begin(0), 0);
  EXPECT_EQ(grid.cell_end(ncell - 1), static_cast<int>(pts.size()));
  for (int c = 0; c < ncell; ++c) {
    ASSERT_LE(grid.cell_begin(c), grid.cell_end(c));
    if (c + 1 < ncell) {
      ASSERT_EQ(grid.cell_end(c), grid.cell_begin(c + 1));
    }
    for (int s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
      EXPECT_EQ(grid.cell_of(pts[sorted[s]]), c);
      if (s > grid.cell_begin(c)) {
        EXPECT_LT(sorted[s - 1], sorted[s]) << "cell " << c;
      }
    }
  }
}

std::vector<Vec3> random_points(std::mt19937_64& rng, const Box& region, int n) {
  std::vector<Vec3> pts;
  pts.reserve(n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < n; ++i)
    pts.push_back(region.min + Vec3(u(rng), u(rng), u(rng)).cwiseProduct(region.size()));
  return pts;
}

}  // namespace

TEST(CellGrid, NearPairsMatchBruteForceWithPointsOutsideTheDomain) {
  std::mt19937_64 rng(1);
  const Box domain{Vec3(-1.0, 0.0, -2.0), Vec3(1.0, 0.5, 3.0)};  // not a cube
  for (double h : {0.07, 0.2, 0.33, 0.6}) {
    SCOPED_TRACE(h);
    // Inside, and up to one domain size outside on every side (clamped to the border cells).
    std::vector<Vec3> pts = random_points(rng, domain, 1500);
    const Box wide{domain.min - domain.size(), domain.max + domain.size()};
    const auto outside = random_points(rng, wide, 600);
    pts.insert(pts.end(), outside.begin(), outside.end());
    // A cluster straddling a corner of the domain, where outside points crowd the border cells.
    const auto cluster = random_points(
        rng, Box{domain.max - Vec3::Constant(h), domain.max + Vec3::Constant(h)}, 300);
    pts.insert(pts.end(), cluster.begin(), cluster.end());
    // Exactly on the domain's faces and corners.
    pts.push_back(domain.min);
    pts.push_back(domain.max);
    pts.push_back(Vec3(domain.max.x(), domain.min.y(), 0.0));

    CellGrid grid;
    grid.setup(domain, h);
    EXPECT_GE(grid.cell_size(), h);
    for (int d = 0; d < 3; ++d) {
      EXPECT_GE(grid.dims()[d], 1);
      EXPECT_GE(grid.dims()[d] * grid.cell_size(), domain.size()[d] * (1 - 1e-12));
    }
    grid.build(pts);
    const Pairs expected = brute_force_pairs(pts, h);
    EXPECT_GT(expected.size(), 0u);
    EXPECT_EQ(grid_pairs(grid, pts, h), expected);
    // All pairs within the actual cell size too (the grid may widen the cells).
    EXPECT_EQ(grid_pairs(grid, pts, grid.cell_size()), brute_force_pairs(pts, grid.cell_size()));
    check_sorted(grid, pts);
    // Points outside land in the border cells. The cells are cubes, so in some directions the
    // grid reaches beyond domain.max: there the border is the grid's end, not the domain's.
    const auto top = grid.coords_of(domain.max);
    for (const Vec3& p : outside) {
      const auto c = grid.coords_of(p);
      for (int d = 0; d < 3; ++d) {
        ASSERT_GE(c[d], 0);
        ASSERT_LT(c[d], grid.dims()[d]);
        if (p[d] < domain.min[d]) {
          EXPECT_EQ(c[d], 0);
        }
        if (p[d] > domain.max[d]) {
          EXPECT_GE(c[d], top[d]);
        }
        if (p[d] >= domain.min[d] + grid.dims()[d] * grid.cell_size()) {
          EXPECT_EQ(c[d], grid.dims()[d] - 1);
        }
      }
    }
  }
}

TEST(CellGrid, SortedIsAPermutationAscendingWithinEachCellAcrossRebuilds) {
  std::mt19937_64 rng(2);
  const Box domain{Vec3::Zero(), Vec3(1.0, 1.0, 1.0)};
  CellGrid grid;
  grid.setup(domain, 0.1);
  EXPECT_EQ(grid.dims()[0], 10);
  EXPECT_EQ(grid.dims()[1], 10);
  EXPECT_EQ(grid.dims()[2], 10);
  // Rebuilding with more, then fewer, then no points (scratch buffers are reused).
  for (int n : {500, 3000, 17, 0, 1, 800}) {
    SCOPED_TRACE(n);
    auto pts = random_points(rng, Box{Vec3::Constant(-0.2), Vec3::Constant(1.2)}, n);
    // Many points in one cell so that the within-cell order matters.
    for (int i = 0; i < n / 4; ++i) pts[rng() % pts.size()] = Vec3(0.55, 0.55, 0.55);
    grid.build(pts);
    check_sorted(grid, pts);
    EXPECT_EQ(grid_pairs(grid, pts, 0.1), brute_force_pairs(pts, 0.1));
  }
}

TEST(CellGrid, CellOfMatchesCoordsOf) {
  CellGrid grid;
  grid.setup(Box{Vec3(-1, -2, -3), Vec3(1, 2, 3)}, 0.5);
  const auto d = grid.dims();
  EXPECT_EQ(d[0], 4);
  EXPECT_EQ(d[1], 8);
  EXPECT_EQ(d[2], 12);
  std::mt19937_64 rng(3);
  for (const Vec3& p : random_points(rng, Box{Vec3(-2, -3, -4), Vec3(2, 3, 4)}, 500)) {
    const auto c = grid.coords_of(p);
    EXPECT_EQ(grid.cell_of(p), grid.index(c[0], c[1], c[2]));
    for (int k = 0; k < 3; ++k) {
      const double lo = -1.0 - k + (c[k]) * 0.5;  // origin -1, -2, -3; cell 0.5
      if (c[k] > 0) {
        EXPECT_GE(p[k], lo - 1e-12);
      }
      if (c[k] < d[k] - 1) {
        EXPECT_LT(p[k], lo + 0.5 + 1e-12);
      }
    }
  }
  EXPECT_THROW(grid.setup(Box{Vec3::Zero(), Vec3::Ones()}, 0.0), wetsep::Error);
  EXPECT_THROW(grid.setup(Box{Vec3::Zero(), Vec3::Ones()}, -1.0), wetsep::Error);
  EXPECT_THROW(grid.setup(Box{Vec3::Zero(), Vec3::Ones()}, std::nan("")), wetsep::Error);
}

TEST(CellGrid, HugeDomainWithTinyCellsStaysBoundedAndFindsAllPairs) {
  const double h = 1e-3;
  for (const Box& domain : {Box{Vec3::Constant(-1e3), Vec3::Constant(1e3)},
                            Box{Vec3(0, 0, 0), Vec3(1e6, 1e-3, 1e-3)},     // long and thin
                            Box{Vec3(0, 0, 0), Vec3(50.0, 50.0, 0.0)}}) {  // flat
    SCOPED_TRACE(domain.max.transpose());
    CellGrid grid;
    grid.setup(domain, h);
    const auto& d = grid.dims();
    const double cells = double(d[0]) * d[1] * d[2];
    EXPECT_LE(cells, double(1 << 21));
    EXPECT_GE(grid.cell_size(), h);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(d[k], 1);
      EXPECT_GE(d[k] * grid.cell_size(), domain.size()[k] * (1 - 1e-12));
    }
    // Particles in a small cluster (dense enough for close pairs) and a few scattered ones.
    std::mt19937_64 rng(4);
    const Vec3 c = domain.min + 0.37 * domain.size();
    auto pts = random_points(rng, Box{c - Vec3::Constant(0.01), c + Vec3::Constant(0.01)}, 2000);
    const auto scattered = random_points(rng, domain, 300);
    pts.insert(pts.end(), scattered.begin(), scattered.end());
    grid.build(pts);
    const Pairs expected = brute_force_pairs(pts, h);
    EXPECT_GT(expected.size(), 0u);
    EXPECT_EQ(grid_pairs(grid, pts, h), expected);
    check_sorted(grid, pts);
  }
}

TEST(CellGrid, PointsFarOutsideAreClampedIntoTheBorderCells) {
  // "Points outside are clamped to the border cells, so no point is ever lost by the search":
  // also points so far out that (p - origin) / cell does not fit an int (a particle that escaped).
  CellGrid grid;
  const Box domain{Vec3::Zero(), Vec3::Ones()};
  grid.setup(domain, 0.1);
  const std::vector<Vec3> far = {Vec3(1e12, 0.5, 0.5), Vec3(0.5, -1e12, 0.5), Vec3(0.5, 0.5, 3e9),
                                 Vec3(1e300, 1e300, -1e300)};
  for (const Vec3& p : far) {
    SCOPED_TRACE(p.transpose());
    const auto c = grid.coords_of(p);
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(c[k], 0);
      ASSERT_LT(c[k], grid.dims()[k]);
      if (p[k] > 1.0) {
        EXPECT_EQ(c[k], grid.dims()[k] - 1);
      }
      if (p[k] < 0.0) {
        EXPECT_EQ(c[k], 0);
      }
    }
  }
  // Only reached when the coordinates above are in range (else build would write out of bounds).
  std::vector<Vec3> pts = far;
  pts.push_back(Vec3(0.5, 0.5, 0.5));
  grid.build(pts);
  check_sorted(grid, pts);
  int found = 0;
  grid.for_each_near(Vec3(2e12, 0.5, 0.5), [&](int j) { found += j == 0; });
  EXPECT_EQ(found, 1);
}

// Periodic axes: the pairs within r under the minimum-image convention, against brute force, for
// periods of 2, 2.5 and 5 interaction radii (one, two and five cells along the axis), and
// wrap() maps a point back into the period.
TEST(CellGrid, PeriodicAxesFindEveryMinimumImagePair) {
  std::mt19937 rng(7);
  for (double period : {2.0, 2.5, 5.0}) {
    const double r = 1.0;
    const Box domain{Vec3(0, 0, 0), Vec3(period, 6.0, 3.0)};
    CellGrid grid;
    grid.setup(domain, r, {true, false, true});
    std::uniform_real_distribution<double> ux(0.0, period), uy(0.0, 6.0), uz(0.0, 3.0);
    std::vector<Vec3> pts;
    for (int i = 0; i < 400; ++i) pts.emplace_back(ux(rng), uy(rng), uz(rng));
    grid.build(pts);
    Pairs brute, found;
    for (int i = 0; i < 400; ++i)
      for (int j = i + 1; j < 400; ++j)
        if (grid.periodic_delta(pts[i] - pts[j]).norm() < r) brute.insert({i, j});
    for (int i = 0; i < 400; ++i) {
      std::vector<int> seen;
      grid.for_each_near(pts[i], [&](int j) {
        seen.push_back(j);
        if (j > i && grid.periodic_delta(pts[i] - pts[j]).norm() < r) found.insert({i, j});
      });
      std::sort(seen.begin(), seen.end());
      EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end()) << "a point twice";
    }
    EXPECT_EQ(found, brute) << "period " << period;
    EXPECT_GT(brute.size(), 100u);
    const Vec3 w = grid.wrap(Vec3(period + 0.25, 1.0, -0.5));
    EXPECT_NEAR(w.x(), 0.25, 1e-12);
    EXPECT_NEAR(w.z(), 2.5, 1e-12);
    EXPECT_EQ(w.y(), 1.0);
  }
  CellGrid g;
  EXPECT_THROW(g.setup(Box{Vec3::Zero(), Vec3(1.5, 5, 5)}, 1.0, {true, false, false}),
               wetsep::Error);
}

// for_each_range_within with cells of a third, half and the full radius, on non-periodic and
// periodic axes (a period as short as twice the radius, so a span can cover it), query points
// inside the domain, on its edges and far outside (clamped into border cells): every minimum-image
// pair closer than the radius is offered, no point twice, and with half-radius cells far fewer
// candidates than the 27 radius-sized cells hold.
TEST(CellGrid, RangesWithinTheRadiusMatchBruteForce) {
  std::mt19937_64 rng(11);
  const double r = 1.0;
  for (const std::array<bool, 3> periodic :
       {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, false, true},
        std::array<bool, 3>{true, true, true}}) {
    for (double cell : {r / 2.0, r / 1.5, r}) {
      const Box domain{Vec3(0, 0, 0), Vec3(2.0, 5.0, 3.3)};
      CellGrid grid;
      grid.setup(domain, cell, periodic, r);
      // Points inside, and (on the non-periodic axes) some outside the domain.
      std::vector<Vec3> pts = random_points(rng, domain, 600);
      for (const auto& p : random_points(rng, Box{Vec3(-3, -3, -3), Vec3(5, 8, 6)}, 60))
        pts.push_back(grid.wrap(p));
      grid.build(pts);
      long long candidates = 0, missing = 0, twice = 0, pairs = 0;
      std::vector<int> seen(pts.size(), -1);
      for (int i = 0; i < static_cast<int>(pts.size()); ++i) {
        grid.for_each_range_within(pts[i], r, [&](int begin, int end) {
          for (int s = begin; s < end; ++s) {
            const int j = grid.sorted()[s];
            if (seen[j] == i) ++twice;
            seen[j] = i;
            ++candidates;
          }
        });
        for (int j = 0; j < static_cast<int>(pts.size()); ++j)
          if (grid.periodic_delta(pts[i] - pts[j]).norm() < r) {
            ++pairs;
            if (seen[j] != i) ++missing;
          }
      }
      std::printf(
          "[ranges] periodic %d%d%d, cells %.2f r: %lld pairs, %lld candidates (%.2f per "
          "pair), %lld missing, %lld twice\n",
          periodic[0], periodic[1], periodic[2], cell / r, pairs, candidates,
          double(candidates) / pairs, missing, twice);
      EXPECT_EQ(missing, 0);
      EXPECT_EQ(twice, 0);
      EXPECT_GT(pairs, 1000);
      if (cell == r / 2.0) {
        EXPECT_LT(double(candidates) / pairs, 3.0);
      }
    }
  }
  CellGrid g;  // the period must be twice the radius, not twice the cell
  EXPECT_THROW(g.setup(Box{Vec3::Zero(), Vec3(1.5, 5, 5)}, 0.5, {true, false, false}, 1.0),
               wetsep::Error);
}

// pairs::RowCache: points that drift step by step (across the periodic boundaries and out of the
// domain on the open axes), the grid built again each step; every query's partners within the
// radius, in their order, are the same with the rows kept over steps as with a search made
// anew, for cells of half the radius on open and periodic axes (a period long enough to cache,
// and one so short that the cache stands aside). The kept rows hold more candidates than a
// fresh search (they were made for the radius plus the skin), so they are the ones used.
TEST(CellGrid, RowsKeptOverStepsGiveTheSamePartnersInTheSameOrder) {
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1.0;
  struct Setup {
    std::array<bool, 3> periodic;
    Vec3 extent;
    bool cached;
  };
  for (const Setup& c : {Setup{{false, false, false}, Vec3(4.0, 5.0, 3.3), true},
                         Setup{{true, false, true}, Vec3(4.0, 5.0, 4.5), true},
                         Setup{{true, true, true}, Vec3(2.0, 5.0, 3.3), false}}) {
    const Box domain{Vec3(0, 0, 0), c.extent};
    CellGrid grid;
    grid.setup(domain, 0.5 * r, c.periodic, r);
    std::vector<Vec3> pts = random_points(rng, domain, 500);
    wetsep::pairs::RowCache cache(0.1);
    long long pairs = 0, differ = 0, kept_candidates = 0, fresh_candidates = 0;
    const int n = static_cast<int>(pts.size());
    for (int step = 0; step < 30; ++step) {
      for (auto& p : pts) p = grid.wrap(p + 0.04 * r * Vec3(u(rng), u(rng), u(rng)));
      grid.build(pts);
      cache.prepare(grid, n, r);
      for (int i = 0; i < n; ++i) {
        std::vector<int> fresh, kept;
        wetsep::pairs::for_each_partner_within(
            grid, pts.data(), pts[i], r, [&](int j, const Vec3&, double) { fresh.push_back(j); });
        wetsep::pairs::for_each_partner_within(
            grid, pts.data(), pts[i], r, [&](int j, const Vec3&, double) { kept.push_back(j); },
            &cache, i);
        pairs += static_cast<long long>(fresh.size());
        differ += fresh != kept;
        grid.for_each_range_within(pts[i], r, [&](int b, int e) { fresh_candidates += e - b; });
      }
      // The candidates of the kept rows (a second call with the same positions reads them).
      for (int i = 0; i < n; ++i)
        cache.for_each_row(grid, i, pts[i], [&](int c0, int c1) {
          kept_candidates += grid.cell_begin(c1) - grid.cell_begin(c0);
        });
    }
    std::printf(
        "[row cache] periodic %d%d%d: %lld partners, %lld queries differ; candidates "
        "%lld kept, %lld fresh\n",
        c.periodic[0], c.periodic[1], c.periodic[2], pairs, differ, kept_candidates,
        fresh_candidates);
    EXPECT_EQ(differ, 0);
    EXPECT_GT(pairs, 10000);
    if (c.cached)
      EXPECT_GT(kept_candidates, fresh_candidates);
    else
      EXPECT_EQ(kept_candidates, fresh_candidates);
  }
}

// occupied_within against brute force over the cells, on open and periodic axes: a cell is
// marked exactly when a point lies in a cell at most `reach` away along each axis.
TEST(CellGrid, OccupiedWithinMarksTheCellsNearPoints) {
  std::mt19937_64 rng(5);
  for (const std::array<bool, 3> periodic :
       {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, false, true}}) {
    const Box domain{Vec3(0, 0, 0), Vec3(4.0, 6.0, 3.0)};
    CellGrid grid;
    grid.setup(domain, 0.25, periodic, 0.5);
    const auto pts = random_points(rng, Box{Vec3(0.5, 1.0, 0.2), Vec3(1.5, 2.0, 0.8)}, 40);
    grid.build(pts);
    std::vector<unsigned char> near, scratch;
    const int reach = 3;
    grid.occupied_within(reach, near, scratch);
    const auto d = grid.dims();
    long long marked = 0, wrong = 0;
    for (int k = 0; k < d[2]; ++k)
      for (int j = 0; j < d[1]; ++j)
        for (int i = 0; i < d[0]; ++i) {
          const int c[3] = {i, j, k};
          bool expect = false;
          for (const Vec3& p : pts) {
            const auto q = grid.coords_of(p);
            bool in = true;
            for (int a = 0; a < 3 && in; ++a) {
              int dist = std::abs(q[a] - c[a]);
              if (periodic[a]) dist = std::min(dist, d[a] - dist);
              in = dist <= reach;
            }
            expect = expect || in;
          }
          marked += near[grid.index(i, j, k)];
          wrong += (near[grid.index(i, j, k)] != 0) != expect;
        }
    std::printf("[occupied] periodic %d%d%d: %lld of %d cells marked, %lld wrong\n", periodic[0],
                periodic[1], periodic[2], marked, d[0] * d[1] * d[2], wrong);
    EXPECT_EQ(wrong, 0);
    EXPECT_GT(marked, 0);
    EXPECT_LT(marked, d[0] * d[1] * d[2]);
  }
}
