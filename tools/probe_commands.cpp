// `wetsep spheric2 DIR`: a run's probes.csv against the SPHERIC benchmark 2 measurements.
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "wetsep/analysis/probe_compare.hpp"

namespace wetsep::cli {

int spheric2(const std::string& dir, const std::string& reference, double end_time) {
  const std::string measured = reference_path(reference, "spheric2_kleefsman_2005.csv");
  const auto rows = analysis::compare_probes(dir + "/probes.csv", measured,
                                             analysis::spheric2_columns(), end_time);
  std::printf("%s/probes.csv against %s\n", dir.c_str(), measured.c_str());
  std::printf("%-6s %7s %15s %21s %21s %21s %19s\n", "probe", "points", "mean deviation",
              "peak (run/measured)", "peak time (s)", "10 ms peak", "arrival (s)");
  for (const auto& r : rows) {
    const char* unit = r.height ? "m" : "Pa";
    char peak[64], wpeak[64], arrival[64] = "-";
    std::snprintf(peak, sizeof peak, r.height ? "%.3f/%.3f %s" : "%.0f/%.0f %s", r.peak,
                  r.measured_peak, unit);
    std::snprintf(wpeak, sizeof wpeak, r.height ? "%.3f/%.3f %s" : "%.0f/%.0f %s", r.window_peak,
                  r.measured_window_peak, unit);
    if (r.measured_arrival >= 0.0)
      std::snprintf(arrival, sizeof arrival, "%.3f/%.3f (%+.3f)", r.arrival, r.measured_arrival,
                    r.arrival - r.measured_arrival);
    std::printf("%-6s %7d %14.1f%% %21s %10.3f/%-10.3f %21s %19s\n", r.probe.c_str(), r.points,
                100.0 * r.mean_deviation, peak, r.peak_time, r.measured_peak_time, wpeak, arrival);
  }
  std::printf(
      "mean deviation: mean |run - measured| over the measured rows, as a share of the "
      "measured peak; 10 ms peak: the largest mean over %.0f ms; arrival: first time above "
      "%.2f m\n",
      1000.0 * analysis::kPeakWindow, analysis::kArrival);
  return 0;
}

}  // namespace wetsep::cli
