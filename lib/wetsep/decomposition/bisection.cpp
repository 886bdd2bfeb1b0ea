#include "wetsep/decomposition/bisection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "wetsep/core/error.hpp"

namespace wetsep::decomp {

namespace {

// A box of whole cells: [lo[a], hi[a]) along each axis, in cell indices.
struct CellBox {
  std::array<int, 3> lo, hi;
};

struct Bisector {
  const Box& domain;
  double cell;
  std::array<int, 3> dims;
  const std::vector<std::array<int, 3>>& c;  // each particle's cell
  const std::vector<double>& w;
  std::array<bool, 3> cut_axes;
  Bisection& out;

  Box to_box(const CellBox& b) const {
    Box r;
    for (int a = 0; a < 3; ++a) {
      r.min[a] = b.lo[a] == 0 ? domain.min[a] : domain.min[a] + b.lo[a] * cell;
      r.max[a] = b.hi[a] == dims[a] ? domain.max[a] : domain.min[a] + b.hi[a] * cell;
    }
    return r;
  }

  void split(const CellBox& box, std::vector<int>& idx, int first, int parts) {
    if (parts == 1) {
      out.boxes[first] = to_box(box);
      double sum = 0.0;
      for (int i : idx) {
        sum += w[i];
        out.part[i] = first;
      }
      out.cost[first] = sum;
      return;
    }
    // The cut where the weight below it comes closest to the share of the ranks below, on the
    // axis where it comes closest; across the longest side (the smallest border) unless another
    // comes closer by more than 5 % of the box's weight.
    const int parts_lo = parts / 2;
    // The longest side of the particles' extent in the box first (a bed on the floor of a tall
    // box is cut upright, not through its layers); the box's where it holds no particle.
    std::array<int, 3> lo_c = box.hi, hi_c = box.lo;
    for (int i : idx)
      for (int a = 0; a < 3; ++a) {
        lo_c[a] = std::min(lo_c[a], c[i][a]);
        hi_c[a] = std::max(hi_c[a], c[i][a] + 1);
      }
    std::array<int, 3> extent;
    for (int a = 0; a < 3; ++a) extent[a] = idx.empty() ? box.hi[a] - box.lo[a] : hi_c[a] - lo_c[a];
    std::array<int, 3> order{0, 1, 2};  // longest side first
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return extent[a] > extent[b]; });
    double total = 0.0;
    for (int i : idx) total += w[i];
    int axis = order[0];
    for (int a : order)
      if (cut_axes[a]) {
        axis = a;
        break;
      }
    int cut = box.hi[axis];  // (a box of one cell, or no axis to cut: all below)
    double best = 1e300;
    for (int a : order) {
      const int n_cells = box.hi[a] - box.lo[a];
      if (n_cells < 2 || !cut_axes[a]) continue;
      std::vector<double> slab(n_cells, 0.0);
      for (int i : idx) slab[c[i][a] - box.lo[a]] += w[i];
      const double target = total * parts_lo / parts;
      double below = 0.0, miss_a = 1e300;
      int cut_a = box.lo[a] + (n_cells * parts_lo) / parts;  // (no weight: by the cells)
      if (total > 0.0)
        for (int k = 1; k < n_cells; ++k) {  // the cut after slab k - 1
          below += slab[k - 1];
          const double miss = std::abs(below - target);
          if (miss < miss_a) miss_a = miss, cut_a = box.lo[a] + k;
        }
      else
        miss_a = 0.0;
      cut_a = std::clamp(cut_a, box.lo[a] + 1, box.hi[a] - 1);
      if (miss_a < best - 0.05 * total) best = miss_a, axis = a, cut = cut_a;
    }
    CellBox lo = box, hi = box;
    lo.hi[axis] = cut;
    hi.lo[axis] = cut;
    std::vector<int> idx_lo, idx_hi;
    for (int i : idx) (c[i][axis] < cut ? idx_lo : idx_hi).push_back(i);
    idx.clear();
    idx.shrink_to_fit();
    split(lo, idx_lo, first, parts_lo);
    split(hi, idx_hi, first + parts_lo, parts - parts_lo);
  }
};

}  // namespace

double Bisection::imbalance() const {
  if (cost.empty()) return 1.0;
  const double total = std::accumulate(cost.begin(), cost.end(), 0.0);
  const double mean = total / static_cast<double>(cost.size());
  return mean > 0.0 ? *std::max_element(cost.begin(), cost.end()) / mean : 1.0;
}

Bisection bisect(const Box& domain, double cell, int parts, const std::vector<Vec3>& x,
                 const std::vector<double>& w, std::array<bool, 3> cut) {
  if (!(cell > 0.0)) throw Error("domain decomposition: the cell size must be positive");
  if (parts < 1) throw Error("domain decomposition: at least one part");
  if (w.size() != x.size()) throw Error("domain decomposition: one weight per particle");
  std::array<int, 3> dims;
  for (int a = 0; a < 3; ++a)
    dims[a] = std::max(1, static_cast<int>(std::floor((domain.max[a] - domain.min[a]) / cell)));
  // (the last cell along an axis takes the remainder of the domain)
  std::vector<std::array<int, 3>> c(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int a = 0; a < 3; ++a)
      c[i][a] = std::clamp(static_cast<int>(std::floor((x[i][a] - domain.min[a]) / cell)), 0,
                           dims[a] - 1);
  Bisection out;
  out.boxes.resize(parts);
  out.cost.assign(parts, 0.0);
  out.part.assign(x.size(), 0);
  std::vector<int> idx(x.size());
  std::iota(idx.begin(), idx.end(), 0);
  Bisector b{domain, cell, dims, c, w, cut, out};
  b.split(CellBox{{0, 0, 0}, dims}, idx, 0, parts);
  return out;
}

std::vector<long long> halo_counts(const Bisection& b, const Box& domain,
                                   const std::vector<Vec3>& x, double range) {
  std::vector<long long> n(b.boxes.size(), 0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Box& box = b.boxes[b.part[i]];
    bool near = false;
    for (int a = 0; a < 3 && !near; ++a) {
      // A face inside the domain is shared with another part.
      near = (box.min[a] > domain.min[a] && x[i][a] - box.min[a] < range) ||
             (box.max[a] < domain.max[a] && box.max[a] - x[i][a] < range);
    }
    n[b.part[i]] += near;
  }
  return n;
}

}  // namespace wetsep::decomp
