// Pictures from the command line: `wetsep render`, `wetsep plot heights|partition` and
// `wetsep image-stats` (lib/wetsep/render does the drawing).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "commands.hpp"

namespace wetsep::cli {

struct RenderArgs {
  std::string run;            // output directory of a run (or its .pvd)
  std::vector<double> times;  // empty: first and last frame
  std::vector<std::string> views{"front"};
  std::string output;  // default: <run>/pictures
  std::string size = "1280x720";
  bool no_fluid = false, no_walls = false;
  std::string up;  // empty: the run's (run.json), else +z
};
struct PlotHeightsArgs {
  std::vector<std::string> runs;    // directories holding stats.csv
  std::vector<std::string> labels;  // one per run (default: the directory names)
  std::string output;               // PNG
  std::string size = "1000x700";
  std::string title;
};
struct PlotPartitionArgs {
  std::string csv;     // columns density, sink_fraction
  std::string output;  // PNG
  double rho50 = std::numeric_limits<double>::quiet_NaN();
  double ep = std::numeric_limits<double>::quiet_NaN();
  std::string size = "1000x700";
  std::string title;
  std::string history;  // PNG of rho50 and Ep over the run (the stats.csv beside the CSV)
};

int render(const RenderArgs& args, const Common& common);
int plot_heights(const PlotHeightsArgs& args, const Common& common);
// Without --rho50 / --ep, the values of the run.json beside the CSV (a run's partition.csv).
int plot_partition(const PlotPartitionArgs& args, const Common& common);
struct PlotProductsArgs {
  std::string run;      // holds stats.csv with product columns
  std::string output;   // PNG of the masses
  std::string quality;  // PNG of purity and recovery (optional)
  std::string size = "1000x700";
  std::string title;
};
int plot_products(const PlotProductsArgs& args, const Common& common);
// Prints `width=W height=H mean=M std=S colours=C blank=0|1`; returns 1 if the picture is blank.
int image_stats(const std::string& png);

int plot_partition_resolved(const PlotPartitionArgs& args, const Common& common);

}  // namespace wetsep::cli
