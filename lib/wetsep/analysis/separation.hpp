// Float-sink separation measured the way separation engineers do: where each particle class is
// (mean height and spread, top and bottom half of the water, floating at the surface), the float
// and sink products split at a separating height, their purity and recovery, the time at which
// the separation criterion is first met, and the partition (Tromp) curve of a feed with several
// densities: the fraction of each density reporting to the sink product, the cut density rho50
// and the ecart probable Ep = (rho75 - rho25) / 2.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/core/up.hpp"

namespace wetsep::analysis {

// Which product a class belongs in: lighter than the fluid floats, heavier sinks.
enum class Product { float_product, sink_product, neither };

struct SeparationSetup {
  std::vector<std::string> class_names;
  std::vector<double> class_density;  // kg/m^3
  std::vector<Product> product;       // per class
  UpAxis up;                          // heights are coordinates along it (core/up.hpp)
  double floor = 0.0;                 // height of the container floor under the water
  double initial_level = 0.0;         // height of the free surface at the start
  double height = 0.0;                // separating height: above = float product
  double criterion = 0.95;            // fraction of each class on its side for "separated"
  double surface_band = 0.0;          // a particle floats when its centre is this close below
                                      // the free surface (or above it): two diameters, as
                                      // floaters pile up in more than one layer
};
// Classes lighter than `fluid_density` float, heavier ones sink, equal ones belong to neither.
// Without `height`, the middle of the initial water depth. Heights (floor, level, height) are
// along `up`.
SeparationSetup make_separation_setup(const std::vector<std::string>& names,
                                      const std::vector<double>& densities, double fluid_density,
                                      double floor, double initial_level,
                                      std::optional<double> height, double max_diameter,
                                      double criterion = 0.95, const UpAxis& up = {});

// A run across ranks: each rank passes the particles it owns, and the counts, sums and extremes
// are taken over the ranks (element by element, the result at every rank; the sums of heights
// in ExactSum words, core/exact_sum.hpp, so the result is the same bits on any number of ranks).
// Every rank calls the function (collective). Null: one process.
struct OverRanks {
  std::function<void(long long*, int)> sum;
  std::function<void(double*, int)> max;
};

// The free surface: the top of the highest horizontal layer (thickness dx) that holds at least
// half the fluid particles of a full layer (the fullest layer below `full_below`, the lower half
// of the initial water), so splashed drops and the water pushed up between floating particles
// do not count. `fluid_z`: the fluid particles' heights (fluid_heights()).
double free_surface_level(const std::vector<double>& fluid_z, double floor, double dx,
                          double full_below, const OverRanks* ranks = nullptr);
// The heights of points along `up` (exactly their z with up = +z).
std::vector<double> heights(const std::vector<Vec3>& x, const UpAxis& up);

struct ClassSeparation {
  long long count = 0;
  double mean_z = 0.0, std_z = 0.0;  // of the height along up
  long long top = 0, bottom = 0;     // centre above / below the middle of the water (now)
  long long floating = 0;  // centre within `surface_band` below the free surface, or above
  long long above = 0;     // centre above the separating height: in the float product
};
struct SeparationState {
  double level = 0.0;  // free surface used for top/bottom/floating
  std::vector<ClassSeparation> cls;
  double float_purity = 0.0, float_recovery = 0.0;  // NaN when undefined (empty product/class)
  double sink_purity = 0.0, sink_recovery = 0.0;
  bool separated = false;  // >= criterion of every float class above, of every sink class below
};
// `cls` holds each particle's class index; `level` is the free surface now. Heights are along
// s.up.
SeparationState evaluate_separation(const SeparationSetup& s, const std::vector<Vec3>& x,
                                    const std::vector<int>& cls, double level,
                                    const OverRanks* ranks = nullptr);

// The first row of a stats.csv whose `separated` column is 1 (nullopt: never); wetsep::Error if
// the file cannot be read or has no such column.
std::optional<double> separation_time(const std::string& stats_csv);

struct PartitionPoint {
  std::string name;
  double density = 0.0;
  long long total = 0, sink = 0;
  double sink_fraction = 0.0;
};
struct PartitionCurve {
  std::vector<PartitionPoint> points;  // sorted by density
  // Densities at which the linearly interpolated curve first reaches 0.25, 0.5, 0.75 (from the
  // light end); nullopt where it does not reach them.
  std::optional<double> rho25, rho50, rho75, ep;
};
PartitionCurve partition_curve(const SeparationSetup& s, const SeparationState& state);
// partition.csv: one row per class, `class,density,count,sink,sink_fraction`, sorted by density
// (rho50 and Ep go in run.json). Written atomically.
void write_partition_csv(const std::string& path, const PartitionCurve& c);

}  // namespace wetsep::analysis
