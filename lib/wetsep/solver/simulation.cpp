#include "wetsep/solver/simulation.hpp"

#include <omp.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <unordered_map>

#include "wetsep/core/error.hpp"
#include "wetsep/io/binary_archive.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/solver/reports.hpp"

namespace wetsep {

namespace {

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

constexpr std::uint64_t kCheckpointMagic = 0x4b43504553544557ULL;  // "WETSEPCK"
constexpr std::uint32_t kCheckpointVersion = 1;

double max_diameter(const SizeDistribution& s) {
  return s.kind == SizeDistribution::Kind::fixed ? s.diameter : s.max;
}
double min_diameter(const SizeDistribution& s) {
  return s.kind == SizeDistribution::Kind::fixed ? s.diameter : s.min;
}

}  // namespace

Simulation::Simulation(Scene scene, Logger& log) : scene_(std::move(scene)), log_(log) {
  const double t0 = wall_now();
  if (scene_.classes.empty()) throw Error(scene_.source_path + ": the case defines no particles");
  rng_.seed(scene_.run.seed);
  build_walls();
  solids_ = std::make_unique<SolidSystem>(scene_.contact, scene_.materials, scene_.pairs,
                                          scene_.run.gravity, domain_);
  for (auto& w : wall_templates_) solids_->add_wall(std::move(w));
  wall_templates_.clear();
  double dmax = 0.0;
  for (const auto& c : scene_.classes) dmax = std::max(dmax, max_diameter(c.size));
  solids_->set_max_diameter(dmax);
  choose_time_step();
  inserted_.assign(scene_.classes.size(), 0);
  retry_step_.assign(scene_.classes.size(), 0);
  removed_.assign(scene_.classes.size(), 0);
  removed_domain_.assign(scene_.classes.size(), 0);
  out_dir_ = scene_.output.directory;
  timings_.setup = wall_now() - t0;
}

Simulation::~Simulation() = default;

void Simulation::build_walls() {
  Box bounds;
  bool first = true;
  auto grow = [&](const Box& b) {
    if (first) {
      bounds = b;
      first = false;
    } else {
      bounds.min = bounds.min.cwiseMin(b.min);
      bounds.max = bounds.max.cwiseMax(b.max);
    }
  };
  for (const Wall& w : scene_.walls) {
    TriMesh mesh;
    try {
      mesh = read_mesh_file_merged(w.mesh_path);
    } catch (const InputError& e) {
      throw InputError(w.where.file, w.where.line, w.where.column, w.where.key + ".mesh", e.what());
    }
    transform_mesh(mesh, w.scale, w.rotate_axis, w.rotate_angle, w.translate);
    mesh.name = w.name;
    const int mat = scene_.material_index(w.material);
    if (mat < 0) throw Error("wall '" + w.name + "': unknown material '" + w.material + "'");
    auto wall = std::make_unique<MeshWall>(w.name, std::move(mesh), mat, w.motion);
    Box b = wall->reference_mesh().bounds();
    if (w.motion.kind == WallMotion::Kind::rotation) {
      // Any orientation: the ball around the rotation centre that holds the mesh.
      double rmax = 0.0;
      for (const auto& v : wall->reference_mesh().vertices)
        rmax = std::max(rmax, (v - w.motion.center).norm());
      b.min = w.motion.center - Vec3::Constant(rmax);
      b.max = w.motion.center + Vec3::Constant(rmax);
    } else if (w.motion.kind == WallMotion::Kind::translation) {
      const Vec3 d = w.motion.velocity * scene_.run.end_time;
      b.min = b.min.cwiseMin(b.min + d);
      b.max = b.max.cwiseMax(b.max + d);
    }
    grow(b);
    wall_templates_.push_back(std::move(wall));
  }
  for (const auto& c : scene_.classes) grow(c.insertion.region);
  if (scene_.run.domain) {
    domain_ = *scene_.run.domain;
  } else {
    const double margin = 0.05 * (bounds.max - bounds.min).maxCoeff();
    domain_.min = bounds.min - Vec3::Constant(margin);
    domain_.max = bounds.max + Vec3::Constant(margin);
  }
}

void Simulation::choose_time_step() {
  // Rayleigh time of the smallest, lightest, stiffest particle class.
  double t_ray = 1e300;
  std::string which;
  for (const auto& c : scene_.classes) {
    const Material& m = scene_.materials[scene_.material_index(c.material)];
    const double t = SolidSystem::rayleigh_time(0.5 * min_diameter(c.size), c.density,
                                                m.young_modulus, m.poisson_ratio);
    if (t < t_ray) {
      t_ray = t;
      which = c.name;
    }
  }
  std::ostringstream why;
  why << std::setprecision(4);
  if (scene_.contact.normal == "linear") {
    // Linear spring: the contact time of the lightest pair, t_c = pi sqrt(m*/k).
    double m_min = 1e300;
    for (const auto& c : scene_.classes) {
      const double r = 0.5 * min_diameter(c.size);
      m_min = std::min(m_min, c.density * 4.0 / 3.0 * kPi * r * r * r);
    }
    const double tc = kPi * std::sqrt(0.5 * m_min / scene_.contact.linear_stiffness);
    t_ray = tc / 5.0;  // so that rayleigh_fraction 0.2 gives t_c / 25
    why << "linear contact time t_c = " << tc << " s; ";
  }
  if (scene_.run.time_step) {
    dt_ = *scene_.run.time_step;
    if (dt_ > t_ray) {
      std::ostringstream msg;
      msg << "time_step " << dt_ << " s is above the stable limit: the Rayleigh time of class '"
          << which << "' is " << t_ray << " s (use at most 0.3 of it, or leave time_step out)";
      const SourceRef& at = scene_.run.time_step_where;
      throw InputError(at.file.empty() ? scene_.source_path : at.file, at.line, at.column,
                       "run.time_step", msg.str());
    }
    if (dt_ > 0.35 * t_ray)
      log_.warn("time_step " + std::to_string(dt_) + " s is " + std::to_string(dt_ / t_ray) +
                " of the Rayleigh time: contacts in dense packings may be unstable (0.1-0.3 is "
                "safe)");
    why << "time step " << dt_ << " s given in the case (" << dt_ / t_ray
        << " of the Rayleigh time " << t_ray << " s of class '" << which << "')";
  } else {
    dt_ = scene_.run.rayleigh_fraction * t_ray;
    why << "time step " << dt_ << " s = " << scene_.run.rayleigh_fraction << " x Rayleigh time "
        << t_ray << " s of class '" << which << "'";
  }
  dt_reason_ = why.str();
}

int Simulation::insert_particles(int cls, int n) {
  const ParticleClass& c = scene_.classes[cls];
  const int mat = scene_.material_index(c.material);
  SolidParticles& p = solids_->particles();
  // Spatial hash of the particles near the region, for the overlap test.
  const double dmax = max_diameter(c.size);
  double dmax_all = dmax;
  for (const auto& k : scene_.classes) dmax_all = std::max(dmax_all, max_diameter(k.size));
  const double cell = dmax_all;
  auto key = [&](const Vec3& x) {
    const long long i = static_cast<long long>(std::floor(x.x() / cell));
    const long long j = static_cast<long long>(std::floor(x.y() / cell));
    const long long k = static_cast<long long>(std::floor(x.z() / cell));
    return (i * 73856093LL) ^ (j * 19349663LL) ^ (k * 83492791LL);
  };
  std::unordered_multimap<long long, int> hash;
  Box grown = c.insertion.region;
  grown.min -= Vec3::Constant(dmax_all);
  grown.max += Vec3::Constant(dmax_all);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (grown.contains(p.x[i])) hash.emplace(key(p.x[i]), static_cast<int>(i));

  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto draw_diameter = [&]() {
    const SizeDistribution& s = c.size;
    switch (s.kind) {
      case SizeDistribution::Kind::fixed:
        return s.diameter;
      case SizeDistribution::Kind::uniform:
        return s.min + (s.max - s.min) * u01(rng_);
      case SizeDistribution::Kind::normal:
        for (int k = 0; k < 1000; ++k) {
          const double d = std::normal_distribution<double>(s.mean, s.std_dev)(rng_);
          if (d >= s.min && d <= s.max) return d;
        }
        return std::clamp(s.mean, s.min, s.max);
      case SizeDistribution::Kind::lognormal: {
        const double sigma2 = std::log(1.0 + s.std_dev * s.std_dev / (s.mean * s.mean));
        const double mu = std::log(s.mean) - 0.5 * sigma2;
        for (int k = 0; k < 1000; ++k) {
          const double d = std::lognormal_distribution<double>(mu, std::sqrt(sigma2))(rng_);
          if (d >= s.min && d <= s.max) return d;
        }
        return std::clamp(s.mean, s.min, s.max);
      }
    }
    return s.diameter;
  };

  int placed = 0;
  for (int k = 0; k < n; ++k) {
    const double d = draw_diameter();
    const double r = 0.5 * d;
    bool ok = false;
    Vec3 pos;
    for (int attempt = 0; attempt < c.insertion.max_attempts && !ok; ++attempt) {
      for (int a = 0; a < 3; ++a)
        pos[a] = c.insertion.region.min[a] + r +
                 (c.insertion.region.max[a] - c.insertion.region.min[a] - d) * u01(rng_);
      ok = true;
      const long long ci = static_cast<long long>(std::floor(pos.x() / cell));
      const long long cj = static_cast<long long>(std::floor(pos.y() / cell));
      const long long ck = static_cast<long long>(std::floor(pos.z() / cell));
      for (long long di = -1; di <= 1 && ok; ++di)
        for (long long dj = -1; dj <= 1 && ok; ++dj)
          for (long long dk = -1; dk <= 1 && ok; ++dk) {
            const long long h =
                ((ci + di) * 73856093LL) ^ ((cj + dj) * 19349663LL) ^ ((ck + dk) * 83492791LL);
            auto range = hash.equal_range(h);
            for (auto it = range.first; it != range.second; ++it) {
              const double rs = r + p.radius[it->second];
              if ((p.x[it->second] - pos).squaredNorm() < rs * rs) {
                ok = false;
                break;
              }
            }
          }
      for (const auto& w : solids_->walls()) {
        if (!ok) break;
        if (w->tree().squared_distance(w->to_reference(pos)) < r * r) ok = false;
      }
    }
    if (!ok) break;
    p.add(next_id_++, cls, mat, r, c.density, pos, c.insertion.velocity);
    p.force.back() = p.mass.back() * scene_.run.gravity;  // for the first half kick
    hash.emplace(key(pos), static_cast<int>(p.size() - 1));
    ++placed;
  }
  if (placed > 0) solids_->sync_sizes();
  inserted_[cls] += placed;
  return placed;
}

void Simulation::insert_due(double t) {
  const double t0 = wall_now();
  for (std::size_t c = 0; c < scene_.classes.size(); ++c) {
    const ParticleClass& k = scene_.classes[c];
    long long target = 0;
    if (k.insertion.kind == Insertion::Kind::at_start) {
      target = k.count;
    } else if (t >= k.insertion.start) {
      const double window = std::min(t, k.insertion.end) - k.insertion.start;
      target = std::min<long long>(
          k.count, static_cast<long long>(std::floor(k.insertion.rate * window)) + 1);
    }
    const long long missing = target - inserted_[c];
    if (missing <= 0 || step_ < retry_step_[c]) continue;
    const int placed = insert_particles(static_cast<int>(c), static_cast<int>(missing));
    if (placed < missing) {
      if (k.insertion.kind == Insertion::Kind::at_start)
        throw InputError(k.where.file.empty() ? scene_.source_path : k.where.file, k.where.line,
                         k.where.column, k.where.key.empty() ? "solids.class" : k.where.key,
                         "placed only " + std::to_string(inserted_[c]) + " of " +
                             std::to_string(k.count) + " particles of class '" + k.name +
                             "' without overlap in the insertion region; enlarge the region");
      // The region is full: try again later rather than every step.
      retry_step_[c] = step_ + kInsertionRetrySteps;
      if (!insertion_warned_) {
        log_.warn("class '" + k.name +
                  "': the insertion region is full; insertion falls behind its rate");
        insertion_warned_ = true;
      }
    }
  }
  timings_.insertion += wall_now() - t0;
}

void Simulation::apply_removal() {
  const double t0 = wall_now();
  SolidParticles& p = solids_->particles();
  const std::size_t n = p.size();
  bool any = false;
  for (std::size_t i = 0; i < n && !any; ++i) {
    if (!domain_.contains(p.x[i])) any = true;
    for (const auto& z : scene_.removal_zones) any = any || z.box.contains(p.x[i]);
  }
  if (!any) {
    timings_.removal += wall_now() - t0;
    return;
  }
  remove_flag_.assign(n, 0);
  std::vector<std::vector<long long>> per_zone(scene_.removal_zones.size() + 1,
                                               std::vector<long long>(scene_.classes.size(), 0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t z = 0; z < scene_.removal_zones.size(); ++z)
      if (scene_.removal_zones[z].box.contains(p.x[i])) {
        remove_flag_[i] = 1;
        ++per_zone[z][p.cls[i]];
        break;
      }
    if (!remove_flag_[i] && !domain_.contains(p.x[i])) {
      remove_flag_[i] = 1;
      ++per_zone.back()[p.cls[i]];
    }
    any = any || remove_flag_[i];
  }
  if (any) {
    solids_->remove(remove_flag_);
    if (options_.write_output) {
      std::vector<std::string> zones;
      for (const auto& z : scene_.removal_zones) zones.push_back(z.name);
      zones.push_back("outside_domain");
      for (std::size_t z = 0; z < per_zone.size(); ++z)
        for (std::size_t c = 0; c < scene_.classes.size(); ++c)
          if (per_zone[z][c] > 0) {
            removed_[c] += per_zone[z][c];
            append_removed_row(out_dir_, time_, zones[z], scene_.classes[c].name, per_zone[z][c],
                               removed_[c]);
          }
    } else {
      for (auto& zone : per_zone)
        for (std::size_t c = 0; c < zone.size(); ++c) removed_[c] += zone[c];
    }
  }
  timings_.removal += wall_now() - t0;
}

void Simulation::write_frame() {
  const double t0 = wall_now();
  const SolidParticles& p = solids_->particles();
  io::PolyData d;
  const std::size_t n = p.size();
  d.points.reserve(3 * n);
  io::PointArray vel{"velocity", 3, {}}, omg{"angular_velocity", 3, {}}, frc{"force", 3, {}};
  io::PointArray rad{"radius", 1, {}}, den{"density", 1, {}};
  io::IntArray cls{"class", 1, {}}, cnt{"contacts", 1, {}}, ids{"id", 1, {}};
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      d.points.push_back(p.x[i][a]);
      vel.values.push_back(p.v[i][a]);
      omg.values.push_back(p.omega[i][a]);
      frc.values.push_back(p.force[i][a]);
    }
    rad.values.push_back(p.radius[i]);
    den.values.push_back(p.mass[i] / (4.0 / 3.0 * kPi * std::pow(p.radius[i], 3)));
    cls.values.push_back(p.cls[i]);
    cnt.values.push_back(p.contacts[i]);
    ids.values.push_back(static_cast<int>(p.id[i]));
  }
  d.point_arrays = {std::move(vel), std::move(omg), std::move(rad), std::move(den), std::move(frc)};
  d.int_arrays = {std::move(cls), std::move(cnt), std::move(ids)};
  std::vector<std::string> names;
  for (const auto& c : scene_.classes) names.push_back(c.name);
  d.field_strings = {{"class_names", names}};
  series_->write_part(static_cast<int>(frame_), time_, "solids", d);

  if (scene_.output.walls) {
    const auto& walls = solids_->walls();
    wall_files_.resize(walls.size());
    for (std::size_t w = 0; w < walls.size(); ++w) {
      if (!scene_.walls[w].output) continue;
      const std::string part = "wall_" + walls[w]->name();
      if (walls[w]->moving() || wall_files_[w].empty()) {
        const TriMesh m = walls[w]->world_mesh();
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
  series_->commit();
  write_stats_row();
  ++frame_;
  timings_.output += wall_now() - t0;
}

void Simulation::write_stats_row() {
  const SolidParticles& p = solids_->particles();
  const std::size_t nc = scene_.classes.size();
  std::vector<ClassStats> s(nc);
  for (std::size_t i = 0; i < p.size(); ++i) {
    ClassStats& c = s[p.cls[i]];
    const double z = p.x[i].z();
    if (c.count == 0) c.min_z = c.max_z = z;
    ++c.count;
    c.mean_z += z;
    c.min_z = std::min(c.min_z, z);
    c.max_z = std::max(c.max_z, z);
    c.kinetic_energy +=
        0.5 * p.mass[i] * p.v[i].squaredNorm() + 0.5 / p.inv_inertia[i] * p.omega[i].squaredNorm();
  }
  for (std::size_t c = 0; c < nc; ++c) {
    if (s[c].count > 0) s[c].mean_z /= s[c].count;
    s[c].removed = removed_[c];
  }
  std::vector<std::string> names;
  for (const auto& c : scene_.classes) names.push_back(c.name);
  append_stats_row(out_dir_, time_, names, s, frame_ == 0);
}

void Simulation::initialize(const RunOptions& options) {
  options_ = options;
  if (!options.output_directory.empty()) out_dir_ = options.output_directory;
  if (options.end_time_override > 0.0) scene_.run.end_time = options.end_time_override;
  if (options.threads > 0)
    omp_set_num_threads(options.threads);
  else if (scene_.run.threads > 0)
    omp_set_num_threads(scene_.run.threads);
  wall_start_ = wall_now();
  cpu_start_ = cpu_now();
  log_.info("case " + scene_.name + " (" + scene_.source_path + ")");
  log_.info(dt_reason_);
  log_.info("contact model: normal " + scene_.contact.normal + ", tangential " +
            scene_.contact.tangential + ", rolling " + scene_.contact.rolling);
  const io::Compression comp = io::compression_from_string(scene_.output.compression);
  if (!options.restart_from.empty()) {
    read_checkpoint(options.restart_from);  // creates series_ with the earlier entries
    if (options.write_output) {
      truncate_table_after(out_dir_ + "/stats.csv", time_);
      truncate_table_after(out_dir_ + "/removed.csv", time_);
    }
    log_.info("restarted from " + options.restart_from + " at t = " + std::to_string(time_) +
              " s, step " + std::to_string(step_));
  } else {
    // Insert first: a region too small for its particles is an input error, reported before
    // anything is written.
    insert_due(0.0);
    if (options.write_output) {
      std::filesystem::create_directories(out_dir_);
      series_ = std::make_unique<io::VtkSeries>(out_dir_, scene_.name, comp);
      start_tables(out_dir_);
    }
    solids_->compute_forces(dt_);
    next_output_ = 0.0;
    next_checkpoint_ = scene_.checkpoint.interval > 0 ? scene_.checkpoint.interval : 1e300;
    if (options.write_output) {
      write_frame();
      next_output_ = scene_.output.interval;
    }
  }
  step_at_start_ = step_;
  initialized_ = true;
}

void Simulation::advance() {
  insert_due(time_);
  // Renumber particles in cell order on a fixed schedule (a restart then reproduces the order).
  constexpr long long kSortInterval = 500;
  if (step_ % kSortInterval == 0) solids_->sort_by_cell();
  ++step_;
  time_ = step_ * dt_;
  solids_->step(dt_, time_);
  apply_removal();
  if (options_.write_output && time_ >= next_output_ - 0.5 * dt_) {
    write_frame();
    next_output_ = frame_ * scene_.output.interval;
  }
  if (time_ >= next_checkpoint_ - 0.5 * dt_) {
    if (options_.write_output) write_checkpoint();
    next_checkpoint_ += scene_.checkpoint.interval;
  }
}

void Simulation::finish() {
  timings_.total = wall_now() - wall_start_;
  timings_.cpu = cpu_now() - cpu_start_;
  timings_.dem = solids_->timings();
  if (options_.write_output) write_run_json("finished");
}

RunStatus Simulation::run(const RunOptions& options) {
  initialize(options);
  const double end = scene_.run.end_time;
  double last_report = wall_now();
  const double run_start = last_report;
  while (time_ < end - 0.5 * dt_) {
    advance();
    if (options.stop && options.stop->load()) {
      const std::string path = write_checkpoint();
      log_.info("stopped at t = " + std::to_string(time_) + " s; checkpoint " + path);
      timings_.total = wall_now() - wall_start_;
      timings_.cpu = cpu_now() - cpu_start_;
      timings_.dem = solids_->timings();
      if (options_.write_output) write_run_json("interrupted");
      return RunStatus::interrupted;
    }
    if (options.progress) {
      const double w = wall_now();
      if (w - last_report >= options.progress_interval) {
        last_report = w;
        Progress pr;
        pr.time = time_;
        pr.end_time = end;
        pr.step = step_;
        pr.steps_per_second = (step_ - step_at_start_) / std::max(w - run_start, 1e-9);
        pr.eta_seconds = (end - time_) / dt_ / std::max(pr.steps_per_second, 1e-9);
        pr.particles = solids_->particles().size();
        options.progress(pr);
      }
    }
  }
  if (options_.write_output) write_checkpoint();  // the final state, restartable
  finish();
  return RunStatus::finished;
}

std::string Simulation::write_checkpoint(const std::string& path_in) {
  if (path_in.empty() && last_checkpoint_step_ == step_ && !checkpoints_written_.empty())
    return checkpoints_written_.back();  // this state is on disk already
  std::string path = path_in;
  if (path.empty()) {
    std::ostringstream name;
    name << out_dir_ << "/checkpoints/step_" << std::setw(9) << std::setfill('0') << step_
         << ".ckpt";
    path = name.str();
  }
  io::BinaryWriter w;
  w.put(kCheckpointMagic);
  w.put(kCheckpointVersion);
  w.put_string(scene_.checksum);
  w.put(time_);
  w.put(step_);
  w.put(frame_);
  w.put(dt_);
  w.put(next_output_);
  w.put(next_checkpoint_);
  w.put(next_id_);
  std::ostringstream rng;
  rng << rng_;
  w.put_string(rng.str());
  w.put_vector(inserted_);
  w.put_vector(removed_);
  w.put_vector(retry_step_);
  const SolidParticles& p = solids_->particles();
  w.put_vector(p.id);
  w.put_vector(p.cls);
  w.put_vector(p.material);
  w.put_vector(p.radius);
  w.put_vector(p.mass);
  w.put_vector(p.inv_mass);
  w.put_vector(p.inv_inertia);
  w.put_vector(p.x);
  w.put_vector(p.v);
  w.put_vector(p.omega);
  w.put_vector(p.force);
  w.put_vector(p.torque);
  w.put_vector(p.contacts);
  w.put_vector(solids_->pair_history());
  w.put_vector(solids_->wall_slots());
  std::vector<io::SeriesEntry> entries;
  if (series_) entries = series_->entries();
  w.put<std::uint64_t>(entries.size());
  for (const auto& e : entries) {
    w.put(e.time);
    w.put_string(e.part);
    w.put_string(e.file);
  }
  w.put<std::uint64_t>(wall_files_.size());
  for (const auto& f : wall_files_) w.put_string(f);
  io::write_file_atomically(path, w.bytes());
  last_checkpoint_step_ = step_;
  if (!path_in.empty()) return path;
  // Keep the last `keep` interval checkpoints.
  checkpoints_written_.push_back(path);
  while (static_cast<int>(checkpoints_written_.size()) > std::max(scene_.checkpoint.keep, 1)) {
    std::error_code ec;
    std::filesystem::remove(checkpoints_written_.front(), ec);
    checkpoints_written_.erase(checkpoints_written_.begin());
  }
  return path;
}

void Simulation::read_checkpoint(const std::string& path) {
  try {
    read_checkpoint_unchecked(path);
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    throw InputError(path, 0, 0, "", e.what());
  }
}

void Simulation::read_checkpoint_unchecked(const std::string& path) {
  io::BinaryReader r(io::read_file(path), path);
  if (r.get<std::uint64_t>() != kCheckpointMagic) throw Error("not a wetsep checkpoint");
  const auto version = r.get<std::uint32_t>();
  if (version != kCheckpointVersion)
    throw Error(path + ": checkpoint format version " + std::to_string(version) +
                " is not supported (this wetsep reads version " +
                std::to_string(kCheckpointVersion) + ")");
  const std::string checksum = r.get_string();
  if (checksum != scene_.checksum)
    log_.warn("the case file changed since the checkpoint was written (checksum " + checksum +
              " -> " + scene_.checksum + "); continuing with the new settings");
  time_ = r.get<double>();
  step_ = r.get<long long>();
  frame_ = r.get<long long>();
  const double dt = r.get<double>();
  if (dt != dt_)
    throw Error(path + ": checkpoint time step " + std::to_string(dt) +
                " differs from the case's " + std::to_string(dt_));
  next_output_ = r.get<double>();
  next_checkpoint_ = r.get<double>();
  next_id_ = r.get<std::uint64_t>();
  std::istringstream rng(r.get_string());
  rng >> rng_;
  inserted_ = r.get_vector<long long>();
  removed_ = r.get_vector<long long>();
  retry_step_ = r.get_vector<long long>();
  if (inserted_.size() != scene_.classes.size())
    throw Error(path + ": checkpoint has a different number of particle classes than the case");
  SolidParticles& p = solids_->particles();
  p.id = r.get_vector<std::uint64_t>();
  p.cls = r.get_vector<int>();
  p.material = r.get_vector<int>();
  p.radius = r.get_vector<double>();
  p.mass = r.get_vector<double>();
  p.inv_mass = r.get_vector<double>();
  p.inv_inertia = r.get_vector<double>();
  p.x = r.get_vector<Vec3>();
  p.v = r.get_vector<Vec3>();
  p.omega = r.get_vector<Vec3>();
  p.force = r.get_vector<Vec3>();
  p.torque = r.get_vector<Vec3>();
  p.contacts = r.get_vector<int>();
  const std::size_t np = p.id.size();
  if (p.cls.size() != np || p.material.size() != np || p.radius.size() != np ||
      p.mass.size() != np || p.inv_mass.size() != np || p.inv_inertia.size() != np ||
      p.x.size() != np || p.v.size() != np || p.omega.size() != np || p.force.size() != np ||
      p.torque.size() != np || p.contacts.size() != np || retry_step_.size() != inserted_.size())
    throw Error("inconsistent particle arrays (corrupt checkpoint)");
  for (std::size_t i = 0; i < np; ++i)
    if (p.cls[i] < 0 || p.cls[i] >= static_cast<int>(scene_.classes.size()) || p.material[i] < 0 ||
        p.material[i] >= static_cast<int>(scene_.materials.size()))
      throw Error("particle " + std::to_string(p.id[i]) +
                  " refers to a class or material the case does not define");
  const auto history = r.get_vector<SolidSystem::PairHistory>();
  auto slots = r.get_vector<SolidSystem::WallSlot>();
  solids_->sync_sizes();
  if (slots.size() != solids_->wall_slots().size())
    throw Error(path + ": checkpoint has a different set of walls than the case");
  solids_->wall_slots() = std::move(slots);
  solids_->set_pair_history(history);
  for (const auto& w : solids_->walls()) w->set_time(time_);
  std::vector<io::SeriesEntry> entries(r.get<std::uint64_t>());
  for (auto& e : entries) {
    e.time = r.get<double>();
    e.part = r.get_string();
    e.file = r.get_string();
  }
  wall_files_.resize(r.get<std::uint64_t>());
  for (auto& f : wall_files_) f = r.get_string();
  if (!r.at_end()) throw Error(path + ": trailing data in checkpoint");
  if (options_.write_output) {
    std::filesystem::create_directories(out_dir_);
    series_ = std::make_unique<io::VtkSeries>(
        out_dir_, scene_.name, io::compression_from_string(scene_.output.compression),
        std::move(entries), time_);
  }
}

void Simulation::write_run_json(const std::string& status) const {
  RunReport rep;
  rep.status = status;
  rep.case_name = scene_.name;
  rep.case_file = scene_.source_path;
  rep.checksum = scene_.checksum;
  rep.models = {{"normal", scene_.contact.normal},
                {"tangential", scene_.contact.tangential},
                {"rolling", scene_.contact.rolling},
                {"integrator", "velocity Verlet (translation and rotation)"},
                {"fluid", "none (dry scene)"}};
  rep.time_step = dt_;
  rep.time_step_reason = dt_reason_;
  rep.steps = step_;
  rep.end_time = time_;
  rep.particles = solids_->particles().size();
  rep.timings = timings_;
  rep.warnings = log_.warnings();
  rep.threads = omp_get_max_threads();
  for (std::size_t c = 0; c < scene_.classes.size(); ++c)
    rep.classes.push_back({scene_.classes[c].name, inserted_[c], removed_[c]});
  io::write_file_atomically(out_dir_ + "/run.json", run_json(rep));
}

}  // namespace wetsep
