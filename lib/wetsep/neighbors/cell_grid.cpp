#include "wetsep/neighbors/cell_grid.hpp"

#include <algorithm>
#include <cmath>

#include "wetsep/core/error.hpp"

namespace wetsep {

void CellGrid::setup(const Box& domain, double cell_size, std::array<bool, 3> periodic,
                     double radius) {
  if (!(cell_size > 0.0)) throw Error("cell grid: cell size must be positive");
  if (!(radius > 0.0)) radius = cell_size;
  periodic_ = periodic;
  const Vec3 extent = domain.size();
  origin_ = domain.min;
  // Cells no smaller than cell_size; when the domain is huge compared with the particles, larger
  // cells keep the grid's memory bounded (a search stays correct, only slower).
  constexpr double kMaxCells = 1 << 21;
  double size = cell_size;
  for (;;) {
    double cells = 1.0;
    for (int d = 0; d < 3; ++d) cells *= std::max(1.0, std::floor(std::max(extent[d], 0.0) / size));
    if (cells <= kMaxCells) break;
    size *= std::cbrt(cells / kMaxCells) * 1.01;
  }
  for (int d = 0; d < 3; ++d)
    dims_[d] = std::max(1, static_cast<int>(std::floor(std::max(extent[d], 0.0) / size)));
  const double cells = double(dims_[0]) * dims_[1] * dims_[2];
  // Cubic cells at least cell_size wide, stretched so the grid covers the domain (it may reach
  // past domain.max in the other directions).
  double cubic = size;
  for (int d = 0; d < 3; ++d)
    if (!periodic_[d]) cubic = std::max(cubic, extent[d] / dims_[d]);
  cell_ = 1e300;
  for (int d = 0; d < 3; ++d) {
    double width = cubic;
    period_[d] = inv_period_[d] = 0.0;
    if (periodic_[d]) {
      // The period is tiled exactly; at least two interaction radii, so that a pair is within
      // reach through one image only.
      if (extent[d] < 2.0 * radius * (1.0 - 1e-9))
        throw Error("the periodic extent " + std::to_string(extent[d]) + " m along " +
                    std::string(1, "xyz"[d]) + " must be at least twice the interaction radius (" +
                    std::to_string(2 * radius) + " m)");
      width = extent[d] / dims_[d];
      period_[d] = extent[d];
      inv_period_[d] = 1.0 / extent[d];
    }
    inv_width_[d] = 1.0 / width;
    width_[d] = width;
    cell_ = std::min(cell_, width);
  }
  start_.assign(static_cast<std::size_t>(cells) + 1, 0);
}

std::array<int, 3> CellGrid::coords_of(const Vec3& p) const {
  std::array<int, 3> c;
  for (int d = 0; d < 3; ++d) {
    double f = (p[d] - origin_[d]) * inv_width_[d];
    if (periodic_[d] && (f < 0.0 || f >= dims_[d])) f -= dims_[d] * std::floor(f / dims_[d]);
    // Clamp in floating point before the cast (far-away or NaN points land in border cells).
    c[d] = !(f > 0.0) ? 0 : (f >= dims_[d] - 1 ? dims_[d] - 1 : static_cast<int>(f));
  }
  return c;
}

int CellGrid::cell_of(const Vec3& p) const {
  const auto c = coords_of(p);
  return index(c[0], c[1], c[2]);
}

void CellGrid::build(const std::vector<Vec3>& points) {
  const int n = static_cast<int>(points.size());
  const int ncell = static_cast<int>(start_.size()) - 1;
  cell_of_point_.resize(n);
  std::fill(start_.begin(), start_.end(), 0);
  for (int i = 0; i < n; ++i) {
    const int c = cell_of(points[i]);
    cell_of_point_[i] = c;
    ++start_[c + 1];
  }
  for (int c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  sorted_.resize(n);
  // Stable placement: ascending point index inside each cell.
  fill_.assign(start_.begin(), start_.end() - 1);
  for (int i = 0; i < n; ++i) sorted_[fill_[cell_of_point_[i]]++] = i;
}

void CellGrid::occupied_within(int reach, std::vector<unsigned char>& out,
                               std::vector<unsigned char>& scratch) const {
  const int ncell = static_cast<int>(start_.size()) - 1;
  out.resize(ncell);
  scratch.resize(ncell);
  for (int c = 0; c < ncell; ++c) out[c] = start_[c + 1] > start_[c];
  // One pass per axis: a cell is marked if a cell within `reach` along that axis is. Along each
  // line of cells a window of 2 reach + 1 cells slides, counting the marked ones in it: a pass
  // costs a few operations per cell, whatever the reach.
  for (int a = 0; a < 3; ++a) {
    std::swap(out, scratch);
    const int n = dims_[a];
    const int stride = a == 0 ? 1 : (a == 1 ? dims_[0] : dims_[0] * dims_[1]);
    const int blocks = ncell / (n * stride);
    const bool periodic = periodic_[a];
    const bool all = periodic && 2 * reach + 1 >= n;
    for (int hi = 0; hi < blocks; ++hi)
      for (int lo = 0; lo < stride; ++lo) {
        const unsigned char* in = scratch.data() + static_cast<std::size_t>(hi) * n * stride + lo;
        unsigned char* to = out.data() + static_cast<std::size_t>(hi) * n * stride + lo;
        const auto at = [&](int k) {
          return static_cast<int>(in[static_cast<std::size_t>(k) * stride]);
        };
        if (all) {
          int any = 0;
          for (int k = 0; k < n && !any; ++k) any = at(k);
          for (int k = 0; k < n; ++k) to[static_cast<std::size_t>(k) * stride] = any ? 1 : 0;
          continue;
        }
        // The window [i - reach, i + reach]: wrapped on a periodic axis, cut at the ends of an
        // open one.
        const auto wrap = [&](int k) { return k < 0 ? k + n : (k >= n ? k - n : k); };
        int count = 0;
        for (int d = -reach; d <= reach; ++d) {
          const int k = d;
          if (periodic)
            count += at(wrap(k));
          else if (k >= 0 && k < n)
            count += at(k);
        }
        for (int i = 0; i < n; ++i) {
          to[static_cast<std::size_t>(i) * stride] = count > 0 ? 1 : 0;
          const int leave = i - reach, enter = i + reach + 1;
          if (periodic) {
            count += at(wrap(enter)) - at(wrap(leave));
          } else {
            if (leave >= 0) count -= at(leave);
            if (enter < n) count += at(enter);
          }
        }
      }
  }
}

}  // namespace wetsep
