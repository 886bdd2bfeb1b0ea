// The DEM system: spheres, their contacts with each other and with mesh walls, and the
// time integration (velocity Verlet for translation and rotation, second order).
#pragma once

#include <algorithm>
#include <array>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/spin_barrier.hpp"
#include "wetsep/core/threads.hpp"
#include "wetsep/decomposition/halo.hpp"
#include "wetsep/decomposition/transport.hpp"
#include "wetsep/dem/contact_lists.hpp"
#include "wetsep/dem/integrator.hpp"
#include "wetsep/dem/particles.hpp"
#include "wetsep/dem/wall_contacts.hpp"
#include "wetsep/geometry/mesh_wall.hpp"
#include "wetsep/models/contact.hpp"
#include "wetsep/neighbors/cell_grid.hpp"
#include "wetsep/scene/scene.hpp"

namespace wetsep {

// Per-phase timing of the DEM step (seconds of wall time, summed over the run).
struct DemTimings {
  double neighbor = 0.0, pair_contacts = 0.0, wall_contacts = 0.0, integrate = 0.0;
  long long neighbor_builds = 0, wall_cache_refreshes = 0;
  double wall_cache_time = 0.0;  // part of wall_contacts spent in broad-phase refreshes
};

class SolidSystem {
 public:
  // Materials are the scene's; the wall material of wall w is walls[w].material().
  SolidSystem(const ContactModel& model, const std::vector<Material>& materials,
              const std::vector<PairOverride>& pairs, const Vec3& gravity, const Box& domain);
  ~SolidSystem();

  void add_wall(std::shared_ptr<const MeshWall> wall);
  // Place the walls at time t (their poses; the steps do it at the end of each step).
  void set_wall_time(double t);
  const WallPose& wall_pose(std::size_t w) const { return wall_pose_[w]; }
  // Prepare the grid and neighbour lists for particles up to `max_diameter`. Call once all
  // walls are added and before the first step (and again if larger particles appear).
  void set_max_diameter(double d);
  // Periodic axes of the domain (call before the first step): particles leaving one side enter
  // at the other, and contacts act across the boundary (minimum image).
  void set_periodic(std::array<bool, 3> periodic);
  // Classes whose particles move as one rigid body without rotation (a porous block): one
  // translational velocity per class, from the sum of its particles' forces. Indexed by class.
  void set_rigid_classes(const std::vector<char>& rigid);
  bool has_rigid_classes() const { return any_rigid_; }
  // Across ranks: a rigid class's sums over the particles each rank owns (verlet::RigidSums).
  void set_rigid_parts(verlet::RigidSums parts) { rigid_parts_ = std::move(parts); }
  // The distance within which two particles are neighbours (the largest diameter and the skin).
  double interaction_range() const { return cutoff_; }
  // A position mapped into the domain along the periodic axes.
  Vec3 grid_wrap(const Vec3& x) const { return grid_.wrap(x); }

  // The threads of its parallel regions (default: default_threads() when made). The results
  // do not depend on it.
  void set_threads(int n) { threads_ = threads_or_default(n); }
  int threads() const { return threads_; }

  SolidParticles& particles() { return p_; }
  const SolidParticles& particles() const { return p_; }
  const std::vector<std::shared_ptr<const MeshWall>>& walls() const { return walls_; }
  const PairMaterial& pair(int ma, int mb) const { return pair_[ma * n_mat_ + mb]; }

  // Forces for the current state (call once at t = 0 before stepping; not after a restart, where
  // the forces come from the checkpoint).
  void compute_forces(double dt);
  // One velocity-Verlet step of length dt; `time` is the time at the end of the step.
  void step(double dt, double time);
  // Where a run of steps() must stop early: after a step whose particles' bounding box is not
  // inside `keep` or meets one of `zones` (the caller then removes particles), or whose summary
  // counts a particle that is too fast or not finite.
  struct BatchStop {
    Box keep;
    std::vector<Box> zones;
  };
  // Up to `count` steps of length dt, the k-th (k = 1 ... count) ending at time (first + k) dt,
  // the same as as many step() calls, bit for bit, but the usual steps in one parallel region
  // (no fork and join per step), on two or more threads by shards (see steps_by_shards()).
  // Returns the steps done: fewer than count where `stop` asked for it; the step summary is
  // then that step's.
  int steps(double dt, long long first, int count, const BatchStop& stop);
  // Particles whose flag is true are removed (arrays compacted, contact history kept for the rest).
  void remove(const std::vector<char>& remove_flag);
  // Renumber the particles in cell order (memory locality; neighbours then mostly share a
  // thread's index range). Contact history and wall caches follow their particles. Call it on a
  // fixed step schedule so that restarts reproduce the same order.
  // whole_cloud: the bounding box of all the particles of the run where this system holds a part
  // of them (its axes order the cells); by default this system's particles'.
  void sort_by_cell(const Box* whole_cloud = nullptr);
  Box particle_cloud() const;  // the bounding box of the positions
  // Mark the neighbour data stale (after insertion, removal or a restart).
  void invalidate_neighbors() { cl_.need_rebuild = true; }

  // As one part of a run decomposed over processes (solver/solid_parts.hpp): the system holds
  // the particles the part owns and, as ghosts, those within reach of them, all in the order of
  // the particles (order_cell, id), and its steps remake the lists where the whole's would.
  // The bounds that the next step's drift will find (of every particle held; nothing moves).
  verlet::DriftBounds predict_drift(double dt);
  // Bounds to decide the next step's lists by in place of the step's own (those of the whole,
  // combined over the parts); null: its own. Held for one step.
  void use_drift_bounds(const verlet::DriftBounds* whole) {
    if (whole) whole_bounds_ = *whole;
    use_whole_bounds_ = whole != nullptr;
  }
  // Whether the lists are to be made anew whatever the drift (asked for, or none yet), and
  // whether a drift with bounds b makes them anew where `stale` says so of the whole.
  bool lists_stale() const { return cl_.need_rebuild || cl_.x_at_build.size() != p_.size(); }
  bool lists_due(const verlet::DriftBounds& b, bool stale) const {
    return lists_to_remake(b, true, stale, false) == 2;
  }
  // As a part: a build also follows a displacement of kMigrationMove times the interaction range
  // since the last one (lists_to_remake()), however the particles moved (the parts hand their
  // particles over at the builds). The results do not depend on when the lists are made.
  static constexpr double kMigrationMove = 0.5;
  void set_build_on_move(bool on) { build_on_move_ = on; }
  // Particle i, its wall caches and slots and the history of its pairs, appended to out.
  void pack_particle(int i, decomp::Bytes& out) const;
  // The particles held become those of `from`, in this order (sorted by order_cell, id): each
  // one held here already (local >= 0: its index) or a pack of pack_particle() (data, size). The
  // history of their pairs applies at the next neighbour build, which the next step makes.
  struct ParticleSource {
    int local = -1;
    const char* data = nullptr;
    std::size_t size = 0;
  };
  void replace_particles(const std::vector<ParticleSource>& from);

  // What the last step() found of the particles in its final pass, where it reads them anyway:
  // how many are faster than the speed limit set here or not finite, and their bounding box.
  // take_step_summary() hands it over once (valid = false after that, before the first step,
  // and with rigid classes, whose projection follows the pass).
  struct StepSummary {
    bool valid = false;
    int n_bad = 0;      // faster than the limit, or a non-finite position, velocity or spin
    Vec3 lo, hi;        // bounding box of the positions
    std::size_t n = 0;  // particles counted
  };
  void set_speed_limit(double v) { speed_limit_ = v; }
  const StepSummary& step_summary() const { return summary_; }  // (without taking it)
  StepSummary take_step_summary() {
    StepSummary s = summary_;
    summary_.valid = false;
    return s;
  }

  // Energies (diagnostics): kinetic (translation + rotation), gravitational potential (relative
  // to z = 0 along -gravity), elastic energy stored in normal contacts (pairs once, walls).
  double kinetic_energy() const;
  double potential_energy() const;
  double elastic_energy() const;

  const DemTimings& timings() const { return timings_; }
  // The shards of the last run of steps that went by shards (two or more threads; see
  // steps_by_shards()): per thread, the particles it owned and its ghosts, the particles of
  // other threads that it copied. Empty where no run went by shards.
  struct ShardSize {
    int owned, ghosts;
  };
  std::vector<ShardSize> shard_sizes() const;
  // Bytes held by the particles, neighbour lists, contact histories and wall caches.
  std::size_t memory_bytes() const;
  // Unused room that a force evaluation keeps after the end of every array it goes through, the
  // particles' included (their capacity beyond their size): what the hardware prefetchers of a
  // thread running off the end of one array fetch is then not another thread's data. Reserved
  // again where an array was made anew (renumbering, removal, a neighbour build).
  static constexpr std::size_t kArrayRoomBytes = 16384;

  // Contact history, for checkpoints: (id_i, id_j, xi) of particle pairs with non-zero history,
  // and per particle and wall the history slots.
  struct PairHistory {
    std::uint64_t id_i, id_j;
    Vec3 xi;
  };
  using WallSlot = WallContacts::Slot;
  std::vector<PairHistory> pair_history() const;
  void set_pair_history(const std::vector<PairHistory>& h);
  static constexpr int kWallSlots = WallContacts::kSlots;  // contacts kept per particle and wall
  std::vector<WallSlot>& wall_slots() { return wc_.slots; }
  const std::vector<WallSlot>& wall_slots() const { return wc_.slots; }
  // Resize per-particle side arrays after particles were appended.
  void sync_sizes();
  // The state a checkpoint holds: the particles' stored fields (SolidParticles::for_each_field),
  // the pairs' history and the wall slots. load_state() throws Error on arrays that disagree.
  // only: the particles to save (a rank's own in a run across ranks; all where null), with the
  // history of their rows and their wall slots.
  void save_state(io::BinaryWriter& w, const std::vector<char>* only = nullptr) const;
  void load_state(io::BinaryReader& r);
  // The states that the ranks of a run saved (each its own particles), together: the particles
  // in their order (order_cell, id) whatever the number of pieces.
  void load_state(std::vector<io::BinaryReader>& pieces);

 private:
  // The integrator's bounds of a drift and parts of a step's summary (integrator.hpp).
  using DriftBounds = verlet::DriftBounds;
  using StepPart = verlet::StepPart;
  struct ShardTeam;  // (below)
  // The first half kick and the drift of the usual step (no rigid classes, no periodic
  // boundaries), which forces_impl() does in its parallel region before the contacts.
  struct Drift {
    double dt, time;  // the step and the time at its end (the walls')
    double t_step;    // when the step began (clock), for the integration timing
    // n_steps > 1: so many steps in the region, the k-th ending at (first + k) dt (k >= 1),
    // stopped early after a step that `stop` names (the steps done go to batch_done_).
    int n_steps = 1;
    long long first = 0;
    const BatchStop* stop = nullptr;
    // Set where this system is a shard of a run of steps by shards (see steps_by_shards()).
    const ShardTeam* team = nullptr;
  };
  int batch_done_ = 0;
  // The first half kick (h) and the drift (dt) of particles [b, e), with their displacements
  // (verlet::drift()). Store = false: the displacements alone, the particles left as they are.
  template <bool Store>
  void drift_range(int b, int e, double h, double dt, DriftBounds& out) {
    verlet::drift<Store>(p_, cl_.x_at_build.data(), cl_.x_near.data(), b, e, h, dt, out);
  }
  std::vector<StepPart> step_parts_;
  // The second half kick of particles [b, e), with their summary (verlet::kick()).
  template <bool Speeds>
  void kick_range(int b, int e, double kick, double lim2, StepPart& out, double* speeds) {
    verlet::kick<Speeds>(p_, b, e, kick, lim2, out, speeds);
  }
  // A run of steps by shards (two or more threads, the usual step): each thread steps a shard
  // of its own, a SolidSystem that holds the particles the thread owns (its range of this
  // system's, which is in cell order) and, as ghosts, their list neighbours that other threads
  // own, all in this system's order. A shard's memory is its own: no thread goes through
  // another's arrays, where the far placement of two cores made every loop over shared arrays
  // pay (docs/performance.md). A pair of an owned particle and a ghost is evaluated by both
  // shards alike, so that no force crosses between them; what crosses, once per step, are the
  // forces and torques of the particles that are another's ghosts, with which each shard kicks
  // and drifts its ghosts as their owner does its own, bit for bit. The step's one barrier is
  // at its end (with moving walls, another after the walls have moved): there each shard hands
  // its summary over, for whether the run stops, and the bounds of its next drift, for whether
  // the lists hold. A neighbour build is this system's, by the team, after the shards handed
  // their particles back; then the shards are made again. The results are those of one thread,
  // bit for bit.
  struct GhostForce {
    Vec3 f, t;
  };
  struct ShardTeam {
    FlagBarrier* barrier;  // (wait(shard index))
    int size;
    // Two steps' worth, by the parity of the step in the run (a shard that is a step ahead
    // writes the other half): a shard's bounds of the drift [parity * size + shard], and its
    // summary of the step.
    DriftBounds* bounds;
    StepPart* parts;
    std::vector<std::unique_ptr<SolidSystem>>* shards;
    bool resume;        // the first step's drift was done before a neighbour build
    bool moving_walls;  // a barrier after the walls have moved
    int* build_asked;   // set where a drift asked for a neighbour build (the step stops there)
  };
  int steps_by_shards(double dt, long long first, int count, const BatchStop& stop);
  SolidSystem(const SolidSystem& parent, int index);  // an empty shard of parent
  // As a shard: made from the parent's particles, lists and wall caches (own: the threads'
  // ranges; first_bounds: where to put the bounds of the first drift, which dt makes), and
  // handed back (its owned particles', and their walls' and pairs' history).
  void make_shard(SolidSystem& parent, const std::vector<int>& own, double dt,
                  DriftBounds* first_bounds);
  void hand_back(SolidSystem& parent);
  // As a shard, a step's start (the ghosts' kick, the drift, the lists; -1: a neighbour build
  // is due, and the step goes on after it; 1: the near list was made anew) and its end (the
  // forces handed over; whether the run stops, by every shard's summary). Out of line, as
  // batch_stops().
  [[gnu::noinline]] int shard_step_start(const Drift& drift, int s, double kick, double step_time,
                                         double t_step);
  [[gnu::noinline]] bool shard_step_end(const Drift& drift, int s, const StepPart& part);
  // The second half kick with bounds of the next step's drift (at least what drift_range()
  // will find).
  void kick_predict_range(int b, int e, double kick, double dt, double lim2, StepPart& out,
                          DriftBounds& next);
  DriftBounds sh_drift_{};  // as a shard, the bounds of its owned particles' last drift
  std::vector<std::unique_ptr<SolidSystem>> shards_;
  bool is_shard_ = false;
  int shard_index_ = 0;
  // As a shard: its part of the parent's particles (decomposition/halo.hpp: the owned ones and
  // their list neighbours as ghosts, and the particles whose forces cross to each other shard),
  // and the messages of those forces.
  decomp::Halo halo_;
  decomp::Mailbox<GhostForce> ghost_mail_;
  std::vector<int> sh_entry_;  // per list entry: the parent's entry
  // Whether a run of steps stops after a step with these summaries (out of line: the force
  // evaluation's code is large enough already).
  [[gnu::noinline]] static bool batch_stops(const StepPart* parts, int n_parts,
                                            const BatchStop& stop);
  // kick > 0: the second half kick of that length follows the forces. drift: the step's first
  // half kick (of length kick) and drift come first, then the lists are remade where needed.
  // Shard: the evaluation of a shard in a run of steps by shards (see steps_by_shards()).
  template <class N, class T, class R, bool Shard = false>
  void forces_impl(double dt, double kick, const Drift* drift);
  // Its phases (forces.cpp), each on one thread's range of particles.
  struct ForceLists;
  using OwnedEntry = ContactLists::OwnedEntry;
  using SlotForce = ContactLists::SlotForce;
  ForceLists force_arrays();
  void load_force_lists(ForceLists& fl);
  template <class Range>
  bool drift_and_remake(const Drift& drift, double kick, double step_time, int team, int tid,
                        SpinBarrier& barrier, const Range& range, ForceLists& fl, double t_step,
                        double& t0, double& t_pairs_done, std::exception_ptr& remake_error,
                        bool& remake_failed);
  void end_force_pass(int steps_done, bool rebalance_threads, bool kicked, const StepPart& last);
  template <class N, class T, class R>
  void pair_contacts(const ForceLists& fl, int mine_begin, int mine_end, double dt);
  template <class N, class T, class R, class Batch>  // (Batch: forces.cpp's PairBatch)
  void evaluate_pair_queue(const ForceLists& fl, Batch& pb, const OwnedEntry* qe, const double* qd2,
                           int np, double dt);
  template <class R>
  void pair_sums(const ForceLists& fl, int sum_begin, int sum_end);
  template <class N, class T, class R>
  void wall_contacts(const ForceLists& fl, int sum_begin, int sum_end, double dt);
  // forces_ and shard_forces_ for the pieces `model` names (null where it names none), and the
  // normal law's traits.
  void select_forces(const ContactModel& model, NormalExponents& law, bool& needs_linear_stiffness);
  // After a drift: remakes the neighbour lists (and the near list) if the displacements b may
  // have closed a pair that they leave out. have_build: lists were built before the drift.
  // near_by_team: the near list is only sized here, and the team fills it in
  // (build_near_owned(), then build_near_partners()).
  void remake_lists(const DriftBounds& b, bool have_build, bool near_by_team = false);
  // What a drift with displacements b leaves to remake: 2 the neighbour lists (and with them
  // the near list), 1 the near list, 0 nothing. rebuild_asked, near_stale: as the flags are.
  int lists_to_remake(const DriftBounds& b, bool have_build, bool rebuild_asked,
                      bool near_stale) const;
  // Finds particle i's contacts with wall w and hands each to push(i, history, n, overlap,
  // v_rel, omega_rel, pair material index) for a batched evaluation. Called for the particles
  // that the broad phase in forces_impl() did not skip; moved2 is the squared move (wall frame)
  // since the last refresh of the wall cache.
  template <class Push>
  void wall_contact(int i, std::size_t w, double moved2, Push&& push);
  // mirrors = false: the mirrors, the owned and partners' entries and the slots are left to
  // the next force evaluation (ContactLists::mirrors_stale).
  void rebuild_neighbors(bool mirrors = true);
  // The neighbours of particle i within the skin, sorted, appended to js, with the contact
  // history carried over from the lists before (xis).
  void search_row(int i, std::vector<int>& js, std::vector<Vec3>& xis) const;
  // The search of a neighbour build by the team: thread tid of `team` searches its share of the
  // rows into the lists' row_parts[tid]; the next rebuild_neighbors() (by one thread, after
  // this) puts them together instead of searching. Every thread of the team calls it.
  void search_rows(int tid, int team, SpinBarrier& barrier);
  double max_displacement2() const;

  // Rigid classes: every particle of such a class gets the class's mass-weighted mean velocity.
  void project_rigid(bool zero_spin) {
    verlet::project_rigid(p_, rigid_, zero_spin, rigid_scratch_, rigid_parts_);
  }
  verlet::RigidSums rigid_parts_;
  verlet::RigidScratch rigid_scratch_;
  std::vector<char> rigid_;
  bool any_rigid_ = false;

  int threads_ = default_threads();
  ContactModel model_;
  Vec3 gravity_;
  Box domain_;
  int n_mat_ = 0;
  std::vector<PairMaterial> pair_;
  void (SolidSystem::*forces_)(double, double, const Drift*) = nullptr;
  void (SolidSystem::*shard_forces_)(double, double, const Drift*) = nullptr;  // a shard's
  std::vector<DriftBounds> drift_parts_;                                       // per thread
  long long force_calls_ = 0;
  double speed_limit_ = 1e300;  // m/s, for the step summary
  // The threads' particle ranges in the two phases of a force evaluation (pairs; sums, walls
  // and the kick): thread t has [split[t], split[t + 1]). Every kBalanceEvery evaluations they
  // move towards equal busy times (summed per thread in busy_*), which a thread on a slower
  // core or with more contacts would otherwise spend waiting. The results do not depend on them.
  static constexpr int kBalanceEvery = 32;
  std::vector<int> split_pairs_, split_sums_;
  std::vector<double> busy_pairs_, busy_sums_;
  long long balance_calls_ = 0;
  StepSummary summary_;
  double force_time_ = 0.0;  // wall time of all force evaluations

  SolidParticles p_;
  std::vector<std::shared_ptr<const MeshWall>> walls_;
  std::vector<WallPose> wall_pose_;  // the walls at wall_time_
  double wall_time_ = 0.0;

  // The cells of the neighbour search and the periodic images.
  CellGrid grid_;
  std::array<bool, 3> periodic_{false, false, false};
  bool any_periodic_ = false;
  // The pair lists with their contact history (contact_lists.hpp).
  ContactLists cl_;
  // The near list by one thread, in one piece; the owned entries of particles [b, e) (a team's
  // thread its own; then ContactLists::build_near_partners()).
  void build_near_list();
  void build_near_owned(int b, int e);
  bool one_particle_material_ = false;  // all particles of one material (set by a rebuild)
  // Room after every array the step goes through (see kArrayRoomBytes); call before taking
  // pointers into them.
  void keep_room_after_arrays();
  // Move (or drop, new_index < 0) every particle's arrays, wall caches and wall slots.
  void move_particle_data(const std::vector<int>& new_index, std::size_t n_new);
  double skin_ = 0.0, cutoff_ = 0.0, max_d_ = 0.0;
  // As a part of a decomposed run: the whole's bounds for the next step, and the history of
  // the pairs of particles put in by replace_particles(), for the next build.
  bool build_on_move_ = false;
  verlet::DriftBounds whole_bounds_{};
  bool use_whole_bounds_ = false;
  std::vector<PairHistory> pending_history_;
  void apply_pair_history(const std::vector<PairHistory>& h);
  void row_history(int i, std::vector<PairHistory>& h) const;  // particle i's row's, appended

  // The wall contacts' caches and history slots, per particle and wall.
  WallContacts wc_;

  DemTimings timings_;
};

}  // namespace wetsep
