// One uniform cell grid (cell-linked list built by counting sort), used by every pair loop:
// solid-solid, fluid-fluid, fluid-wall and fluid-solid. Cells are at least the interaction radius,
// so all partners of a point lie in its own and the 26 surrounding cells. Any axis may be
// periodic: its cells then tile the domain exactly (at least 3 of them, so a neighbourhood never
// holds one cell twice) and the search wraps around; pair loops take the minimum image of the
// separation with periodic_delta(). A period must be at least twice the interaction radius, so
// that no pair is within reach through two images.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep {

class CellGrid {
 public:
  // Lay out cells of size >= `cell_size` over `domain` (points outside are clamped to the border
  // cells, so no point is ever lost by the search).
  // Along a periodic axis the period is the domain's extent; it must be at least 2 cell_size
  // (wetsep::Error otherwise).
  // `radius` is the interaction radius when the cells are smaller than it (for
  // for_each_range_within); by default the cell size.
  void setup(const Box& domain, double cell_size,
             std::array<bool, 3> periodic = {false, false, false}, double radius = 0.0);

  // Counting sort of the points into cells. After build(), cell_begin(c) .. cell_end(c) index
  // sorted(), which holds point indices in cell order (ascending index within a cell).
  void build(const std::vector<Vec3>& points);

  // For every cell: 1 if any point lies in a cell at most `reach` cells away along each axis
  // (periodic axes wrapping), else 0. A query whose own cell is 0 can find no point in the
  // cells up to `reach` away. By three separable passes; `out` and `scratch` are resized.
  void occupied_within(int reach, std::vector<unsigned char>& out,
                       std::vector<unsigned char>& scratch) const;

  int cell_of(const Vec3& p) const;
  std::array<int, 3> coords_of(const Vec3& p) const;
  int index(int i, int j, int k) const { return (k * dims_[1] + j) * dims_[0] + i; }
  const std::array<int, 3>& dims() const { return dims_; }
  int cell_begin(int c) const { return start_[c]; }
  int cell_end(int c) const { return start_[c + 1]; }
  int cell_count() const { return static_cast<int>(start_.size()) - 1; }
  const int* starts() const { return start_.data(); }  // cell_begin(c) = starts()[c]
  // The cell widths along each axis (cell_size() is the smallest).
  const Vec3& widths() const { return width_; }
  const std::vector<int>& sorted() const { return sorted_; }
  std::size_t memory_bytes() const {
    return (start_.capacity() + sorted_.capacity() + cell_of_point_.capacity() + fill_.capacity()) *
           sizeof(int);
  }
  double cell_size() const { return cell_; }  // the smallest cell width (>= the requested size)
  const std::array<bool, 3>& periodic() const { return periodic_; }
  bool any_periodic() const { return periodic_[0] || periodic_[1] || periodic_[2]; }
  const Vec3& period() const { return period_; }

  // Minimum image of a separation along the periodic axes.
  Vec3 periodic_delta(Vec3 d) const {
    for (int a = 0; a < 3; ++a)
      if (periodic_[a]) d[a] -= period_[a] * std::nearbyint(d[a] * inv_period_[a]);
    return d;
  }
  // Map a position back into the domain along the periodic axes.
  Vec3 wrap(Vec3 p) const {
    for (int a = 0; a < 3; ++a)
      if (periodic_[a]) {
        const double f = std::floor((p[a] - origin_[a]) * inv_period_[a]);
        if (f != 0.0) p[a] -= f * period_[a];
      }
    return p;
  }

  // Call f(j) for every point j in the 27 cells around point position p.
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    for_each_cell_near(coords_of(p), [&](int begin, int end) {
      for (int s = begin; s < end; ++s) f(sorted_[s]);
    });
  }

  // Call f(begin, end) with the range in sorted() of each of the (up to) 27 cells around the
  // cell with coordinates c, wrapping along periodic axes.
  template <class F>
  void for_each_cell_near(const std::array<int, 3>& c, F&& f) const {
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      if (periodic_[a] && dims_[a] >= 3) {
        lo[a] = c[a] - 1, hi[a] = c[a] + 1;
      } else if (periodic_[a]) {
        lo[a] = 0, hi[a] = dims_[a] - 1;  // one or two cells: each once
      } else {
        lo[a] = std::max(c[a] - 1, 0), hi[a] = std::min(c[a] + 1, dims_[a] - 1);
      }
    }
    for (int k = lo[2]; k <= hi[2]; ++k) {
      const int kk = k < 0 ? k + dims_[2] : (k >= dims_[2] ? k - dims_[2] : k);
      for (int j = lo[1]; j <= hi[1]; ++j) {
        const int jj = j < 0 ? j + dims_[1] : (j >= dims_[1] ? j - dims_[1] : j);
        for (int i = lo[0]; i <= hi[0]; ++i) {
          const int ii = i < 0 ? i + dims_[0] : (i >= dims_[0] ? i - dims_[0] : i);
          const int cell = index(ii, jj, kk);
          f(start_[cell], start_[cell + 1]);
        }
      }
    }
  }

  // Call f(begin, end) with ranges of sorted() that together hold every point within `radius`
  // of p (and some farther ones), for cells of any size: per row of cells along x whose (y, z)
  // box comes within the radius, the run of its cells the ball reaches, as one range (two where
  // a periodic x wraps). Border cells of a non-periodic axis reach to infinity outward, as the
  // points clamped into them do. With cells of half the radius this visits about a third of the
  // points that the 27 radius-sized cells around p hold; at most 6 x 6 rows (72 ranges) then
  // (6 per axis where p lies on a cell boundary, the radius being padded for rounding).
  template <class F>
  void for_each_range_within(const Vec3& p, double radius, F&& f) const {
    for_each_row_within(p, radius, [&](int c0, int c1) { f(start_[c0], start_[c1]); });
  }
  // The same ranges as cells: f(c0, c1) for the cells c0 .. c1 - 1 of each (one row's run of
  // consecutive cells along x), in the same order. They depend on the grid's layout alone, not
  // on the points in it (a pairs::RowCache keeps them over steps).
  template <class F>
  void for_each_row_within(const Vec3& p, double radius, F&& f) const {
    const double reach = radius * (1.0 + 1e-9);  // rounding of the cell coordinates
    double u[3];
    int lo[3], hi[3];
    bool all[3];
    for (int a = 0; a < 3; ++a) {
      double v = (p[a] - origin_[a]) * inv_width_[a];
      if (periodic_[a] && (v < 0.0 || v >= dims_[a])) v -= dims_[a] * std::floor(v / dims_[a]);
      u[a] = v;
      axis_span(a, v, reach * inv_width_[a], lo[a], hi[a], all[a]);
    }
    const double reach2 = reach * reach;
    // The gaps along y, once for every row of z (at most kRows of them; more with cells far
    // smaller than the radius, worked out per row then).
    constexpr int kRows = 16;
    double gy_row[kRows];
    const bool y_once = hi[1] - lo[1] < kRows;
    if (y_once)
      for (int j = lo[1]; j <= hi[1]; ++j) gy_row[j - lo[1]] = gap(1, u[1], j, all[1]);
    for (int k = lo[2]; k <= hi[2]; ++k) {
      const double gz = gap(2, u[2], k, all[2]);
      if (gz * gz > reach2) continue;
      const int kk = k < 0 ? k + dims_[2] : (k >= dims_[2] ? k - dims_[2] : k);
      for (int j = lo[1]; j <= hi[1]; ++j) {
        const double gy = y_once ? gy_row[j - lo[1]] : gap(1, u[1], j, all[1]);
        const double rest = reach2 - gy * gy - gz * gz;
        if (rest < 0.0) continue;
        const int jj = j < 0 ? j + dims_[1] : (j >= dims_[1] ? j - dims_[1] : j);
        int i0, i1;
        bool whole;
        axis_span(0, u[0], std::sqrt(rest) * inv_width_[0], i0, i1, whole);
        const int row = index(0, jj, kk);
        if (i0 < 0) {  // periodic x, wrapping below 0
          f(row + i0 + dims_[0], row + dims_[0]);
          i0 = 0;
        } else if (i1 >= dims_[0]) {  // periodic x, wrapping past the last cell
          f(row, row + i1 - dims_[0] + 1);
          i1 = dims_[0] - 1;
        }
        f(row + i0, row + i1 + 1);
      }
    }
  }

 private:
  // The cells along axis a that [v - r, v + r] (cell units) touches: clamped to the grid on a
  // non-periodic axis; on a periodic one unwrapped (lo may be < 0, hi >= dims), or every cell
  // once (all) when the span covers the period.
  void axis_span(int a, double v, double r, int& lo, int& hi, bool& all) const {
    const double l = std::floor(v - r), h = std::floor(v + r);
    const int last = dims_[a] - 1;
    all = false;
    if (!periodic_[a]) {  // clamped in floating point (far-away or NaN points: border cells)
      lo = !(l > 0.0) ? 0 : (l >= last ? last : static_cast<int>(l));
      hi = !(h > 0.0) ? 0 : (h >= last ? last : static_cast<int>(h));
    } else if (!(h - l + 1.0 < dims_[a])) {
      lo = 0, hi = dims_[a] - 1, all = true;
    } else {
      lo = static_cast<int>(l), hi = static_cast<int>(h);
    }
  }
  // Distance (m) along axis a from cell coordinate v to cell c (unwrapped), 0 inside it.
  double gap(int a, double v, int c, bool all) const {
    if (all) return 0.0;
    double g = 0.0;
    if (v < c && (periodic_[a] || c > 0))
      g = c - v;
    else if (v > c + 1 && (periodic_[a] || c < dims_[a] - 1))
      g = v - (c + 1);
    return g * width_[a];
  }

  Vec3 origin_ = Vec3::Zero();
  double cell_ = 1.0;
  Vec3 inv_width_ = Vec3::Ones();  // 1 / cell width per axis
  Vec3 width_ = Vec3::Ones();      // the cell width per axis
  std::array<bool, 3> periodic_{false, false, false};
  Vec3 period_ = Vec3::Zero(), inv_period_ = Vec3::Zero();
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<int> start_;   // size cells + 1
  std::vector<int> sorted_;  // point indices in cell order
  std::vector<int> cell_of_point_;
  std::vector<int> fill_;  // scratch of build(), kept to avoid allocation per step
};

}  // namespace wetsep
