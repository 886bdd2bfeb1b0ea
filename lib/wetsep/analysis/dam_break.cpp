#include "wetsep/analysis/dam_break.hpp"

#include <algorithm>
#include <cmath>

#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/core/error.hpp"

namespace wetsep::analysis {

double FrontCurve::at(double t) const {
  if (T.empty()) return 0.0;
  if (t <= T.front()) return Z.front();
  const auto it = std::lower_bound(T.begin(), T.end(), t);
  if (it == T.end()) return Z.back();
  const std::size_t i = static_cast<std::size_t>(it - T.begin());
  if (T[i] == T[i - 1]) return Z[i];
  return Z[i - 1] + (Z[i] - Z[i - 1]) * (t - T[i - 1]) / (T[i] - T[i - 1]);
}

double surge_front(const std::vector<Vec3>& x, double dx) {
  double m = -1e300;
  for (const Vec3& p : x) m = std::max(m, p.x());
  return m + 0.5 * dx;
}

std::vector<ExperimentPoint> read_martin_moyce(const std::string& path, int n_squared,
                                               const std::string& source) {
  const ReferenceTable t = read_reference_table(path);
  std::vector<ExperimentPoint> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    if (t.text(r, "n_squared") != std::to_string(n_squared) || t.text(r, "quantity") != "front_Z" ||
        t.text(r, "source") != source)
      continue;
    out.push_back({t.number(r, "time_value"), t.number(r, "value")});
  }
  if (out.empty())
    throw Error(path + ": no front rows for n^2 = " + std::to_string(n_squared) + ", source " +
                source);
  return out;
}

FrontDeviation front_deviation(const FrontCurve& sim, const std::vector<ExperimentPoint>& exp,
                               double t_max, double shift) {
  FrontDeviation d;
  for (const auto& p : exp) {
    if (p.T > t_max) continue;
    const double e = std::abs(sim.at(p.T - shift) - p.Z) / p.Z;
    d.mean += e;
    d.max = std::max(d.max, e);
    ++d.points;
  }
  if (d.points > 0) d.mean /= d.points;
  return d;
}

}  // namespace wetsep::analysis
