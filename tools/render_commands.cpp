// `wetsep render`, `wetsep plot ...`, `wetsep image-stats`: parse the arguments, check the input
// before an X server is started, and report what was written.
#include "render_commands.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "wetsep/core/error.hpp"
#include "wetsep/render/display.hpp"
#include "wetsep/render/render.hpp"

namespace wetsep::cli {
namespace {

// "WIDTHxHEIGHT" -> pixels (16 to 8192 a side); wetsep::InputError otherwise.
std::pair<int, int> parse_size(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &rest) != 3 || (x != 'x' && x != 'X') ||
      w < 16 || h < 16 || w > 8192 || h > 8192) {
    throw InputError(text, 0, 0, "--size", "expected WIDTHxHEIGHT in pixels, e.g. 1280x720");
  }
  return {w, h};
}

// Input files are checked before an X server is started for nothing.
void require_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, 0, 0, "", "no such file");
}

render::DisplayGuard open_display(int width, int height, const Common& common) {
  render::DisplayGuard display = render::ensure_display(width, height);
  if (display.started_xvfb() && !common.quiet) {
    std::printf("display: started Xvfb on %s (%.2f s)\n", display.name().c_str(),
                display.startup_seconds());
  }
  return display;
}

}  // namespace

int render(const RenderArgs& args, const Common& common) {
  render::SnapshotOptions options;
  std::tie(options.width, options.height) = parse_size(args.size);
  options.times = args.times;
  options.views.clear();
  for (const auto& v : args.views) options.views.push_back(render::view_from_string(v));
  options.output_dir = args.output;
  options.fluid = !args.no_fluid;
  options.walls = !args.no_walls;
  options.up = args.up;
  render::find_collection(args.run);  // a missing run fails before an X server starts

  const render::DisplayGuard display = open_display(options.width, options.height, common);
  render::render_snapshots(args.run, options, [&](const render::Snapshot& s) {
    std::printf("%s  (t = %s s, %s view, %d solids, %d fluid points, %.2f s)\n", s.file.c_str(),
                render::time_label(s.time).c_str(), render::view_name(s.view).c_str(), s.solids,
                s.fluid_points, s.seconds);
    std::fflush(stdout);
  });
  return 0;
}

int plot_heights(const PlotHeightsArgs& args, const Common& common) {
  if (!args.labels.empty() && args.labels.size() != args.runs.size()) {
    throw InputError("", 0, 0, "--label",
                     std::to_string(args.labels.size()) + " labels for " +
                         std::to_string(args.runs.size()) + " runs; give one per run or none");
  }
  render::PlotOptions options;
  std::tie(options.width, options.height) = parse_size(args.size);
  options.title = args.title;
  std::vector<render::HeightSeries> runs;
  for (std::size_t i = 0; i < args.runs.size(); ++i) {
    runs.push_back({args.runs[i], args.labels.empty() ? std::string() : args.labels[i]});
  }
  for (const auto& r : args.runs) {
    std::error_code ec;
    if (!std::filesystem::is_directory(r, ec)) {
      throw InputError(r, 0, 0, "", "no such run directory");
    }
    require_file((std::filesystem::path(r) / "stats.csv").string());
  }
  const render::DisplayGuard display = open_display(options.width, options.height, common);
  const int curves = render::plot_class_heights(runs, args.output, options);
  std::printf("%s  (%d curves)\n", args.output.c_str(), curves);
  return 0;
}

int plot_products(const PlotProductsArgs& args, const Common& common) {
  render::PlotOptions options;
  std::tie(options.width, options.height) = parse_size(args.size);
  options.title = args.title;
  std::error_code ec;
  if (!std::filesystem::is_directory(args.run, ec))
    throw InputError(args.run, 0, 0, "", "no such run directory");
  require_file((std::filesystem::path(args.run) / "stats.csv").string());
  const render::DisplayGuard display = open_display(options.width, options.height, common);
  const int n = render::plot_products(args.run, args.output, false, options);
  std::printf("%s  (%d curves)\n", args.output.c_str(), n);
  if (!args.quality.empty()) {
    const int q = render::plot_products(args.run, args.quality, true, options);
    std::printf("%s  (%d curves)\n", args.quality.c_str(), q);
  }
  return 0;
}

namespace {
// A number after `"key": ` in a run.json (NaN when absent or null).
double json_number(const std::string& text, const std::string& key) {
  const std::string k = "\"" + key + "\": ";
  const auto p = text.find(k);
  if (p == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(text.c_str() + p + k.size(), &end);
  return end == text.c_str() + p + k.size() ? std::numeric_limits<double>::quiet_NaN() : v;
}
}  // namespace

int plot_partition(const PlotPartitionArgs& args, const Common& common) {
  // A run's partition.csv: rho50 and Ep from the run.json beside it, unless given.
  PlotPartitionArgs a = args;
  const std::filesystem::path json = std::filesystem::path(args.csv).parent_path() / "run.json";
  if ((std::isnan(a.rho50) || std::isnan(a.ep)) && std::filesystem::exists(json)) {
    std::ifstream f(json);
    std::ostringstream text;
    text << f.rdbuf();
    if (std::isnan(a.rho50)) a.rho50 = json_number(text.str(), "cut_density");
    if (std::isnan(a.ep)) a.ep = json_number(text.str(), "ecart_probable");
  }
  return plot_partition_resolved(a, common);
}

int plot_partition_resolved(const PlotPartitionArgs& args, const Common& common) {
  render::PlotOptions options;
  std::tie(options.width, options.height) = parse_size(args.size);
  options.title = args.title;
  require_file(args.csv);
  const render::DisplayGuard display = open_display(options.width, options.height, common);
  const std::string stats = (std::filesystem::path(args.csv).parent_path() / "stats.csv").string();
  if (!args.history.empty()) require_file(stats);
  const int points =
      render::plot_partition_curve(args.csv, args.output, args.rho50, args.ep, options);
  std::printf("%s  (%d points)\n", args.output.c_str(), points);
  if (!args.history.empty()) {
    render::PlotOptions h = options;
    h.title.clear();
    const int rows = render::plot_cut_history(stats, args.history, h);
    std::printf("%s  (%d rows)\n", args.history.c_str(), rows);
  }
  return 0;
}

int image_stats(const std::string& png) {
  const render::ImageStatistics s = render::image_statistics(png);
  std::printf("width=%d height=%d mean=%.3f std=%.3f colours=%lld blank=%d\n", s.width, s.height,
              s.mean_luminance, s.std_luminance, s.colours, s.blank() ? 1 : 0);
  return s.blank() ? 1 : 0;
}

}  // namespace wetsep::cli
