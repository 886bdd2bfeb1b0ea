// A run's probes (probes.csv) against measured series: SPHERIC benchmark 2 (Kleefsman et al.
// 2005, ../shared/reference/spheric2_kleefsman_2005.csv) and any table of the same shape. Used by
// `wetsep spheric2` and the validation test.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace wetsep::analysis {

struct ProbeComparison {
  std::string probe;                                 // probes.csv's column
  bool height = true;                                // a height (m) or a pressure (Pa)
  int points = 0;                                    // measured rows compared
  double measured_peak = 0.0, peak = 0.0;            // the largest value, measured and run
  double measured_peak_time = 0.0, peak_time = 0.0;  // when
  // The largest mean over kPeakWindow (centred), measured and run: a pressure peak without the
  // run's acoustic spikes of a step or two.
  double measured_window_peak = 0.0, window_peak = 0.0;
  // Mean of |run - measured| over the measured rows (the run interpolated linearly in time), as a
  // share of the measured peak.
  double mean_deviation = 0.0;
  // Heights that start dry: the first time the water is above kArrival, measured and run (-1:
  // never).
  double measured_arrival = -1.0, arrival = -1.0;
};

inline constexpr double kArrival = 0.02;     // m: a height probe is reached when above this
inline constexpr double kPeakWindow = 0.01;  // s

// Each (run column, measured column) pair of `columns` over the measured rows with time <= t_end
// and within the run's rows. wetsep::Error naming the file and column when one is missing.
std::vector<ProbeComparison> compare_probes(
    const std::string& probes_csv, const std::string& measured_csv,
    const std::vector<std::pair<std::string, std::string>>& columns, double t_end);

// The columns of SPHERIC benchmark 2: H1-H4 (by x: 0.496, 0.992, 1.488, 2.638 m) and P1-P8.
std::vector<std::pair<std::string, std::string>> spheric2_columns();

}  // namespace wetsep::analysis
