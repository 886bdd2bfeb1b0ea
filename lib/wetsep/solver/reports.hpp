// Plain-text results of a run: stats.csv (one row per output time), removed.csv (one row per
// removal event and class), run.json (what ran, how, how long).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "wetsep/solver/simulation.hpp"

namespace wetsep {

struct ClassStats {
  long long count = 0;
  double mean_z = 0.0, min_z = 0.0, max_z = 0.0;  // heights along up (run.up)
  double kinetic_energy = 0.0;
  long long removed = 0;
};

// The sink (index 0) and float (1) products collected by removal zones: cumulative mass (kg),
// mass flow since the previous row (kg/s), purity and recovery by mass (NaN when undefined).
struct ProductStats {
  double fed_mass = 0.0;
  std::array<double, 2> mass{}, mass_flow{}, purity{}, recovery{};
};

// Create empty stats.csv and removed.csv headers are written with the first row.
void start_tables(const std::string& dir);
// `clamps` >= 0 adds the column fluid_fraction_clamps (coupled cases: clamp events so far);
// `sep` adds the float-sink columns (cases with fluid and solids; docs/output.md), `products` the
// columns of the products collected by removal zones.
void append_stats_row(const std::string& dir, double time, const std::vector<std::string>& classes,
                      const std::vector<ClassStats>& stats, bool header, long long clamps = -1,
                      const analysis::SeparationSetup* setup = nullptr,
                      const analysis::SeparationState* sep = nullptr,
                      const ProductStats* products = nullptr,
                      const analysis::PartitionCurve* partition = nullptr);
void append_removed_row(const std::string& dir, double time, const std::string& zone,
                        const std::string& cls, long long count, long long total_of_class);
struct FluidStats {
  std::size_t particles = 0;
  long long removed = 0;
  double kinetic_energy = 0.0, max_speed = 0.0, max_density_deviation = 0.0, time_step = 0.0;
};
// fluid.csv: one row per output time.
void append_fluid_row(const std::string& dir, double time, long long step, const FluidStats& s,
                      bool header);

// probes.csv: one row per probe interval, a column per probe (NAME_m for heights, NAME_Pa for
// pressures); the header with the first row.
void append_probe_row(const std::string& dir, double time, const std::vector<std::string>& columns,
                      const std::vector<double>& values, bool header);

// Keep the header and the rows with time <= t (restart); the file is rewritten atomically.
void truncate_table_after(const std::string& path, double t);

struct RunReport {
  std::string status, case_name, case_file, checksum, profile;
  std::string error;  // why the run stopped early (status "unstable"); empty otherwise
  MemoryReport memory;
  std::vector<std::pair<std::string, std::string>> models;
  double time_step = 0.0;
  std::string time_step_reason;
  std::string up = "+z";  // the axis heights are measured along (run.up)
  long long steps = 0;
  double end_time = 0.0;
  std::size_t particles = 0;
  bool has_fluid = false;
  std::size_t fluid_particles = 0, wall_particles = 0;
  // The wall particles within reach of the fluid at the end (summed over the ranks: each holds
  // those near its fluid), and how often they were chosen.
  std::size_t active_wall_particles = 0;
  long long wall_selections = 0;
  long long fluid_removed = 0;
  long long fluid_put_back = 0;  // particles put back on the water side of a wall
  bool has_coupling = false;
  std::string coupling_drag, coupling_terms;
  double averaging_length = 0.0, min_fluid_fraction = 0.0, lowest_fluid_fraction = 1.0;
  long long fluid_fraction_clamps = 0;
  double coupling_time = 0.0;
  // Float-sink measures (cases with fluid and solids).
  bool has_separation = false;
  double separation_height = 0.0, separation_criterion = 0.0;
  std::vector<std::string> float_classes, sink_classes;
  std::optional<double> separation_time;
  analysis::SeparationState separation_final;
  analysis::PartitionCurve partition;
  int threads = 1;
  // A run across ranks: per rank, the solids it owned and held as ghosts at the end, and what it
  // sent (messages, bytes; particles handed to another owner; hand-overs; ghost updates).
  struct Rank {
    std::string phase;  // "solids" or "fluid": each decomposed phase lists every rank
    long long owned = 0, ghosts = 0, messages = 0, bytes = 0, migrated = 0, handovers = 0,
              updates = 0;
    double seconds = 0.0;                // wall time of the run at this rank
    double box[6] = {0, 0, 0, 0, 0, 0};  // its box at the end (min, max)
  };
  std::vector<Rank> ranks;
  int rank_count = 1;           // the ranks of the run
  int rebalances = 0;           // the boxes made anew during the run
  double last_imbalance = 1.0;  // the busiest rank's stepping time over the mean, last checked
  RunTimings timings;
  std::vector<std::string> warnings;
  struct Cls {
    std::string name;
    long long inserted, removed;
  };
  std::vector<Cls> classes;
};
std::string run_json(const RunReport& r);
std::string json_escape(const std::string& s);

}  // namespace wetsep
