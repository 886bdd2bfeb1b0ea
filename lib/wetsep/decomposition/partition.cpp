#include "wetsep/decomposition/partition.hpp"

#include <algorithm>
#include <cmath>

namespace wetsep::decomp {

void even_split(std::vector<int>& split, int parts, int n) {
  split.resize(parts + 1);
  for (int t = 0; t <= parts; ++t)
    split[t] = static_cast<int>(static_cast<long long>(n) * t / parts);
}

void rebalance(std::vector<int>& split, std::vector<double>& busy) {
  // Each part's speed on its range (particles per busy second) over the last interval; the
  // ranges move half way towards the sizes at which all would be equally busy.
  const int nt = static_cast<int>(busy.size()), n = split[nt];
  std::vector<double> speed(nt);
  double total = 0.0;
  for (int t = 0; t < nt; ++t) {
    speed[t] = (split[t + 1] - split[t]) / std::max(busy[t], 1e-9);
    total += speed[t];
    busy[t] = 0.0;
  }
  if (!(total > 0.0)) return;
  const double floor_size = 0.1 * n / nt;
  std::vector<double> size(nt);
  double sum = 0.0;
  for (int t = 0; t < nt; ++t) {
    const double now_size = split[t + 1] - split[t], target = n * speed[t] / total;
    size[t] = std::max(floor_size, now_size + 0.5 * (target - now_size));
    sum += size[t];
  }
  double acc = 0.0;
  for (int t = 0; t < nt; ++t) {
    split[t] = static_cast<int>(std::lround(n * acc / sum));
    acc += size[t];
  }
  split[nt] = n;
}

int owner_of(const std::vector<int>& split, int g) {
  // The last range that starts at or before g (empty ranges skipped: the one g lies in).
  return static_cast<int>(std::upper_bound(split.begin() + 1, split.end() - 1, g) -
                          (split.begin() + 1));
}

}  // namespace wetsep::decomp
