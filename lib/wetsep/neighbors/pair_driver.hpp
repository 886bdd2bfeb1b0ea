// The one neighbour-pair driver: every pair loop of the fluid, the solids and the coupling runs
// through it. The driver owns what all of them share: the walk over the cells around a query,
// the minimum image along periodic axes, the cut-off test, the gathering of partners into
// vector lanes and the sharing of the queries among threads. What a loop adds is its pair term:
// a function of the query's and the partner's data, called for each partner in the grid's order
// (cell by cell, ascending index within a cell), so that a sum over partners is the same sum on
// any number of threads.
//
//   for_each_query / reduce_queries   the queries shared among threads (OpenMP, dynamic chunks)
//   for_each_partner                   partners within a fixed radius, cells at least the radius
//   for_each_partner_reaching          the same with a reach that depends on the partner
//   for_each_partner_batch             partners within a radius, cells of any size, in lanes
//
// The separation handed to a pair term is always r = x_query - x_partner (minimum image), with
// r2 = |r|^2.
#pragma once

#include <array>
#include <utility>

#include "wetsep/core/types.hpp"
#include "wetsep/neighbors/cell_grid.hpp"

namespace wetsep::pairs {

// How the queries are shared among threads: `count` threads taking `chunk` queries at a time
// (dynamic: the work per query varies with the neighbourhood).
struct Threads {
  int count = 1;
  int chunk = 64;
};

// body(i) for every query i in [0, n).
template <class Body>
void for_each_query(int n, Threads t, Body&& body) {
#pragma omp parallel for num_threads(t.count) schedule(dynamic, t.chunk)
  for (int i = 0; i < n; ++i) body(i);
}

// body(i, acc) for every query i in [0, n), each thread with its own accumulator starting at
// `init`; the threads' accumulators are then joined into one (join(total, part), total starting
// at `init`). The join must be commutative and associative up to the round-off a sum's order
// gives: with one thread the result is the serial loop's, bit for bit.
template <class Acc, class Body, class Join>
Acc reduce_queries(int n, Threads t, const Acc& init, Body&& body, Join&& join) {
  Acc total = init;
#pragma omp parallel num_threads(t.count)
  {
    Acc part = init;
#pragma omp for schedule(dynamic, t.chunk) nowait
    for (int i = 0; i < n; ++i) body(i, part);
#pragma omp critical(wetsep_pairs_join)
    join(total, part);
  }
  return total;
}

// The separation of a query at xi from a point at xj: minimum image along the periodic axes.
inline Vec3 separation(const CellGrid& grid, const Vec3& xi, const Vec3& xj) {
  Vec3 r = xi - xj;
  if (grid.any_periodic()) r = grid.periodic_delta(r);
  return r;
}

// f(j, r, r2) for every point j of `x` (sorted into `grid`, whose cells are at least the reach)
// in the 27 cells around xi with r2 < reach2(j), the squared reach to partner j.
template <class Reach2, class F>
void for_each_partner_reaching(const CellGrid& grid, const Vec3* x, const Vec3& xi, Reach2 reach2,
                               F&& f) {
  const int* const sorted = grid.sorted().data();
  const bool periodic = grid.any_periodic();
  grid.for_each_cell_near(grid.coords_of(xi), [&](int begin, int end) {
    for (int s = begin; s < end; ++s) {
      const int j = sorted[s];
      Vec3 r = xi - x[j];
      if (periodic) r = grid.periodic_delta(r);
      const double r2 = r.squaredNorm();
      if (r2 < reach2(j)) f(j, r, r2);
    }
  });
}

// f(j, r, r2) for every point j of `x` within sqrt(radius2) of xi (cells at least the radius).
template <class F>
void for_each_partner(const CellGrid& grid, const Vec3* x, const Vec3& xi, double radius2, F&& f) {
  for_each_partner_reaching(
      grid, x, xi, [radius2](int) { return radius2; }, std::forward<F>(f));
}

// The ranges of a grid's sorted() that hold every point within `radius` of xi (and some
// farther), adjacent ones joined: at most 72 with cells of half the radius (see
// CellGrid::for_each_range_within). Collected before the pair loop runs over them, so that the
// loop's sums stay in registers.
using Ranges = std::array<std::pair<int, int>, 128>;
[[gnu::always_inline]] inline int ranges_within(const CellGrid& grid, const Vec3& xi, double radius,
                                                Ranges& ranges) {
  int nr = 0;
  grid.for_each_range_within(xi, radius, [&](int begin, int end) {
    if (begin == end) return;
    if (nr > 0 && ranges[nr - 1].second == begin)
      ranges[nr - 1].second = end;
    else
      ranges[nr++] = {begin, end};
  });
  return nr;
}

// The partners of xi within `radius` among the points `x` (sorted into `grid`, cells of any
// size at least half the radius), gathered into the lanes of L: a lane holds j and the
// separation (rx, ry, rz, r2). Every candidate of the cells the radius reaches is written into
// the next lane and kept by a test without branches, keep(j, r, within) with within = (r2 <
// radius^2), which may refuse more (the query itself, a partner behind a face); evaluate(n) is
// called with the n kept lanes whenever the lanes are full and once at the end (n may be 0).
// Lanes: a struct with `static constexpr int size` and arrays j, rx, ry, rz, r2 of that size.
// (keep is taken by value: a copy the lanes' stores cannot alias stays in registers.)
template <class Lanes, class Keep, class Evaluate>
[[gnu::always_inline]] inline void for_each_partner_batch(const CellGrid& grid, const Vec3* x,
                                                          const Vec3& xi, double radius, Lanes& L,
                                                          Keep keep, Evaluate&& evaluate) {
  Ranges ranges;
  const int nr = ranges_within(grid, xi, radius, ranges);
  const int* const sorted = grid.sorted().data();
  const bool periodic = grid.any_periodic();
  const double radius2 = radius * radius;
  int nl = 0;
  for (int q = 0; q < nr; ++q) {
    for (int s = ranges[q].first; s < ranges[q].second; ++s) {
      const int j = sorted[s];
      Vec3 r = xi - x[j];
      if (periodic) r = grid.periodic_delta(r);
      const double r2 = r.squaredNorm();
      L.j[nl] = j;
      L.rx[nl] = r.x();
      L.ry[nl] = r.y();
      L.rz[nl] = r.z();
      L.r2[nl] = r2;
      nl += keep(j, r, static_cast<int>(r2 < radius2));
      if (nl == Lanes::size) {
        evaluate(nl);
        nl = 0;
      }
    }
  }
  evaluate(nl);
}

// f(j, r, r2) for every partner of xi within `radius` (cells of any size at least half the
// radius), in the grid's order; one scalar loop, for sums too small or too branchy for lanes.
template <class F>
[[gnu::always_inline]] inline void for_each_partner_within(const CellGrid& grid, const Vec3* x,
                                                           const Vec3& xi, double radius, F&& f) {
  const int* const sorted = grid.sorted().data();
  const bool periodic = grid.any_periodic();
  const double radius2 = radius * radius;
  Ranges ranges;
  const int nr = ranges_within(grid, xi, radius, ranges);
  for (int q = 0; q < nr; ++q) {
    for (int s = ranges[q].first; s < ranges[q].second; ++s) {
      const int j = sorted[s];
      Vec3 r = xi - x[j];
      if (periodic) r = grid.periodic_delta(r);
      const double r2 = r.squaredNorm();
      if (r2 < radius2) f(j, r, r2);
    }
  }
}

}  // namespace wetsep::pairs
