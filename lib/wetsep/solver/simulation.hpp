// A Simulation owns everything of one run: the systems the scene needs (now the DEM), the walls,
// insertion and removal, output, statistics and checkpoints. No global state: several
// simulations may live in one process.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "wetsep/analysis/separation.hpp"
#include "wetsep/core/log.hpp"
#include "wetsep/core/memory.hpp"
#include "wetsep/dem/solid_system.hpp"
#include "wetsep/scene/scene.hpp"

namespace wetsep {

namespace io {
class VtkSeries;
}
namespace decomp {
class Transport;
}
class SolidParts;
class FluidParts;
namespace decomp {
class PartsInfo;
}  // namespace decomp
namespace coupling {
class Coupling;
}
namespace sph {
class FluidSystem;
class Probes;
struct FluidParticles;
struct FluidTimings;
}  // namespace sph

struct Progress {
  double time = 0.0, end_time = 0.0;
  long long step = 0;
  double steps_per_second = 0.0;  // wall-clock, since the start of this run
  double eta_seconds = 0.0;
  std::size_t particles = 0;
};

struct RunOptions {
  int threads = 0;                                // 0: keep OpenMP's default
  const std::atomic<bool>* stop = nullptr;        // set by a signal handler: checkpoint and return
  std::function<void(const Progress&)> progress;  // called about every progress_interval s
  double progress_interval = 1.0;
  bool write_output = true;      // VTK frames, stats.csv, run.json
  std::string output_directory;  // overrides the scene's
  std::string restart_from;      // checkpoint file to continue from
  double end_time_override = -1.0;
  // A run across processes (the ranks mpirun started): what the ranks say to one another. Each
  // rank steps its part of the domain and writes its pieces of the frames; the tables and the
  // collection are written once. Null: one process, the whole domain.
  decomp::Transport* transport = nullptr;
};

enum class RunStatus { finished, interrupted };

// Per-phase timing of a run (seconds), also written to run.json.
// How the domain would be split over `ranks` ranks (Simulation::plan_split): recursive bisection
// on cells of the longest interaction range, each particle weighted by its type's cost per fluid
// step (measured over the first steps), and per rank the particles of each type, its cost and
// the particles within one interaction range of a border it shares (its halo to send, at most).
struct SplitPlan {
  int ranks = 1;
  double cell = 0.0;  // m: max(2h, 2 h_c, DEM neighbour range)
  Box domain;
  // At the start of the run: the boxes the ranks begin with (Simulation::first_boxes(), by the
  // particle count on `first_cell`), the particles per rank there and the cost per step they
  // give at the measured costs.
  double first_cell = 0.0;
  std::vector<Box> first_boxes;
  std::vector<long long> first_fluid, first_wall, first_solids;
  std::vector<double> first_cost;
  double first_imbalance = 1.0;
  // Weighted by the costs measured over `measured_steps` (the rebalancing during the run).
  int measured_steps = 0;
  double cost_fluid = 0.0, cost_wall = 0.0, cost_solid = 0.0;  // s per particle and step
  std::vector<Box> boxes;
  std::vector<long long> fluid, wall, solids, halo;
  std::vector<double> cost;  // s per step
  double imbalance = 1.0;    // the slowest rank's cost over the mean
};

struct RunTimings {
  double total = 0.0, cpu = 0.0, setup = 0.0, output = 0.0, insertion = 0.0, removal = 0.0;
  DemTimings dem;
  double fluid_neighbours = 0.0, fluid_boundary = 0.0, fluid_forces = 0.0, fluid_integrate = 0.0;
  double coupling = 0.0;
  long long dem_substeps = 0;
  // How often each criterion bound the adaptive fluid time step.
  long long bound_cfl = 0, bound_viscous = 0, bound_force = 0, bound_fixed = 0;
};

class Simulation {
 public:
  Simulation(Scene scene, Logger& log);
  ~Simulation();

  // Run to the end time (or until options.stop), writing output and checkpoints.
  RunStatus run(const RunOptions& options);

  // Lower-level control (tests, benchmarks): initialise, then advance step by step.
  void initialize(const RunOptions& options);
  // One step: insertion, DEM step, removal, output and checkpoint if due.
  void advance() { advance_up_to(1); }
  // Up to max_steps steps, fewer where the driver has something to do between steps (a sort,
  // an insertion, an output or checkpoint time, the end time; a coupled or fluid scene always
  // takes one). The solids' steps then run in one parallel region. Returns the steps taken;
  // the result is the same as that of as many advance() calls, bit for bit.
  long long advance_up_to(long long max_steps);
  // The most steps that run() takes in one advance_up_to(): a stop asked for by a signal waits
  // for at most so many.
  static constexpr long long kMaxBatch = 500;
  void finish();  // final output, run.json

  double time() const { return time_; }
  long long steps() const { return step_; }
  double time_step() const { return dt_; }
  const std::string& time_step_reason() const { return dt_reason_; }
  const Scene& scene() const { return scene_; }
  // The systems the scene needs: solids when it has particle classes, fluid when it has [fluid].
  bool has_solids() const { return solids_ != nullptr; }
  bool has_fluid() const { return fluid_ != nullptr; }
  SolidSystem& solids() { return *solids_; }
  const SolidSystem& solids() const { return *solids_; }
  const std::vector<std::shared_ptr<const MeshWall>>& walls() const { return walls_; }
  const std::string& fluid_summary() const { return fluid_summary_; }
  // The fluid-solid coupling: built when the scene has both and [coupling] does not disable it.
  bool has_coupling() const { return coupling_ != nullptr; }
  const coupling::Coupling& coupling() const { return *coupling_; }
  const std::string& coupling_summary() const { return coupling_summary_; }
  std::size_t fluid_particle_count() const;
  MemoryReport memory() const;
  sph::FluidSystem& fluid() { return *fluid_; }
  const sph::FluidSystem& fluid() const { return *fluid_; }
  const RunTimings& timings() const { return timings_; }
  const std::vector<long long>& removed_per_class() const { return removed_; }
  // Float-sink measures (cases with fluid and solids): the setup, and the state of the last
  // frame written (stats.csv).
  bool measures_separation() const { return separation_.has_value(); }
  const analysis::SeparationSetup& separation_setup() const { return *separation_; }
  analysis::SeparationState separation_state() const;
  std::string output_directory() const { return out_dir_; }

  // How the domain at the present state would be split over `ranks` ranks, the costs measured
  // over `measure_steps` steps taken here (after initialize(); they advance the run).
  SplitPlan plan_split(int ranks, int measure_steps);
  // In a run across ranks: the solids' decomposition (null otherwise).
  const SolidParts* solid_parts() const { return parts_.get(); }
  // The decomposed phase of a run across ranks (the solids' or the fluid's parts), or null.
  const decomp::PartsInfo* parts_info() const;
  // Every decomposed phase, named ("solids", "fluid"): both in a coupled run, none in one process.
  std::vector<std::pair<const decomp::PartsInfo*, const char*>> parts_by_phase() const;
  // Write a checkpoint of the complete state now (atomically); returns its path.
  std::string write_checkpoint(const std::string& path = "");

 private:
  void build_walls();
  void build_fluid();
  void build_coupling();
  // Interaction forces from the current state: onto the solids (held over the next step) and,
  // as reaction, onto the fluid (its external accelerations).
  void couple_forces();
  // The fluid fraction at the fluid particles from the solids' positions (across ranks, the
  // ghosts' from their owners).
  void update_fluid_fraction();
  std::vector<char> solid_owned_;  // across ranks: per solid held, whether this rank owns it
  std::vector<char> no_removal_;   // across ranks: the DEM sub-steps' flags (none removed)
  // The coupling's counts of the whole (across ranks, summed: collective).
  long long fluid_fraction_clamps() const;
  double lowest_fluid_fraction() const;
  void choose_time_step();
  // The stability monitor: after every step, the first non-finite position, velocity, spin or
  // density and the first particle faster than its phase's limit stop the run (stop_unstable).
  void set_speed_limits();
  void check_stability();
  SolidSystem::StepSummary solids_summary_;  // of the last step, from check_stability()
  [[noreturn]] void stop_unstable(const std::string& what);
  void collect_timings();
  void insert_due(double t);
  int insert_particles(int cls, int n);
  void apply_removal();
  void write_frame();
  void write_solids_part();
  void write_fluid_parts();
  void write_wall_parts();
  void write_stats_row();
  // probes.csv: the probes' readings at the current time (every rank takes part).
  void write_probe_row();
  void write_run_json(const std::string& status, const std::string& error = "") const;
  void read_checkpoint(const std::string& path);  // bad files: InputError naming the file
  void read_checkpoint_unchecked(const std::string& path);
  static constexpr long long kInsertionRetrySteps = 50;

  Scene scene_;
  Logger& log_;
  std::unique_ptr<SolidSystem> solids_;
  std::unique_ptr<sph::FluidSystem> fluid_;
  std::unique_ptr<coupling::Coupling> coupling_;
  std::string coupling_summary_;
  std::vector<std::shared_ptr<const MeshWall>> walls_;
  std::string fluid_summary_;                      // kernel, h, c0, ... for the log and run.json
  double water_floor_ = 0.0, water_level0_ = 0.0;  // z range of the water at the start
  std::optional<analysis::SeparationSetup> separation_;
  std::string boundary_file_;  // fixed walls: the boundary part, written once
  double dem_dt_ = 0.0;        // DEM step (sub-cycled inside the fluid step)
  double speed_limit_solids_ = 1e300, speed_limit_fluid_ = 1e300;  // m/s, the monitor's limits
  std::string speed_limit_reason_;
  std::unique_ptr<io::VtkSeries> series_;
  Box domain_;
  SolidSystem::BatchStop dem_batch_stop_;  // the domain and the removal zones
  // The solids-only steps that advance_up_to() may take in one run (at least 1).
  int dem_batch_length(long long sort_interval) const;
  double dt_ = 0.0;
  int threads_ = 1;  // of every system's parallel regions (initialize())
  std::string dt_reason_;
  double time_ = 0.0;
  long long step_ = 0;
  long long frame_ = 0;
  double next_output_ = 0.0, next_checkpoint_ = 0.0;
  std::unique_ptr<sph::Probes> probes_;  // the case's [[probes]] (null: none)
  long long probe_row_ = 0;              // the next row of probes.csv is at probe_row_ x interval
  std::uint64_t next_id_ = 0;
  std::mt19937_64 rng_;
  std::vector<long long> inserted_, removed_, removed_domain_;
  // Mass fed per class, and mass removed into the sink (0) and float (1) products per class; the
  // products' cumulative mass at the last stats row (for the mass flow).
  std::vector<double> inserted_mass_;
  std::array<std::vector<double>, 2> product_mass_;
  std::array<double, 2> product_mass_last_row_{0.0, 0.0};
  double last_row_time_ = 0.0;
  bool has_products_ = false;
  std::vector<long long> retry_step_;  // per class: no insertion attempt before this step
  long long last_checkpoint_step_ = -1;
  std::vector<char> remove_flag_;
  std::string out_dir_;
  RunOptions options_;
  RunTimings timings_;
  std::vector<std::string> checkpoints_written_;
  std::vector<std::string> wall_files_;  // fixed walls: written once, referenced every frame
  bool initialized_ = false;
  bool insertion_warned_ = false;
  double wall_start_ = 0.0, cpu_start_ = 0.0;
  long long step_at_start_ = 0;
  std::size_t resident_at_start_ = 0;  // after initialize()
  std::string unstable_reason_;        // set by stop_unstable(), stored in its checkpoint
  // A run across ranks (RunOptions::transport): the solids' parts, and whether this rank
  // writes what is written once (rank 0).
  decomp::Transport* transport_ = nullptr;
  std::unique_ptr<SolidParts> parts_;
  std::unique_ptr<FluidParts> fparts_;  // (a fluid without solids)
  bool root_ = true;
  // The bound of the fluid particles' drift since their last renumbering (the fluid's parts'
  // hand-over): a renumbering follows before a step would take it past FluidParts::kDrift
  // supports, in a run as one process as across ranks.
  double fluid_drift_ = 0.0;
  void step_fluid();           // one step of the fluid (and the solids it carries, coupled or not)
  bool stop_asked_ = false;    // a rank was asked to stop (signal), from the last step's reduction
  void start_parts();          // the checks of what such a run supports, and the parts
  void step_parts();           // one step of the solids' parts, with their removal
  void start_coupled_parts();  // the fluid's and the solids' parts in the same boxes
  // The boxes a run across `ranks` ranks starts with, from the particles where they are now: a
  // bisection by their count (fluid and solid particles, one each) on cells of the phases'
  // support (`cell`: the fluid's where there is a fluid, else the DEM's neighbour range); the
  // periodic axes are not cut.
  std::vector<Box> first_boxes(int ranks, double* cell = nullptr) const;
  double solid_seconds() const;  // the DEM's and the coupling's time so far (the solids' load)
  double solid_seconds_at_look_ = 0.0;
  // The DEM's sub-steps of a fluid step of length dt (across ranks: each with its exchanges).
  void step_solids_within(double dt);
  // Across ranks: the owned solids that leave the run after the step (remove_flag_, the counts
  // in removed_counts_, the products' masses); whether this rank removes one.
  bool flag_owned_removals();
  // Across ranks, where a rank removed solids: their counts summed and written.
  void count_removals_across_ranks();
  std::vector<long long> removed_counts_;  // (its per zone and class, kept from step to step)
  // The removal zone that holds x (index into the scene's zones), the number of zones where x
  // is outside the domain, or -1.
  int removal_zone_of(const Vec3& x) const;
  void count_removed(const std::vector<std::vector<long long>>& per_zone);
  SolidParticles owned_solids() const;      // the particles this rank owns (all without parts)
  sph::FluidParticles owned_fluid() const;  // the same of the fluid
};

}  // namespace wetsep
