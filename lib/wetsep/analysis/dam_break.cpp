#include "wetsep/analysis/dam_break.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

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
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot open the Martin & Moyce data");
  std::string line;
  std::vector<std::string> header;
  std::vector<ExperimentPoint> out;
  auto split = [](const std::string& s) {
    std::vector<std::string> c;
    std::stringstream ss(s);
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    return c;
  };
  auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw Error(path + ": no column '" + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = split(line);
      continue;
    }
    const auto c = split(line);
    if (c.size() < header.size()) continue;
    if (c[col("n_squared")] != std::to_string(n_squared) || c[col("quantity")] != "front_Z" ||
        c[col("source")] != source)
      continue;
    out.push_back({std::stod(c[col("time_value")]), std::stod(c[col("value")])});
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
