// One uniform cell grid (cell-linked list built by counting sort), used by every pair loop:
// solid-solid now, fluid-fluid and fluid-solid later. Cells are at least the interaction radius,
// so all partners of a point lie in its own and the 26 surrounding cells.
#pragma once

#include <array>
#include <vector>

#include "wetsep/core/types.hpp"

namespace wetsep {

class CellGrid {
 public:
  // Lay out cells of size >= `cell_size` over `domain` (points outside are clamped to the border
  // cells, so no point is ever lost by the search).
  void setup(const Box& domain, double cell_size);

  // Counting sort of the points into cells. After build(), cell_begin(c) .. cell_end(c) index
  // sorted(), which holds point indices in cell order (ascending index within a cell).
  void build(const std::vector<Vec3>& points);

  int cell_of(const Vec3& p) const;
  std::array<int, 3> coords_of(const Vec3& p) const;
  int index(int i, int j, int k) const { return (k * dims_[1] + j) * dims_[0] + i; }
  const std::array<int, 3>& dims() const { return dims_; }
  int cell_begin(int c) const { return start_[c]; }
  int cell_end(int c) const { return start_[c + 1]; }
  const std::vector<int>& sorted() const { return sorted_; }
  double cell_size() const { return cell_; }

  // Call f(j) for every point j in the 27 cells around point position p.
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    const auto c = coords_of(p);
    for (int k = std::max(c[2] - 1, 0); k <= std::min(c[2] + 1, dims_[2] - 1); ++k)
      for (int j = std::max(c[1] - 1, 0); j <= std::min(c[1] + 1, dims_[1] - 1); ++j)
        for (int i = std::max(c[0] - 1, 0); i <= std::min(c[0] + 1, dims_[0] - 1); ++i) {
          const int cell = index(i, j, k);
          for (int s = start_[cell]; s < start_[cell + 1]; ++s) f(sorted_[s]);
        }
  }

 private:
  Vec3 origin_ = Vec3::Zero();
  double cell_ = 1.0, inv_cell_ = 1.0;
  std::array<int, 3> dims_{1, 1, 1};
  std::vector<int> start_;   // size cells + 1
  std::vector<int> sorted_;  // point indices in cell order
  std::vector<int> cell_of_point_;
  std::vector<int> fill_;  // scratch of build(), kept to avoid allocation per step
};

}  // namespace wetsep
