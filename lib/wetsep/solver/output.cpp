// Output of a run: VTK frames, stats.csv, run.json, timings and memory.
#include "wetsep/solver/simulation.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <type_traits>
#include <unordered_map>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/core/exact_sum.hpp"
#include "wetsep/core/memory.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/solver/fluid_parts.hpp"
#include "wetsep/solver/reports.hpp"
#include "wetsep/solver/run_support.hpp"
#include "wetsep/solver/solid_parts.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/sph/probes.hpp"

namespace wetsep {

namespace {

// The frame's points and the arrays of the fields that name one (FieldUse::frame), in the field
// list's order; the optional ones (FieldUse::optional) where `optional`.
template <class Particles>
void frame_arrays(const Particles& p, bool optional, io::PolyData& d) {
  const std::size_t n = p.size();
  d.points.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    d.points.insert(d.points.end(), {p.x[i][0], p.x[i][1], p.x[i][2]});
  p.for_each_field([&](const char*, const auto& a, FieldUse use) {
    if (!use.frame || (use.optional && !optional)) return;
    using T = typename std::decay_t<decltype(a)>::value_type;
    if constexpr (std::is_same_v<T, Vec3>) {
      io::PointArray out{use.frame, 3, {}};
      out.values.reserve(3 * n);
      for (std::size_t i = 0; i < n; ++i)
        out.values.insert(out.values.end(), {a[i][0], a[i][1], a[i][2]});
      d.point_arrays.push_back(std::move(out));
    } else if constexpr (std::is_floating_point_v<T>) {
      d.point_arrays.push_back(
          io::PointArray{use.frame, 1, std::vector<double>(a.begin(), a.begin() + n)});
    } else {  // (ids, classes and counts as Int32)
      io::IntArray out{use.frame, 1, {}};
      out.values.reserve(n);
      for (std::size_t i = 0; i < n; ++i) out.values.push_back(static_cast<int>(a[i]));
      d.int_arrays.push_back(std::move(out));
    }
  });
}

}  // namespace

void Simulation::collect_timings() {
  timings_.total = wall_now() - wall_start_;
  timings_.cpu = cpu_now() - cpu_start_;
  if (solids_) timings_.dem = solids_->timings();
  if (fluid_) {
    const auto& t = fluid_->timings();
    timings_.fluid_neighbours = t.neighbours;
    timings_.fluid_boundary = t.boundary;
    timings_.fluid_forces = t.forces;
    timings_.fluid_integrate = t.integrate;
  }
  if (coupling_) timings_.coupling = coupling_->time();
}

void Simulation::write_frame() {
  const double t0 = wall_now();
  if (solids_) write_solids_part();
  if (fluid_) write_fluid_parts();
  if (root_) write_wall_parts();
  if (transport_) {  // (every rank's pieces written before the collection names them)
    double done = 1.0;
    transport_->max(&done, 1);
  }
  if (root_) series_->commit();
  write_stats_row();
  ++frame_;
  timings_.output += wall_now() - t0;
}

void Simulation::write_fluid_parts() {
  const sph::FluidParticles owned = fparts_ ? owned_fluid() : sph::FluidParticles{};
  const sph::FluidParticles& f = fparts_ ? owned : fluid_->particles();
  io::PolyData d;
  frame_arrays(f, false, d);
  // The density (the particles hold the superficial density eps rho).
  io::PointArray den{"density", 1, {}};
  den.values.reserve(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) den.values.push_back(f.rho[i] / f.eps[i]);
  d.point_arrays.push_back(std::move(den));
  const int frame = static_cast<int>(frame_);
  if (fparts_)  // (a piece per rank)
    series_->write_piece(frame, time_, "fluid", transport_->rank(), transport_->size(), d);
  else
    series_->write_part(frame, time_, "fluid", d);
  if (!scene_.fluid->output_boundary) return;
  bool moving = false;
  for (const auto& w : walls_) moving = moving || w->moving();
  if (!moving && !boundary_file_.empty()) {
    if (root_) series_->add_entry({time_, "boundary", boundary_file_});
    return;
  }
  // Fixed walls: written once (their pressure then is that of the first frame), without the
  // optional arrays. Across ranks each rank writes the wall particles in its box (their
  // pressure is its fluid's).
  io::PolyData b;
  if (!fparts_) {
    frame_arrays(fluid_->wall_particles(), moving, b);
    series_->write_part(frame, time_, "boundary", b);
    if (!moving) boundary_file_ = series_->entries().back().file;
    return;
  }
  const sph::WallParticles& all = fluid_->wall_particles();
  sph::WallParticles mine;
  mine.for_each_field_with(all, [&](const char*, auto& to, const auto& from, FieldUse) {
    if (from.size() != all.size()) return;
    for (std::size_t i = 0; i < from.size(); ++i)
      if (fparts_->owner_by_position(all.x[i]) == transport_->rank()) to.push_back(from[i]);
  });
  frame_arrays(mine, moving, b);
  series_->write_piece(frame, time_, "boundary", transport_->rank(), transport_->size(), b);
  if (!moving) boundary_file_ = root_ ? series_->entries().back().file : std::string("(pieces)");
}

void Simulation::write_solids_part() {
  const SolidParticles p = owned_solids();
  io::PolyData d;
  // With a fluid: the interaction with it that acted over the last step (set with f_ext before
  // it, couple_forces(); zero for particles inserted since).
  frame_arrays(p, coupling_ != nullptr, d);
  io::PointArray den{"density", 1, {}};
  den.values.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    den.values.push_back(p.mass[i] / (4.0 / 3.0 * kPi * std::pow(p.radius[i], 3)));
  d.point_arrays.push_back(std::move(den));
  std::vector<std::string> names;
  for (const auto& c : scene_.classes) names.push_back(c.name);
  d.field_strings = {{"class_names", names}};
  if (parts_)  // (a piece per rank)
    series_->write_piece(static_cast<int>(frame_), time_, "solids", transport_->rank(),
                         transport_->size(), d);
  else
    series_->write_part(static_cast<int>(frame_), time_, "solids", d);
}

void Simulation::write_wall_parts() {
  if (scene_.output.walls) {
    const auto& walls = walls_;
    wall_files_.resize(walls.size());
    for (std::size_t w = 0; w < walls.size(); ++w) {
      if (!scene_.walls[w].output) continue;
      const std::string part = "wall_" + walls[w]->name();
      if (walls[w]->moving() || wall_files_[w].empty()) {
        const TriMesh m = walls[w]->world_mesh(time_);
        io::PolyData wd;
        for (const auto& v : m.vertices) wd.points.insert(wd.points.end(), {v.x(), v.y(), v.z()});
        for (const auto& t : m.triangles)
          wd.triangles.insert(wd.triangles.end(), {t[0], t[1], t[2]});
        series_->write_part(static_cast<int>(frame_), time_, part, wd);
        wall_files_[w] = series_->entries().back().file;
      } else {
        series_->add_entry({time_, part, wall_files_[w]});
      }
    }
  }
}

void Simulation::write_probe_row() {
  std::vector<long long> words = probes_->fluid_words(*fluid_);
  if (transport_) transport_->sum(words.data(), static_cast<int>(words.size()));
  const std::vector<double> values = probes_->values(*fluid_, words);
  if (!root_) return;
  std::vector<std::string> columns;
  for (const Probe& p : scene_.probes)
    columns.push_back(p.name + (p.kind == Probe::Kind::height ? "_m" : "_Pa"));
  append_probe_row(out_dir_, time_, columns, values, probe_row_ == 0);
}

void Simulation::write_stats_row() {
  if (fluid_) {
    const sph::FluidParticles& f = fluid_->particles();
    double drho = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (!fluid_->owns(i)) continue;
      drho = std::max(drho, std::abs(f.rho[i] / f.eps[i] / fluid_->params().eos.rho0 - 1.0));
      ++n;
    }
    FluidStats fs;
    fs.particles = n;
    fs.removed = fluid_->removed();
    fs.kinetic_energy = fluid_->kinetic_energy();
    fs.max_speed = fluid_->max_speed();
    fs.max_density_deviation = drho;
    fs.time_step = dt_;
    if (transport_) {  // (the owned particles' sums and extremes over the ranks)
      long long sums[2 + ExactSum::kWords] = {static_cast<long long>(fs.particles), fs.removed};
      fluid_->kinetic_energy_sum().to_words(sums + 2);
      double highs[2] = {fs.max_speed, fs.max_density_deviation};
      transport_->sum(sums, 2 + ExactSum::kWords);
      transport_->max(highs, 2);
      fs.particles = static_cast<std::size_t>(sums[0]);
      fs.removed = sums[1];
      ExactSum ke;
      ke.from_words(sums + 2);
      fs.kinetic_energy = ke.value();
      fs.max_speed = highs[0];
      fs.max_density_deviation = highs[1];
    }
    if (root_) append_fluid_row(out_dir_, time_, step_, fs, frame_ == 0);
  }
  if (!solids_) return;
  const SolidParticles& p = solids_->particles();
  const std::size_t nc = scene_.classes.size();
  const UpAxis up = up_of(scene_.run);  // heights along up: with +z exactly the z coordinates
  std::vector<ClassStats> s(nc);
  // The sums of heights and energies in fixed point (core/exact_sum.hpp): the same bits on any
  // number of ranks.
  std::vector<ExactSum> sum_z(nc), sum_ke(nc);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (parts_ && !parts_->owns(static_cast<int>(i))) continue;
    ClassStats& c = s[p.cls[i]];
    const double z = up.height(p.x[i]);
    if (c.count == 0) c.min_z = c.max_z = z;
    ++c.count;
    sum_z[p.cls[i]].add(z);
    c.min_z = std::min(c.min_z, z);
    c.max_z = std::max(c.max_z, z);
    sum_ke[p.cls[i]].add(0.5 * p.mass[i] * p.v[i].squaredNorm() +
                         0.5 / p.inv_inertia[i] * p.omega[i].squaredNorm());
  }
  std::array<std::vector<double>, 2> product_mass = product_mass_;
  if (transport_) {  // the classes' sums, extremes and counts over the ranks
    constexpr int kw = ExactSum::kWords;
    std::vector<long long> words(nc * (1 + 2 * kw));
    std::vector<double> sums, lo, hi;
    for (std::size_t c = 0; c < nc; ++c) {
      const bool any = s[c].count > 0;
      long long* at = words.data() + c * (1 + 2 * kw);
      at[0] = s[c].count;
      sum_z[c].to_words(at + 1);
      sum_ke[c].to_words(at + 1 + kw);
      lo.push_back(any ? s[c].min_z : std::numeric_limits<double>::infinity());
      hi.push_back(any ? s[c].max_z : -std::numeric_limits<double>::infinity());
    }
    for (const auto& m : product_mass) sums.insert(sums.end(), m.begin(), m.end());
    transport_->sum(words.data(), static_cast<int>(words.size()));
    if (!sums.empty()) transport_->sum(sums.data(), static_cast<int>(sums.size()));
    transport_->min(lo.data(), static_cast<int>(lo.size()));
    transport_->max(hi.data(), static_cast<int>(hi.size()));
    for (std::size_t c = 0; c < nc; ++c) {
      const long long* at = words.data() + c * (1 + 2 * kw);
      s[c].count = at[0];
      sum_z[c].from_words(at + 1);
      sum_ke[c].from_words(at + 1 + kw);
      s[c].min_z = s[c].count > 0 ? lo[c] : 0.0;
      s[c].max_z = s[c].count > 0 ? hi[c] : 0.0;
    }
    for (std::size_t k = 0; k < 2; ++k)
      for (std::size_t c = 0; c < nc; ++c) product_mass[k][c] = sums[k * nc + c];
  }
  for (std::size_t c = 0; c < nc; ++c) {
    s[c].mean_z = sum_z[c].value();
    s[c].kinetic_energy = sum_ke[c].value();
  }
  const long long clamps = fluid_fraction_clamps();  // (across ranks: collective)
  std::optional<analysis::SeparationState> sep;
  if (separation_) sep = separation_state();  // (collective)
  if (!root_) return;                         // (the tables are rank 0's)
  for (std::size_t c = 0; c < nc; ++c) {
    if (s[c].count > 0) s[c].mean_z /= s[c].count;
    s[c].removed = removed_[c];
  }
  std::vector<std::string> names;
  for (const auto& c : scene_.classes) names.push_back(c.name);
  std::optional<analysis::PartitionCurve> partition;
  if (separation_) {
    partition = analysis::partition_curve(*separation_, *sep);
    write_partition_csv(out_dir_ + "/partition.csv", *partition);
  }
  std::optional<ProductStats> products;
  if (has_products_) {
    // Which classes belong in the sink product: heavier than the water (a dry case: none known).
    std::vector<int> sink_class(nc, -1);
    if (separation_)
      for (std::size_t c = 0; c < nc; ++c)
        sink_class[c] = separation_->product[c] == analysis::Product::sink_product    ? 1
                        : separation_->product[c] == analysis::Product::float_product ? 0
                                                                                      : -1;
    ProductStats ps;
    for (std::size_t c = 0; c < nc; ++c) ps.fed_mass += inserted_mass_[c];
    const double dt_rows = time_ - last_row_time_;
    for (int k = 0; k < 2; ++k) {
      const int wanted = k == 0 ? 1 : 0;  // sink product wants sink classes
      double mass = 0.0, right = 0.0, fed_right = 0.0;
      bool known = separation_.has_value();
      for (std::size_t c = 0; c < nc; ++c) {
        mass += product_mass[k][c];
        if (sink_class[c] == wanted) {
          right += product_mass[k][c];
          fed_right += inserted_mass_[c];
        }
      }
      const double nan = std::numeric_limits<double>::quiet_NaN();
      ps.mass[k] = mass;
      ps.mass_flow[k] =
          frame_ == 0 || dt_rows <= 0.0 ? 0.0 : (mass - product_mass_last_row_[k]) / dt_rows;
      ps.purity[k] = known && mass > 0.0 ? right / mass : nan;
      ps.recovery[k] = known && fed_right > 0.0 ? right / fed_right : nan;
      product_mass_last_row_[k] = mass;
    }
    last_row_time_ = time_;
    products = ps;
  }
  append_stats_row(out_dir_, time_, names, s, frame_ == 0, clamps, sep ? &*separation_ : nullptr,
                   sep ? &*sep : nullptr, products ? &*products : nullptr,
                   partition ? &*partition : nullptr);
}

analysis::SeparationState Simulation::separation_state() const {
  // Across ranks, each rank its own particles, the sums over the ranks.
  analysis::OverRanks over;
  if (transport_) {
    decomp::Transport* t = transport_;
    over.sum = [t](long long* v, int n) { t->sum(v, n); };
    over.max = [t](double* v, int n) { t->max(v, n); };
  }
  const analysis::OverRanks* ranks = transport_ ? &over : nullptr;
  std::vector<Vec3> fx, sx;
  std::vector<int> cls;
  const sph::FluidParticles& f = fluid_->particles();
  for (std::size_t i = 0; i < f.size(); ++i)
    if (fluid_->owns(i)) fx.push_back(f.x[i]);
  const std::vector<double> fz = analysis::heights(fx, separation_->up);
  const double level = analysis::free_surface_level(fz, water_floor_, scene_.fluid->spacing,
                                                    0.5 * (water_floor_ + water_level0_), ranks);
  const SolidParticles& p = solids_->particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!parts_ || parts_->owns(static_cast<int>(i))) sx.push_back(p.x[i]), cls.push_back(p.cls[i]);
  return analysis::evaluate_separation(*separation_, sx, cls, level, ranks);
}

MemoryReport Simulation::memory() const {
  MemoryReport m;
  if (solids_) {
    m.solids_bytes = solids_->memory_bytes();
    m.solid_particles = solids_->particles().size();
  }
  if (fluid_) {
    m.fluid_bytes = fluid_->memory_bytes();
    m.fluid_particles = fluid_->particles().size();
    m.wall_particles = fluid_->wall_particles().size();
  }
  if (coupling_) m.coupling_bytes = coupling_->memory_bytes();
  m.resident_at_start = resident_at_start_;
  m.resident_now = resident_bytes();
  // getrusage and /proc/self/statm count pages differently: the peak is never below "now".
  m.peak_resident = std::max(peak_resident_bytes(), m.resident_now);
  return m;
}

void Simulation::write_run_json(const std::string& status, const std::string& error) const {
  RunReport rep;
  rep.status = status;
  rep.error = error;
  rep.case_name = scene_.name;
  rep.case_file = scene_.source_path;
  rep.checksum = scene_.checksum;
  rep.up = up_of(scene_.run).name();
  if (solids_)
    rep.models = {{"normal", scene_.contact.normal},
                  {"tangential", scene_.contact.tangential},
                  {"rolling", scene_.contact.rolling},
                  {"integrator", "velocity Verlet (translation and rotation)"}};
  else
    rep.models = {{"solids", "none (fluid only)"}};
  if (fluid_) {
    rep.models.push_back({"fluid", "weakly compressible SPH: " + fluid_summary_});
    rep.models.push_back({"fluid_integrator", "kick-drift-kick velocity Verlet, adaptive step"});
    rep.fluid_particles = fluid_->particles().size();
    rep.wall_particles = fluid_->wall_particles().size();
    rep.active_wall_particles = fluid_->active_wall_particles().size();
    rep.wall_selections = fluid_->wall_selections();
    rep.fluid_removed = fluid_->removed();
    rep.fluid_put_back = fluid_->pushed_back();
    rep.has_fluid = true;
  } else {
    rep.models.push_back({"fluid", "none (dry scene)"});
  }
  if (coupling_) {
    const auto& cp = coupling_->params();
    rep.has_coupling = true;
    rep.coupling_drag = cp.drag;
    std::string terms;
    for (auto [on, name] :
         {std::pair{cp.drag_force, "drag"},
          std::pair{cp.pressure_gradient_force, "pressure_gradient"},
          std::pair{cp.back_reaction, "back_reaction"}, std::pair{cp.undisturbed, "undisturbed"},
          std::pair{cp.mean_pressure_gradient, "mean_pressure_gradient"}})
      if (on) terms += (terms.empty() ? "" : ",") + std::string(name);
    rep.coupling_terms = terms;
    rep.averaging_length = cp.h_c;
    rep.min_fluid_fraction = cp.min_fluid_fraction;
    rep.lowest_fluid_fraction = lowest_fluid_fraction();
    rep.fluid_fraction_clamps = fluid_fraction_clamps();
    rep.coupling_time = timings_.coupling;
    rep.models.push_back({"coupling", "volume averaging, drag " + cp.drag});
  } else if (fluid_ && solids_) {
    rep.models.push_back({"coupling", "off"});
  }
  rep.time_step = dt_;
  rep.time_step_reason = dt_reason_;
  rep.steps = step_;
  rep.end_time = time_;
  rep.particles = solids_ ? solids_->particles().size() : 0;
  // (every rank: the counts gathered; the solids' parts, then the fluid's)
  using Phase = std::pair<const decomp::PartsInfo*, const char*>;
  for (const auto& [parts, phase] :
       {Phase{parts_.get(), "solids"}, Phase{fparts_.get(), "fluid"}}) {
    if (!parts) continue;
    rep.rank_count = transport_->size();
    const decomp::Traffic& t = parts->traffic();
    std::ostringstream mine;
    mine << parts->owned() << ' ' << parts->ghosts() << ' ' << t.messages << ' ' << t.bytes << ' '
         << t.migrated << ' ' << t.handovers << ' ' << t.updates << ' ' << wall_now() - wall_start_;
    const Box& box = parts->boxes()[transport_->rank()];
    for (int a = 0; a < 3; ++a) mine << ' ' << box.min[a];
    for (int a = 0; a < 3; ++a) mine << ' ' << box.max[a];
    rep.rebalances = std::max(rep.rebalances, parts->rebalances());
    rep.last_imbalance = parts->last_imbalance();
    std::size_t owned = 0;
    for (const std::string& line : transport_->gather(mine.str())) {
      std::istringstream in(line);
      RunReport::Rank q;
      q.phase = phase;
      in >> q.owned >> q.ghosts >> q.messages >> q.bytes >> q.migrated >> q.handovers >>
          q.updates >> q.seconds;
      for (double& b : q.box) in >> b;
      owned += static_cast<std::size_t>(q.owned);
      rep.ranks.push_back(q);
    }
    if (parts == parts_.get()) rep.particles = owned;
    if (parts != fparts_.get()) continue;
    rep.fluid_particles = owned;
    double n[2] = {static_cast<double>(rep.fluid_removed), static_cast<double>(rep.fluid_put_back)};
    transport_->sum(n, 2);
    rep.fluid_removed = static_cast<long long>(n[0]);
    rep.fluid_put_back = static_cast<long long>(n[1]);
    double active = static_cast<double>(rep.active_wall_particles);
    transport_->sum(&active, 1);
    rep.active_wall_particles = static_cast<std::size_t>(active);
  }
  std::optional<analysis::SeparationState> sep_final;
  if (separation_) sep_final = separation_state();  // (collective)
  if (!root_) return;                               // (run.json is rank 0's)
  rep.timings = timings_;
  rep.memory = memory();
  rep.warnings = log_.warnings();
  rep.threads = threads_;
  for (std::size_t c = 0; c < scene_.classes.size(); ++c)
    rep.classes.push_back({scene_.classes[c].name, inserted_[c], removed_[c]});
  rep.profile = scene_.profile;
  if (separation_) {
    rep.has_separation = true;
    rep.separation_height = separation_->height;
    rep.separation_criterion = separation_->criterion;
    for (std::size_t c = 0; c < separation_->product.size(); ++c) {
      if (separation_->product[c] == analysis::Product::float_product)
        rep.float_classes.push_back(separation_->class_names[c]);
      if (separation_->product[c] == analysis::Product::sink_product)
        rep.sink_classes.push_back(separation_->class_names[c]);
    }
    // From the table, so that a restarted run reports when the separation first held. A table
    // without the column (a restart into another directory, or of older output) leaves it null.
    try {
      rep.separation_time = analysis::separation_time(out_dir_ + "/stats.csv");
    } catch (const Error& e) {
      log_.warn(std::string("run.json: no separation time: ") + e.what());
    }
    rep.separation_final = *sep_final;
    rep.partition = analysis::partition_curve(*separation_, rep.separation_final);
  }
  io::write_file_atomically(out_dir_ + "/run.json", run_json(rep));
}

}  // namespace wetsep
