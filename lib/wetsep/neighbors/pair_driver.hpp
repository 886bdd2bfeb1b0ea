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
//   RowCache                           the rows of cells a search visits, kept over steps
//
// The separation handed to a pair term is always r = x_query - x_partner (minimum image), with
// r2 = |r|^2.
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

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

// The rows of cells each query's search visits, kept over steps (a skin, as a Verlet list keeps
// partners): made for the radius plus a skin around the query's position then, they hold every
// cell the radius reaches from any position within the skin of it, so a query that has moved
// less than the skin takes them as they are and the others make them anew. The partners a
// search finds and their order are the same as without the cache: the extra cells only add
// candidates beyond the radius, and the rows come in the same order (z, then y, then x). They
// are cells, not points, so they stay valid when the points move between cells and the grid is
// built again; they depend on the grid's layout, the radius and the query's position alone.
// Before a loop over the queries: prepare() (serially); in it each query's entry is read and
// written by the thread that takes the query.
class RowCache {
 public:
  // `skin`: the share of the radius a query may move before its rows are made anew.
  explicit RowCache(double skin = 0.02) : skin_share_(skin) {}
  // For queries 0 .. n - 1 of `grid` within `radius`: the entries kept where the layout and the
  // radius are the ones they were made for (a query's entry is checked against its position,
  // so any renumbering of the queries is safe), all dropped otherwise.
  void prepare(const CellGrid& grid, int n, double radius) {
    const std::array<int, 3> dims = grid.dims();
    if (radius != radius_ || dims != dims_ || grid.widths() != widths_) {
      radius_ = radius, dims_ = dims, widths_ = grid.widths();
      skin_ = skin_share_ * radius;
      count_.clear();
      // Along a periodic axis of few cells a search may reach round the whole period, and then
      // lists its cells from the first instead of from the one it wraps to: the rows of the
      // larger radius would come in another order. No cache then.
      enabled_ = true;
      for (int a = 0; a < 3; ++a)
        if (grid.periodic()[a] && !(dims[a] > 2.0 * (radius + skin_) / grid.widths()[a] + 2.0))
          enabled_ = false;
    }
    count_.resize(n, kNone);
    rows_.resize(static_cast<std::size_t>(n) * kRows);
    x_ref_.resize(n);
  }
  double radius() const { return radius_; }  // the radius it was prepared for
  std::size_t memory_bytes() const {
    return count_.capacity() + rows_.capacity() * sizeof(std::uint32_t) +
           x_ref_.capacity() * sizeof(Vec3);
  }

  // f(c0, c1) for query q at xq: its rows' cells, as CellGrid::for_each_row_within(xq, radius)
  // gives them or a superset in the same order.
  template <class F>
  [[gnu::always_inline]] void for_each_row(const CellGrid& grid, int q, const Vec3& xq, F&& f) {
    if (!enabled_) {
      grid.for_each_row_within(xq, radius_, f);
      return;
    }
    std::uint32_t* const rows = rows_.data() + static_cast<std::size_t>(q) * kRows;
    if (count_[q] <= kRows && (xq - x_ref_[q]).squaredNorm() <= skin_ * skin_) {
      for (int k = 0; k < count_[q]; ++k) {
        const int c0 = static_cast<int>(rows[k] >> kLengthBits);
        f(c0, c0 + static_cast<int>(rows[k] & kLengthMask));
      }
      return;
    }
    // Made anew, for the radius plus the skin (a query whose rows do not fit is searched
    // without the cache, as it is, until it has moved the skin away).
    if (count_[q] == kUncached && (xq - x_ref_[q]).squaredNorm() <= skin_ * skin_) {
      grid.for_each_row_within(xq, radius_, f);
      return;
    }
    int n = 0;
    bool fits = true;
    grid.for_each_row_within(xq, radius_ + skin_, [&](int c0, int c1) {
      if (c1 == c0) return;
      const auto len = static_cast<std::uint32_t>(c1 - c0);
      if (n == kRows || static_cast<std::uint32_t>(c0) > kMaxCell || len > kLengthMask) {
        fits = false;
        return;
      }
      rows[n++] = (static_cast<std::uint32_t>(c0) << kLengthBits) | len;
    });
    x_ref_[q] = xq;
    if (!fits) {
      count_[q] = kUncached;
      grid.for_each_row_within(xq, radius_, f);
      return;
    }
    count_[q] = static_cast<unsigned char>(n);
    for (int k = 0; k < n; ++k) {
      const int c0 = static_cast<int>(rows[k] >> kLengthBits);
      f(c0, c0 + static_cast<int>(rows[k] & kLengthMask));
    }
  }

 private:
  // Per query up to kRows rows, each a first cell (24 bits) and a length (8 bits).
  static constexpr int kRows = 32;
  static constexpr unsigned char kNone = 255, kUncached = 254;
  static constexpr int kLengthBits = 8;
  static constexpr std::uint32_t kLengthMask = (1u << kLengthBits) - 1;
  static constexpr std::uint32_t kMaxCell = (1u << (32 - kLengthBits)) - 1;
  double skin_share_, skin_ = 0.0, radius_ = -1.0;
  Vec3 widths_ = Vec3::Zero();
  bool enabled_ = true;
  std::array<int, 3> dims_{0, 0, 0};
  std::vector<unsigned char> count_;
  std::vector<std::uint32_t> rows_;
  std::vector<Vec3> x_ref_;
};

[[gnu::always_inline]] inline int ranges_within(const CellGrid& grid, const Vec3& xi, double radius,
                                                Ranges& ranges, RowCache* cache = nullptr,
                                                int q = 0) {
  int nr = 0;
  const int* const start = grid.starts();
  const auto add = [&](int c0, int c1) {
    const int begin = start[c0], end = start[c1];
    if (begin == end) return;
    if (nr > 0 && ranges[nr - 1].second == begin)
      ranges[nr - 1].second = end;
    else
      ranges[nr++] = {begin, end};
  };
  if (cache && cache->radius() == radius)  // (one prepared for another radius: not used)
    cache->for_each_row(grid, q, xi, add);
  else
    grid.for_each_row_within(xi, radius, add);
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
// With `cache` (prepared for this grid and radius), query q's rows from it.
template <class Lanes, class Keep, class Evaluate>
[[gnu::always_inline]] inline void for_each_partner_batch(const CellGrid& grid, const Vec3* x,
                                                          const Vec3& xi, double radius, Lanes& L,
                                                          Keep keep, Evaluate&& evaluate,
                                                          RowCache* cache = nullptr, int q = 0) {
  Ranges ranges;
  const int nr = ranges_within(grid, xi, radius, ranges, cache, q);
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
                                                           const Vec3& xi, double radius, F&& f,
                                                           RowCache* cache = nullptr, int q = 0) {
  const int* const sorted = grid.sorted().data();
  const bool periodic = grid.any_periodic();
  const double radius2 = radius * radius;
  Ranges ranges;
  const int nr = ranges_within(grid, xi, radius, ranges, cache, q);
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
