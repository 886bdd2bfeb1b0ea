#include "wetsep/decomposition/rebalance.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

namespace wetsep::decomp {

Bisection bisect_gathered(Transport& t, const Box& domain, double cell, const std::vector<Vec3>& x,
                          const std::vector<double>& w, std::array<bool, 3> cut) {
  std::map<std::array<int, 3>, double> cells;
  for (std::size_t i = 0; i < x.size(); ++i) {
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a)
      c[a] = static_cast<int>(
          std::floor((std::clamp(x[i][a], domain.min[a], domain.max[a]) - domain.min[a]) / cell));
    cells[c] += w[i];
  }
  Bytes mine;
  for (const auto& [c, weight] : cells) {
    mine.put(c);
    mine.put(weight);
  }
  std::vector<Vec3> centres;
  std::vector<double> weights;
  for (const std::string& part : t.gather(std::string(mine.data.begin(), mine.data.end()))) {
    BytesReader r(part.data(), part.size());
    while (!r.done()) {
      const auto c = r.get<std::array<int, 3>>();
      Vec3 centre;
      for (int a = 0; a < 3; ++a)
        centre[a] = std::min(domain.min[a] + (c[a] + 0.5) * cell, domain.max[a]);
      centres.push_back(centre);
      weights.push_back(r.get<double>());
    }
  }
  return bisect(domain, cell, t.size(), centres, weights, cut);
}

Load measure_load(Transport& t, double busy, double owned) {
  double load[4] = {busy, owned, busy, owned};
  t.sum(load, 2);
  t.max(load + 2, 2);
  const double parts = t.size();
  const double mean_time = load[0] / parts, mean_owned = load[1] / parts;
  Load l;
  l.time = mean_time > 0.0 ? load[2] / mean_time : 1.0;
  l.count = mean_owned > 0.0 ? load[3] / mean_owned : 1.0;
  return l;
}

}  // namespace wetsep::decomp
