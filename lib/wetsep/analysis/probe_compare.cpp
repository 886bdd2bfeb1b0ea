#include "wetsep/analysis/probe_compare.hpp"

#include <algorithm>
#include <cmath>

#include "wetsep/analysis/reference_table.hpp"
#include "wetsep/core/error.hpp"

namespace wetsep::analysis {

namespace {
// The largest mean of v over [t - w/2, t + w/2] at the rows' times within [t0, t1].
double window_peak(const std::vector<double>& t, const std::vector<double>& v, double t0, double t1,
                   double w) {
  double best = -1e300;
  std::size_t lo = 0, hi = 0;
  double sum = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] < t0 || t[i] > t1) continue;
    while (hi < t.size() && t[hi] <= t[i] + 0.5 * w) sum += v[hi++];
    while (lo < hi && t[lo] < t[i] - 0.5 * w) sum -= v[lo++];
    if (hi > lo) best = std::max(best, sum / static_cast<double>(hi - lo));
  }
  return best;
}
}  // namespace

std::vector<std::pair<std::string, std::string>> spheric2_columns() {
  return {{"H1_m", "h_x0496_m"}, {"H2_m", "h_x0992_m"}, {"H3_m", "h_x1488_m"},
          {"H4_m", "h_x2638_m"}, {"P1_Pa", "P1_Pa"},    {"P2_Pa", "P2_Pa"},
          {"P3_Pa", "P3_Pa"},    {"P4_Pa", "P4_Pa"},    {"P5_Pa", "P5_Pa"},
          {"P6_Pa", "P6_Pa"},    {"P7_Pa", "P7_Pa"},    {"P8_Pa", "P8_Pa"}};
}

std::vector<ProbeComparison> compare_probes(
    const std::string& probes_csv, const std::string& measured_csv,
    const std::vector<std::pair<std::string, std::string>>& columns, double t_end) {
  const ReferenceTable run = read_reference_table(probes_csv);
  const ReferenceTable exp = read_reference_table(measured_csv);
  if (run.rows.size() < 2) throw Error(probes_csv + ": fewer than two rows");
  std::vector<double> t(run.rows.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = run.number(i, "time");
  const double t_last = std::min(t_end, t.back());
  std::vector<double> te(exp.rows.size());
  for (std::size_t i = 0; i < te.size(); ++i) te[i] = exp.number(i, "time_s");
  std::vector<ProbeComparison> out;
  for (const auto& [rc, ec] : columns) {
    ProbeComparison c;
    c.probe = rc;
    c.height = rc.size() > 2 && rc.substr(rc.size() - 2) == "_m";
    std::vector<double> v(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) v[i] = run.number(i, rc);
    const bool dry_start = c.height && v.front() < kArrival;
    for (std::size_t i = 0; i < t.size() && t[i] <= t_last; ++i) {
      if (i == 0 || v[i] > c.peak) c.peak = v[i], c.peak_time = t[i];
      if (dry_start && c.arrival < 0.0 && v[i] > kArrival) c.arrival = t[i];
    }
    double sum = 0.0;
    std::size_t k = 0;
    for (std::size_t i = 0; i < te.size(); ++i) {
      if (te[i] < t.front() || te[i] > t_last) continue;
      const double m = exp.number(i, ec);
      while (k + 2 < t.size() && t[k + 1] < te[i]) ++k;
      const double f = std::clamp((te[i] - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0);
      const double s = v[k] + f * (v[k + 1] - v[k]);
      sum += std::abs(s - m);
      if (c.points == 0 || m > c.measured_peak) c.measured_peak = m, c.measured_peak_time = te[i];
      if (dry_start && c.measured_arrival < 0.0 && m > kArrival) c.measured_arrival = te[i];
      ++c.points;
    }
    if (c.points == 0) throw Error(measured_csv + ": no rows within the run's times");
    std::vector<double> m(te.size());
    for (std::size_t i = 0; i < te.size(); ++i) m[i] = exp.number(i, ec);
    c.window_peak = window_peak(t, v, t.front(), t_last, kPeakWindow);
    c.measured_window_peak = window_peak(te, m, t.front(), t_last, kPeakWindow);
    c.mean_deviation = sum / c.points / std::max(std::abs(c.measured_peak), 1e-300);
    out.push_back(c);
  }
  return out;
}

}  // namespace wetsep::analysis
