#include "wetsep/solver/simulation.hpp"

#include <omp.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "wetsep/core/binary_archive.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/core/memory.hpp"
#include "wetsep/core/threads.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/wall_sampling.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/solver/reports.hpp"
#include "wetsep/sph/fill.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/sph/kernels.hpp"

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
constexpr std::uint32_t kCheckpointVersion = 5;                    // 5: the unstable stop's message

double max_diameter(const SizeDistribution& s) {
  return s.kind == SizeDistribution::Kind::fixed ? s.diameter : s.max;
}
double min_diameter(const SizeDistribution& s) {
  return s.kind == SizeDistribution::Kind::fixed ? s.diameter : s.min;
}

}  // namespace

Simulation::Simulation(Scene scene, Logger& log) : scene_(std::move(scene)), log_(log) {
  const double t0 = wall_now();
  if (scene_.classes.empty() && !scene_.fluid)
    throw Error(scene_.source_path + ": the case defines no particles and no fluid");
  rng_.seed(scene_.run.seed);
  build_walls();
  // Model only what the scene needs: solids if it has particle classes, fluid if it has [fluid].
  if (!scene_.classes.empty()) {
    solids_ = std::make_unique<SolidSystem>(scene_.contact, scene_.materials, scene_.pairs,
                                            scene_.run.gravity, domain_);
    solids_->set_periodic(scene_.run.periodic);
    for (auto& w : walls_) solids_->add_wall(w);
    double dmax = 0.0;
    for (const auto& c : scene_.classes) dmax = std::max(dmax, max_diameter(c.size));
    try {
      solids_->set_max_diameter(dmax);
    } catch (const Error& e) {
      const SourceRef& at = scene_.run.periodic_where;
      throw InputError(at.file.empty() ? scene_.source_path : at.file, at.line, at.column,
                       "run.periodic", std::string(e.what()) + " (the DEM's contact reach)");
    }
  }
  choose_time_step();
  if (scene_.fluid) build_fluid();
  if (solids_) {
    std::vector<char> rigid;
    for (const auto& c : scene_.classes) rigid.push_back(c.rigid ? 1 : 0);
    solids_->set_rigid_classes(rigid);
  }
  if (solids_ && fluid_ && scene_.coupling.enabled) build_coupling();
  if (solids_ && fluid_) {
    std::vector<std::string> names;
    std::vector<double> rho;
    double dmax = 0.0;
    for (const auto& c : scene_.classes) {
      names.push_back(c.name);
      rho.push_back(c.density);
      dmax = std::max(dmax, max_diameter(c.size));
    }
    const SeparationSettings& ss = scene_.separation;
    if (ss.height && (*ss.height <= water_floor_ || *ss.height >= water_level0_))
      throw InputError(ss.where.file.empty() ? scene_.source_path : ss.where.file, ss.where.line,
                       ss.where.column, "separation.height",
                       "the separating height " + std::to_string(*ss.height) +
                           " m is not inside the water (" + std::to_string(water_floor_) + " to " +
                           std::to_string(water_level0_) + " m)");
    separation_ = analysis::make_separation_setup(names, rho, scene_.fluid->density, water_floor_,
                                                  water_level0_, ss.height, dmax, ss.criterion);
  }
  inserted_.assign(scene_.classes.size(), 0);
  retry_step_.assign(scene_.classes.size(), 0);
  removed_.assign(scene_.classes.size(), 0);
  removed_domain_.assign(scene_.classes.size(), 0);
  inserted_mass_.assign(scene_.classes.size(), 0.0);
  for (auto& m : product_mass_) m.assign(scene_.classes.size(), 0.0);
  for (const auto& z : scene_.removal_zones)
    has_products_ = has_products_ || z.product != RemovalZone::Product::none;
  out_dir_ = scene_.output.directory;
  // A removal zone over an insertion region takes particles as they are placed.
  for (const auto& z : scene_.removal_zones)
    for (const auto& c : scene_.classes) {
      const Box& a = z.box;
      const Box& b = c.insertion.region;
      if ((a.min.array() < b.max.array()).all() && (b.min.array() < a.max.array()).all())
        log_.warn("removal zone '" + z.name + "' overlaps the insertion region of class '" +
                  c.name + "': particles placed there are removed at once");
    }
  timings_.setup = wall_now() - t0;
}

Simulation::~Simulation() = default;

std::size_t Simulation::fluid_particle_count() const {
  return fluid_ ? fluid_->particles().size() : 0;
}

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
  // The largest particle diameter, to judge whether a wall's size is plausible (its units).
  double d_max = 0.0;
  for (const auto& c : scene_.classes) d_max = std::max(d_max, max_diameter(c.size));
  if (d_max == 0.0 && scene_.fluid) d_max = scene_.fluid->spacing;
  for (const Wall& w : scene_.walls) {
    TriMesh mesh;
    const auto fail = [&](const std::string& what) {
      throw InputError(w.where.file, w.where.line, w.where.column, w.where.key + ".mesh",
                       w.mesh_path + ": " + what);
    };
    try {
      MeshReadOptions opt;
      opt.tolerance = w.tolerance;
      mesh = read_mesh_file_merged(w.mesh_path, opt, w.part);
    } catch (const InputError& e) {
      throw InputError(w.where.file, w.where.line, w.where.column, w.where.key + ".mesh", e.what());
    }
    const MeshCheck check = check_and_repair(mesh, true);
    const bool for_fluid = scene_.fluid.has_value();
    if (const auto errors = check.errors(for_fluid); !errors.empty()) fail(errors.front());
    for (const auto& warning : check.warnings(for_fluid))
      log_.warn("wall '" + w.name + "' (" + w.mesh_path + "): " + warning);
    if (w.fluid_side != Wall::FluidSide::normals) {
      if (!check.closed())
        fail(std::string("fluid_side = \"") +
             (w.fluid_side == Wall::FluidSide::inside ? "inside" : "outside") +
             "\" needs a closed mesh, and this one has " + std::to_string(check.border_edges) +
             " border edges; use fluid_side = \"normals\" with normals towards the water");
      // A closed, consistently oriented mesh has positive volume with normals pointing out.
      const bool out = check.volume > 0.0;
      if ((w.fluid_side == Wall::FluidSide::inside) == out) flip_normals(mesh);
    }
    if (w.check_scale && d_max > 0.0) {
      const Box b = mesh.bounds();
      const double size = w.scale * (b.max - b.min).maxCoeff();
      std::ostringstream m;
      m.precision(4);
      if (size > 1e4 * d_max) {
        m << "the wall is " << size << " m across, " << size / d_max
          << " particle diameters: is the mesh in millimetres? Set units = \"mm\" (or "
             "scale = 0.001) on this wall, or check_scale = false if the size is meant";
        fail(m.str());
      }
      if (size > 2500.0 * d_max) {
        std::ostringstream wm;
        wm.precision(4);
        wm << "wall '" << w.name << "' (" << w.mesh_path << ") is " << size << " m across, "
           << size / d_max << " particle diameters: if the mesh is in millimetres, set units = "
           << "\"mm\"";
        log_.warn(wm.str());
      }
      if (size < 2.0 * d_max) {
        m << "the wall is " << size << " m across, " << size / d_max
          << " particle diameters: is the mesh in metres but scaled as millimetres? Check "
             "scale / units, or set check_scale = false if the size is meant";
        fail(m.str());
      }
    }
    transform_mesh(mesh, w.scale, w.rotate_axis, w.rotate_angle, w.translate);
    mesh.name = w.name;
    const int mat = scene_.material_index(w.material);
    if (mat < 0 && !scene_.classes.empty())
      throw Error("wall '" + w.name + "': unknown material '" + w.material + "'");
    auto wall = std::make_shared<MeshWall>(w.name, std::move(mesh), mat, w.motion);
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
    walls_.push_back(std::move(wall));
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
  if (scene_.classes.empty()) return;  // a fluid-only scene: the fluid chooses its step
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
  // The stable limit: half the Rayleigh time. The paper's 1000 spheres dropped into the tank
  // (cases/dry_drop.toml) settle to rest at 0.7 t_R and blow up at 1.0 t_R (the stability
  // monitor stops them at 0.15 s, tests/validation/test_time_step_limits.cpp).
  constexpr double kStableFraction = kMaxRayleighFraction;
  const std::string ref_name = scene_.contact.normal == "linear" ? "t_c / 5" : "Rayleigh time";
  if (scene_.run.time_step) {
    dt_ = *scene_.run.time_step;
    if (dt_ > kStableFraction * t_ray) {
      std::ostringstream msg;
      msg << "time_step " << dt_ << " s is above the stable limit " << kStableFraction * t_ray
          << " s, half the " << ref_name << " of class '" << which << "' (" << t_ray
          << " s); 0.1-0.3 of it is safe in dense packings, or leave time_step out";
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
    if (scene_.run.rayleigh_fraction > 0.35)
      log_.warn("rayleigh_fraction " + std::to_string(scene_.run.rayleigh_fraction) +
                ": contacts in dense packings may be unstable (0.1-0.3 is safe)");
    why << "time step " << dt_ << " s = " << scene_.run.rayleigh_fraction << " x Rayleigh time "
        << t_ray << " s of class '" << which << "'";
  }
  dt_reason_ = why.str();
  dem_dt_ = dt_;
}

void Simulation::build_coupling() {
  const CouplingSettings& c = scene_.coupling;
  const FluidSettings& f = *scene_.fluid;
  const sph::FluidParams& fp = fluid_->params();
  double dmax = 0.0;
  for (const auto& k : scene_.classes) dmax = std::max(dmax, max_diameter(k.size));
  // An isolated sphere lowers eps at its own centre to 1 - (pi d^3/6) W(0, h_c); with Wendland
  // C2 that is 0.95 at h_c = 1.65 d, the least a case should use. The default, 3 d, keeps the
  // settling velocity of a single sphere within 1 % (the table in docs/models.md: -35, -6.5,
  // -2.4, -0.8 % at 1, 1.5, 2, 3 d).
  constexpr double kMinRatio = 1.65, kDefaultRatio = 3.0;
  coupling::CouplingParams cp;
  cp.h_c = c.averaging_length.value_or(std::max(fp.h, kDefaultRatio * dmax));
  cp.kernel = f.kernel;
  cp.drag = c.drag;
  cp.min_fluid_fraction = c.min_fluid_fraction;
  cp.drag_force = c.drag_force;
  cp.pressure_gradient_force = c.pressure_gradient_force;
  cp.back_reaction = c.back_reaction;
  cp.rho_f = f.density;
  cp.mu = f.viscosity;
  cp.wall_volume = f.spacing * f.spacing * f.spacing;
  cp.mean_pressure_gradient = c.mean_pressure_gradient == "mixture_weight";
  cp.periodic = scene_.run.periodic;
  cp.gravity = scene_.run.gravity;
  try {
    coupling_ = std::make_unique<coupling::Coupling>(cp, domain_);
  } catch (const Error& e) {
    const SourceRef& at = scene_.run.periodic_where;
    throw InputError(
        at.file.empty() ? scene_.source_path : at.file, at.line, at.column, "run.periodic",
        std::string(e.what()) +
            " (the coupling's averaging support 2 h_c = " + std::to_string(2.0 * cp.h_c) + " m)");
  }
  std::ostringstream m;
  m << std::setprecision(4);
  const double w0 = sph::kernel(cp.kernel).w(0.0, cp.h_c);
  const double eps_self = 1.0 - kPi * dmax * dmax * dmax / 6.0 * w0;
  if (cp.h_c < kMinRatio * dmax * (1.0 - 1e-9)) {
    m << "coupling.averaging_length " << cp.h_c << " m is only " << cp.h_c / dmax
      << " x the largest particle diameter " << dmax << " m: an isolated particle lowers the "
      << "fluid fraction at its own centre to " << eps_self << "; use at least " << kMinRatio * dmax
      << " m (1.65 d, eps >= 0.95)";
    log_.warn(m.str());
    m.str("");
  }
  const double across = 4.0 * cp.h_c / f.spacing;  // fluid particles across the support
  if (across < 4.0) {
    m << "fluid.spacing " << f.spacing << " m leaves only " << across
      << " fluid particles across the coupling's averaging volume (diameter 4 h_c = "
      << 4.0 * cp.h_c << " m); use at most " << cp.h_c << " m, or a larger "
      << "coupling.averaging_length (at least " << f.spacing << " m)";
    log_.warn(m.str());
    m.str("");
  }
  std::string terms;
  auto add = [&](bool on, const char* name) {
    if (on) terms += (terms.empty() ? "" : ", ") + std::string(name);
  };
  add(cp.drag_force, ("drag (" + cp.drag + ")").c_str());
  add(cp.pressure_gradient_force, "pressure gradient");
  add(cp.back_reaction, "back-reaction on the fluid");
  add(cp.mean_pressure_gradient, "mean pressure gradient (mixture weight)");
  if (terms.empty()) terms = "none (fluid fraction only)";
  m << "terms: " << terms << "; averaging length h_c = " << cp.h_c << " m (" << cp.h_c / dmax
    << " d, " << cp.h_c / fp.h << " h), eps of an isolated particle " << eps_self
    << ", eps clamped at " << cp.min_fluid_fraction
    << "; DEM sub-cycles with the interaction force held fixed over each fluid step";
  coupling_summary_ = m.str();
}

void Simulation::couple_forces() {
  SolidParticles& sp = solids_->particles();
  coupling_->compute_forces(sp, fluid_->particles(), fluid_->wall_particles(),
                            fluid_->external_acceleration());
  const auto& F = coupling_->state().force;
  for (std::size_t i = 0; i < sp.size(); ++i) sp.f_ext[i] = F[i];
}

void Simulation::build_fluid() {
  const FluidSettings& f = *scene_.fluid;
  const std::string& file = f.where.file.empty() ? scene_.source_path : f.where.file;
  auto fail = [&](const SourceRef& at, const std::string& key, const std::string& msg) {
    throw InputError(at.file.empty() ? file : at.file, at.line, at.column, key, msg);
  };
  const Vec3 g = scene_.run.gravity;
  const double dx = f.spacing;
  sph::FluidParams fp;
  fp.dx = dx;
  fp.h = f.smoothing_ratio * dx;
  fp.viscosity = f.viscosity;
  fp.kernel = f.kernel;
  fp.eos.rho0 = f.density;
  fp.eos.gamma = f.gamma;
  fp.time_step_factor = f.time_step_factor;
  fp.diffusion = f.density_diffusion == "molteni_colagrossi"
                     ? sph::FluidParams::Diffusion::molteni_colagrossi
                 : f.density_diffusion == "fourtakas" ? sph::FluidParams::Diffusion::fourtakas
                                                      : sph::FluidParams::Diffusion::none;
  fp.delta = f.diffusion_delta;
  fp.alpha = f.artificial_viscosity;
  // With coupled solids the fluid fraction varies across one kernel: the volume form of the
  // pressure term keeps the hydrostatic balance there (docs/models.md).
  if (!scene_.classes.empty() && scene_.coupling.enabled)
    fp.pressure_form = sph::FluidParams::PressureForm::volume;
  const double support = sph::kernel(f.kernel).support * fp.h;

  // Fill regions: lattice points, their level, on the fluid side of the walls.
  std::vector<std::unique_ptr<SignedDistance>> sd;
  for (const auto& w : walls_)
    sd.push_back(std::make_unique<SignedDistance>(w->reference_mesh(), w->tree()));
  struct Filled {
    std::vector<Vec3> x;
    double level;
  };
  std::vector<Filled> fills;
  double zmin = 1e300, zmax = -1e300;
  Vec3 lattice_origin = Vec3::Zero();
  for (std::size_t k = 0; k < f.fills.size(); ++k) {
    const FluidFillRegion& r = f.fills[k];
    const std::string key = "fluid.fill[" + std::to_string(k) + "]";
    Box box = r.box;
    int wall = -1;
    if (r.kind == FluidFillRegion::Kind::wall) {
      for (std::size_t w = 0; w < walls_.size(); ++w)
        if (scene_.walls[w].name == r.wall) wall = static_cast<int>(w);
      box = walls_[wall]->world_bounds(0.0);
    }
    const double level = std::min(r.level.value_or(box.max.z()), box.max.z());
    for (int a = 0; a < 3; ++a) {
      const double extent = a == 2 ? level - box.min.z() : box.size()[a];
      if (extent < 4.0 * dx && !scene_.run.periodic[a])
        fail(r.where, key,
             "the spacing " + std::to_string(dx) + " m is too coarse: the fill region is " +
                 std::to_string(extent) + " m across along " + std::string(1, "xyz"[a]) +
                 ", fewer than 4 particles; make fluid.spacing at most " +
                 std::to_string(extent / 4.0) + " m");
    }
    const Vec3 origin = box.min + Vec3::Constant(0.5 * dx);
    if (k == 0) lattice_origin = origin;
    Filled fl;
    fl.level = level;
    long long outside = 0, total = 0;
    std::vector<WallPose> pose0;  // the walls where the fluid is filled in, at t = 0
    for (const auto& w : walls_) pose0.push_back(w->pose(0.0));
    for (const Vec3& p : sph::lattice_in_box(box, level, dx)) {
      bool in_period = true;
      for (int a = 0; a < 3; ++a)
        if (scene_.run.periodic[a] && (p[a] < domain_.min[a] || p[a] >= domain_.max[a]))
          in_period = false;
      if (!in_period) continue;
      ++total;
      // The nearest wall decides the side. Wall particles sit on the same lattice behind the
      // wall, so keeping every lattice point in front of it leaves exactly one spacing between
      // the water and the wall particles, wherever the wall cuts the lattice.
      double best = 1e300, best_abs = 1e300;
      for (std::size_t w = 0; w < walls_.size(); ++w) {
        if (wall >= 0 && static_cast<int>(w) != wall) continue;
        const double d = (*sd[w])(pose0[w].to_reference(p));
        if (std::abs(d) < best_abs) best_abs = std::abs(d), best = d;
      }
      if (!walls_.empty() && best < 0.0) {
        ++outside;
        continue;
      }
      fl.x.push_back(p);
      zmin = std::min(zmin, p.z() - 0.5 * dx);
      zmax = std::max(zmax, level);
    }
    if (fl.x.empty() || (r.kind == FluidFillRegion::Kind::box && outside > total / 2))
      fail(r.where, key,
           "the fill region holds no fluid inside the walls (" + std::to_string(outside) + " of " +
               std::to_string(total) +
               " lattice points lie on the solid side of a wall); place it inside a container");
    fills.push_back(std::move(fl));
  }

  water_floor_ = zmin;
  water_level0_ = zmax;

  // Speed of sound.
  std::ostringstream log;
  log << std::setprecision(4);
  const double height = zmax > zmin ? zmax - zmin : 0.0;
  if (f.sound_speed) {
    fp.eos.c0 = *f.sound_speed;
    log << "c0 = " << fp.eos.c0 << " m/s (given)";
  } else {
    double vmax = 0.0;
    if (f.max_velocity) {
      vmax = *f.max_velocity;
      log << "c0 = " << f.sound_speed_factor * vmax << " m/s = " << f.sound_speed_factor
          << " x max_velocity " << vmax << " m/s";
    } else {
      vmax = sph::free_fall_velocity(g.norm(), height);
      if (!(vmax > 0.0))
        fail(f.where, "fluid.max_velocity",
             "no free-fall velocity to set the speed of sound from (no gravity or no fluid "
             "height): give fluid.max_velocity or fluid.sound_speed");
      log << "c0 = " << f.sound_speed_factor * vmax << " m/s = " << f.sound_speed_factor
          << " x free-fall velocity sqrt(2 g H) = " << vmax << " m/s, H = " << height << " m";
    }
    fp.eos.c0 = sph::sound_speed_for(vmax, f.sound_speed_factor);
  }
  try {
    fluid_ = std::make_unique<sph::FluidSystem>(fp, g, domain_, scene_.run.periodic);
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    fail(scene_.run.periodic_where, "run.periodic",
         std::string(e.what()) + " (the fluid's kernel support 2h = " + std::to_string(support) +
             " m)");
  }
  for (const Filled& fl : fills) {
    const sph::Tait& eos = fp.eos;
    std::vector<double> rho(fl.x.size()), mass(fl.x.size());
    for (std::size_t i = 0; i < fl.x.size(); ++i) {
      // A column periodic in z has no free surface to hang from: it starts at uniform density
      // (with solids, a mean pressure gradient may carry its weight).
      const double gz = scene_.run.periodic[2] ? 0.0 : std::max(0.0, -g.z());
      rho[i] = sph::hydrostatic_density(eos, gz, fl.level - fl.x[i].z());
      mass[i] = rho[i] * dx * dx * dx;
    }
    fluid_->add_particles(fl.x, rho, mass);
  }

  // Wall particles: enough layers behind every wall for a full kernel support.
  const int layers =
      f.boundary_layers > 0 ? f.boundary_layers : static_cast<int>(std::ceil(support / dx - 1e-9));
  // Clipped to the domain only along periodic axes (there the domain is the period).
  Box clip{Vec3::Constant(-1e300), Vec3::Constant(1e300)};
  for (int a = 0; a < 3; ++a)
    if (scene_.run.periodic[a]) clip.min[a] = domain_.min[a], clip.max[a] = domain_.max[a];
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    Box c = clip;
    if (walls_[w]->moving()) c = Box{Vec3::Constant(-1e300), Vec3::Constant(1e300)};
    const auto pts = sample_solid_side(walls_[w]->reference_mesh(), walls_[w]->tree(),
                                       lattice_origin, dx, layers * dx, c);
    fluid_->add_wall_particles(walls_[w], pts);
    // Behind features thinner than the layers (a plate, a lifter): one-sided particles, each
    // seen only by the water in front of its face.
    const auto thin = sample_behind_thin_features(walls_[w]->reference_mesh(), walls_[w]->tree(),
                                                  lattice_origin, dx, layers * dx, c);
    fluid_->add_one_sided_wall_particles(thin);
  }
  log << "; kernel " << f.kernel << ", dx = " << dx << " m, h = " << fp.h << " m ("
      << f.smoothing_ratio << " dx); " << fluid_->particles().size() << " fluid and "
      << fluid_->wall_particles().size() << " wall particles (" << layers << " layers, "
      << fluid_->wall_particles().one_sided << " of them one-sided behind thin features, "
      << f.boundary << " boundary); viscosity " << f.viscosity << " Pa s (Morris)"
      << "; density diffusion " << f.density_diffusion;
  if (fp.diffusion != sph::FluidParams::Diffusion::none) log << " (delta " << fp.delta << ")";
  log << "; artificial viscosity ";
  if (fp.alpha > 0.0)
    log << "alpha " << fp.alpha;
  else
    log << "off";
  fluid_summary_ = log.str();

  // The stable step of the fluid at rest (gravity only); a forced step above it is an error.
  const double nu = f.viscosity / f.density;
  const sph::TimeStepLimits lim = sph::sph_time_step(fp.h, fp.eos.c0, 0.0, nu, g.norm());
  if (f.time_step && *f.time_step > lim.dt)
    fail(f.time_step_where, "fluid.time_step",
         "time_step " + std::to_string(*f.time_step) + " s is above the stable limit " +
             std::to_string(lim.dt) + " s (" + sph::binding_name(lim.binding) +
             " criterion with c0 = " + std::to_string(fp.eos.c0) +
             " m/s, h = " + std::to_string(fp.h) + " m); leave it out for the adaptive step");
  dt_ = f.time_step.value_or(lim.dt);
  std::ostringstream why;
  why << std::setprecision(4) << "fluid time step "
      << (f.time_step ? "fixed at " + std::to_string(*f.time_step) + " s"
                      : "adaptive (CFL, viscous, force), initially " + std::to_string(lim.dt) +
                            " s, bound by " + sph::binding_name(lim.binding));
  if (solids_) why << "; DEM sub-cycles inside it: " << dt_reason_;
  dt_reason_ = why.str();
}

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
    const bool lattice = c.insertion.kind == Insertion::Kind::lattice;
    const int attempts = lattice ? 1 : c.insertion.max_attempts;
    for (int attempt = 0; attempt < attempts && !ok; ++attempt) {
      if (lattice) {
        // Site number inserted_ + k, x fastest.
        const double s = c.insertion.spacing;
        const Vec3 ext = c.insertion.region.size();
        const long long nx = static_cast<long long>(std::floor(ext.x() / s + 1e-9));
        const long long ny = static_cast<long long>(std::floor(ext.y() / s + 1e-9));
        const long long site = inserted_[cls] + k;
        const Vec3 idx(static_cast<double>(site % nx), static_cast<double>((site / nx) % ny),
                       static_cast<double>(site / (nx * ny)));
        pos = c.insertion.region.min + s * (idx + Vec3::Constant(0.5));
      } else {
        for (int a = 0; a < 3; ++a)
          pos[a] = c.insertion.region.min[a] + r +
                   (c.insertion.region.max[a] - c.insertion.region.min[a] - d) * u01(rng_);
      }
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
              // Lattice sites may touch (spacing = diameter): round-off is no overlap.
              const double rs = (r + p.radius[it->second]) * (lattice ? 1.0 - 1e-9 : 1.0);
              if ((p.x[it->second] - pos).squaredNorm() < rs * rs) {
                ok = false;
                break;
              }
            }
          }
      for (std::size_t w = 0; w < solids_->walls().size(); ++w) {
        if (!ok) break;
        // A lattice site may touch a wall too (the first layer on a floor at region.min).
        const double rw = r * (lattice ? 1.0 - 1e-9 : 1.0);
        const Vec3 q = solids_->wall_pose(w).to_reference(pos);
        if (solids_->walls()[w]->tree().squared_distance(q) < rw * rw) ok = false;
      }
    }
    if (!ok) break;
    p.add(next_id_++, cls, mat, r, c.density, pos, c.insertion.velocity);
    inserted_mass_[cls] += p.mass.back();
    p.force.back() = p.mass.back() * scene_.run.gravity;  // for the first half kick
    hash.emplace(key(pos), static_cast<int>(p.size() - 1));
    ++placed;
  }
  if (placed > 0) solids_->sync_sizes();
  inserted_[cls] += placed;
  return placed;
}

void Simulation::insert_due(double t) {
  if (!solids_) return;
  const double t0 = wall_now();
  for (std::size_t c = 0; c < scene_.classes.size(); ++c) {
    const ParticleClass& k = scene_.classes[c];
    long long target = 0;
    if (k.insertion.kind != Insertion::Kind::rate) {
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
      if (k.insertion.kind != Insertion::Kind::rate)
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
  if (!solids_) return;
  const double t0 = wall_now();
  SolidParticles& p = solids_->particles();
  const std::size_t n = p.size();
  // The particles' bounding box first: when it lies inside the domain and meets no removal
  // zone, nothing is removed (the usual step).
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  if (solids_summary_.valid && solids_summary_.n == n) {  // from the DEM step's last pass
    lo = solids_summary_.lo;
    hi = solids_summary_.hi;
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      lo = lo.cwiseMin(p.x[i]);
      hi = hi.cwiseMax(p.x[i]);
    }
  }
  solids_summary_.valid = false;
  bool any = n > 0 && !(domain_.contains(lo) && domain_.contains(hi));
  for (const auto& z : scene_.removal_zones)
    any = any || (n > 0 && (lo.array() <= z.box.max.array()).all() &&
                  (hi.array() >= z.box.min.array()).all());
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
        if (const auto product = scene_.removal_zones[z].product;
            product != RemovalZone::Product::none)
          product_mass_[product == RemovalZone::Product::sink ? 0 : 1][p.cls[i]] += p.mass[i];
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
  if (solids_) write_solids_part();
  if (fluid_) write_fluid_parts();
  write_wall_parts();
  series_->commit();
  write_stats_row();
  ++frame_;
  timings_.output += wall_now() - t0;
}

void Simulation::write_fluid_parts() {
  const sph::FluidParticles& f = fluid_->particles();
  const std::size_t n = f.size();
  io::PolyData d;
  d.points.reserve(3 * n);
  io::PointArray vel{"velocity", 3, {}}, prs{"pressure", 1, {}}, den{"density", 1, {}};
  io::PointArray eps{"fluid_fraction", 1, {}};
  io::IntArray ids{"id", 1, {}};
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      d.points.push_back(f.x[i][a]);
      vel.values.push_back(f.v[i][a]);
    }
    prs.values.push_back(f.p[i]);
    den.values.push_back(f.rho[i] / f.eps[i]);
    eps.values.push_back(f.eps[i]);
    ids.values.push_back(static_cast<int>(f.id[i]));
  }
  d.point_arrays = {std::move(vel), std::move(prs), std::move(den), std::move(eps)};
  d.int_arrays = {std::move(ids)};
  series_->write_part(static_cast<int>(frame_), time_, "fluid", d);
  if (!scene_.fluid->output_boundary) return;
  bool moving = false;
  for (const auto& w : walls_) moving = moving || w->moving();
  if (!moving && !boundary_file_.empty()) {
    series_->add_entry({time_, "boundary", boundary_file_});
    return;
  }
  const sph::WallParticles& w = fluid_->wall_particles();
  io::PolyData b;
  io::PointArray bp{"pressure", 1, {}}, bv{"velocity", 3, {}};
  io::IntArray bw{"wall", 1, {}};
  for (std::size_t i = 0; i < w.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      b.points.push_back(w.x[i][a]);
      bv.values.push_back(w.v_wall[i][a]);
    }
    bp.values.push_back(w.p[i]);
    bw.values.push_back(w.wall[i]);
  }
  // Fixed walls: written once (their pressure then is that of the first frame).
  if (moving) b.point_arrays = {std::move(bp), std::move(bv)};
  b.int_arrays = {std::move(bw)};
  series_->write_part(static_cast<int>(frame_), time_, "boundary", b);
  if (!moving) boundary_file_ = series_->entries().back().file;
}

void Simulation::write_solids_part() {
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
  if (coupling_) {
    // The interaction with the fluid in this very state (after insertion and removal).
    std::vector<Vec3> scratch;
    coupling_->compute_forces(p, fluid_->particles(), fluid_->wall_particles(), scratch);
    const coupling::SolidCouplingState& c = coupling_->state();
    auto vec = [&](const char* name, const std::vector<Vec3>& v) {
      io::PointArray a{name, 3, {}};
      a.values.reserve(3 * n);
      for (std::size_t i = 0; i < n; ++i)
        a.values.insert(a.values.end(), {v[i][0], v[i][1], v[i][2]});
      d.point_arrays.push_back(std::move(a));
    };
    auto sca = [&](const char* name, const std::vector<double>& v) {
      d.point_arrays.push_back(
          io::PointArray{name, 1, std::vector<double>(v.begin(), v.begin() + n)});
    };
    vec("interaction_force", c.force);
    vec("drag_force", c.drag);
    vec("pressure_gradient_force", c.pressure_force);
    vec("fluid_velocity", c.fluid_velocity);
    sca("fluid_fraction", c.eps);
    sca("reynolds_number", c.reynolds);
  }
  std::vector<std::string> names;
  for (const auto& c : scene_.classes) names.push_back(c.name);
  d.field_strings = {{"class_names", names}};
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

void Simulation::write_stats_row() {
  if (fluid_) {
    const sph::FluidParticles& f = fluid_->particles();
    double drho = 0.0;
    for (std::size_t i = 0; i < f.size(); ++i)
      drho = std::max(drho, std::abs(f.rho[i] / f.eps[i] / fluid_->params().eos.rho0 - 1.0));
    FluidStats fs;
    fs.particles = f.size();
    fs.removed = fluid_->removed();
    fs.kinetic_energy = fluid_->kinetic_energy();
    fs.max_speed = fluid_->max_speed();
    fs.max_density_deviation = drho;
    fs.time_step = dt_;
    append_fluid_row(out_dir_, time_, step_, fs, frame_ == 0);
  }
  if (!solids_) return;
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
  std::optional<analysis::SeparationState> sep;
  if (separation_) {
    sep = separation_state();
    write_partition_csv(out_dir_ + "/partition.csv", analysis::partition_curve(*separation_, *sep));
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
        mass += product_mass_[k][c];
        if (sink_class[c] == wanted) {
          right += product_mass_[k][c];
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
  append_stats_row(out_dir_, time_, names, s, frame_ == 0,
                   coupling_ ? coupling_->clamped_total() : -1, sep ? &*separation_ : nullptr,
                   sep ? &*sep : nullptr, products ? &*products : nullptr);
}

analysis::SeparationState Simulation::separation_state() const {
  const sph::FluidParticles& f = fluid_->particles();
  std::vector<double> fz(f.size());
  for (std::size_t a = 0; a < f.size(); ++a) fz[a] = f.x[a].z();
  const double level = analysis::free_surface_level(fz, water_floor_, scene_.fluid->spacing,
                                                    0.5 * (water_floor_ + water_level0_));
  const SolidParticles& p = solids_->particles();
  return analysis::evaluate_separation(*separation_, p.x, p.cls, level);
}

void Simulation::initialize(const RunOptions& options) {
  options_ = options;
  if (!options.output_directory.empty()) out_dir_ = options.output_directory;
  if (options.end_time_override > 0.0) scene_.run.end_time = options.end_time_override;
  threads_ = threads_or_default(options.threads > 0 ? options.threads : scene_.run.threads);
  if (solids_) solids_->set_threads(threads_);
  if (fluid_) fluid_->set_threads(threads_);
  if (coupling_) coupling_->set_threads(threads_);
  wall_start_ = wall_now();
  cpu_start_ = cpu_now();
  dem_batch_stop_.keep = domain_;
  dem_batch_stop_.zones.clear();
  for (const auto& z : scene_.removal_zones) dem_batch_stop_.zones.push_back(z.box);
  log_.info("case " + scene_.name + " (" + scene_.source_path + ")");
  log_.info(dt_reason_);
  if (solids_)
    log_.info("contact model: normal " + scene_.contact.normal + ", tangential " +
              scene_.contact.tangential + ", rolling " + scene_.contact.rolling);
  else
    log_.info("no solid particles: no DEM");
  if (fluid_)
    log_.info("fluid: " + fluid_summary_);
  else
    log_.info("no fluid: a dry scene");
  if (coupling_)
    log_.info("coupling: " + coupling_summary_);
  else if (fluid_ && solids_)
    log_.info("coupling: off (coupling.enabled = false): fluid and solids do not interact");
  const io::Compression comp = io::compression_from_string(scene_.output.compression);
  if (!options.restart_from.empty()) {
    read_checkpoint(options.restart_from);  // creates series_ with the earlier entries
    if (options.write_output) {
      truncate_table_after(out_dir_ + "/stats.csv", time_);
      truncate_table_after(out_dir_ + "/removed.csv", time_);
      if (fluid_) truncate_table_after(out_dir_ + "/fluid.csv", time_);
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
    if (solids_) solids_->compute_forces(dem_dt_);
    if (coupling_) {
      // Solids that start in the water displace it: the lattice keeps its spacing and each
      // fluid particle's superficial density and mass take its fluid fraction, so the water
      // starts at rest around them.
      sph::FluidParticles& fl = fluid_->particles();
      coupling_->update_fluid_fraction(solids_->particles(), fl);
      for (std::size_t a = 0; a < fl.size(); ++a) {
        fl.rho[a] *= fl.eps[a];
        fl.mass[a] *= fl.eps[a];
      }
    }
    if (fluid_) fluid_->compute(0.0);
    if (coupling_) couple_forces();
    next_output_ = 0.0;
    next_checkpoint_ = scene_.checkpoint.interval > 0 ? scene_.checkpoint.interval : 1e300;
    if (options.write_output) {
      write_frame();
      next_output_ = scene_.output.interval;
    }
  }
  set_speed_limits();
  step_at_start_ = step_;
  resident_at_start_ = resident_bytes();
  initialized_ = true;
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

void Simulation::set_speed_limits() {
  std::ostringstream why;
  why << std::setprecision(3);
  if (scene_.run.max_speed) {
    speed_limit_solids_ = speed_limit_fluid_ = *scene_.run.max_speed;
    why << "stability monitor: stops at " << *scene_.run.max_speed << " m/s (run.max_speed)";
  } else {
    // Nothing in these scenes moves much faster than free fall over the whole scene plus the
    // fastest wall surface plus the insertion speed: ten times that is a runaway.
    const double fall = std::sqrt(2.0 * scene_.run.gravity.norm() * domain_.size().norm());
    double wall = 0.0;
    for (std::size_t k = 0; k < walls_.size(); ++k) {
      const WallMotion& m = scene_.walls[k].motion;
      if (m.kind == WallMotion::Kind::rotation) {
        double rmax = 0.0;
        for (const auto& v : walls_[k]->reference_mesh().vertices)
          rmax = std::max(rmax, (v - m.center).norm());
        wall = std::max(wall, std::abs(m.omega) * rmax);
      } else if (m.kind == WallMotion::Kind::translation) {
        wall = std::max(wall, m.velocity.norm());
      }
    }
    double inserted = 0.0;
    for (const auto& c : scene_.classes) inserted = std::max(inserted, c.insertion.velocity.norm());
    speed_limit_solids_ = 10.0 * std::max(fall + wall + inserted, 1.0);
    why << "stability monitor: stops at non-finite values";
    if (solids_)
      why << ", solids faster than " << speed_limit_solids_ << " m/s (10 x (free fall " << fall
          << " + wall " << wall << " + insertion " << inserted << " m/s))";
    if (fluid_) {
      // A weakly compressible fluid moving at the speed of sound has left the model's range.
      speed_limit_fluid_ = fluid_->params().eos.c0;
      why << ", fluid faster than c0 = " << speed_limit_fluid_ << " m/s";
    }
  }
  if (solids_) solids_->set_speed_limit(speed_limit_solids_);
  speed_limit_reason_ = why.str();
  log_.info(speed_limit_reason_);
}

void Simulation::check_stability() {
  // A cheap parallel pass; the offender is looked for only when something is wrong.
  bool bad = false;
  if (solids_) {
    // The DEM step counted them already in its last pass over the particles (the same test).
    solids_summary_ = solids_->take_step_summary();
    if (solids_summary_.n != solids_->particles().size()) solids_summary_.valid = false;
  }
  if (solids_ && solids_summary_.valid) {
    bad = solids_summary_.n_bad > 0;
  } else if (solids_) {
    const SolidParticles& p = solids_->particles();
    const int n = static_cast<int>(p.size());
    const double lim2 = speed_limit_solids_ * speed_limit_solids_;
    // Without branches: a sum with a non-finite term is not finite (t - t is then NaN).
    int n_bad = 0;
#pragma omp parallel for num_threads(threads_) reduction(+ : n_bad) if (n > 2000)
    for (int i = 0; i < n; ++i) {
      const double t = p.x[i].sum() + p.v[i].sum() + p.omega[i].sum();
      n_bad += !(p.v[i].squaredNorm() <= lim2) | !(t - t == 0.0);
    }
    bad = n_bad > 0;
  }
  if (fluid_) {
    const sph::FluidParticles& p = fluid_->particles();
    const int n = static_cast<int>(p.size());
    const double lim2 = speed_limit_fluid_ * speed_limit_fluid_;
#pragma omp parallel for num_threads(threads_) reduction(|| : bad) if (n > 2000)
    for (int i = 0; i < n; ++i)
      bad = bad || !(p.v[i].squaredNorm() <= lim2) || !std::isfinite(p.x[i].sum()) ||
            !(std::isfinite(p.rho[i]) && p.rho[i] > 0.0);
    bad = bad || fluid_->first_non_finite().has_value();
  }
  if (!bad) return;

  auto vec = [](const Vec3& x) {
    std::ostringstream o;
    o << std::setprecision(5) << "(" << x[0] << ", " << x[1] << ", " << x[2] << ")";
    return o.str();
  };
  auto num = [](double v) {
    std::ostringstream o;
    o << std::setprecision(4) << v;
    return o.str();
  };
  if (solids_) {
    const SolidParticles& p = solids_->particles();
    const double lim = speed_limit_solids_;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::string who = "solid particle " + std::to_string(p.id[i]) + " (class '" +
                              scene_.classes[p.cls[i]].name + "')";
      if (!std::isfinite(p.x[i].sum()))
        stop_unstable("the position of " + who + " is not finite: " + vec(p.x[i]));
      if (!std::isfinite(p.v[i].sum()))
        stop_unstable("the velocity of " + who + " is not finite: " + vec(p.v[i]) + " at " +
                      vec(p.x[i]) + " m");
      if (!std::isfinite(p.omega[i].sum()))
        stop_unstable("the angular velocity of " + who + " is not finite: " + vec(p.omega[i]) +
                      " at " + vec(p.x[i]) + " m");
      if (p.v[i].norm() > lim)
        stop_unstable("the speed of " + who + " is " + num(p.v[i].norm()) + " m/s at " +
                      vec(p.x[i]) + " m, above the limit " + num(lim) + " m/s (run.max_speed)");
    }
  }
  if (fluid_) {
    if (const auto& nf = fluid_->first_non_finite())
      stop_unstable("the " + nf->quantity + " of fluid particle " + std::to_string(nf->id) +
                    (nf->quantity == "density" ? " became non-positive or non-finite"
                                               : " became non-finite") +
                    " in the drift (position " + vec(nf->x) + ", velocity " + vec(nf->v) +
                    ", density " + num(nf->rho) + ")");
    const sph::FluidParticles& p = fluid_->particles();
    const double lim = speed_limit_fluid_;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::string who = "fluid particle " + std::to_string(p.id[i]);
      if (!std::isfinite(p.x[i].sum()))
        stop_unstable("the position of " + who + " is not finite: " + vec(p.x[i]));
      if (!std::isfinite(p.v[i].sum()))
        stop_unstable("the velocity of " + who + " is not finite: " + vec(p.v[i]) + " at " +
                      vec(p.x[i]) + " m");
      if (!(std::isfinite(p.rho[i]) && p.rho[i] > 0.0))
        stop_unstable("the density of " + who + " is " + num(p.rho[i]) + " kg/m^3 at " +
                      vec(p.x[i]) + " m");
      if (p.v[i].norm() > lim)
        stop_unstable("the speed of " + who + " is " + num(p.v[i].norm()) + " m/s at " +
                      vec(p.x[i]) + " m, above the limit " + num(lim) +
                      " m/s (run.max_speed; default c0)");
    }
  }
}

void Simulation::stop_unstable(const std::string& what) {
  std::ostringstream m;
  m << "unstable at t = " << std::setprecision(6) << time_ << " s (step " << step_ << ", time step "
    << std::setprecision(4) << dt_ << " s): " << what;
  std::string msg = m.str();
  if (options_.write_output) {
    // The state as it is, for a look in ParaView, and a checkpoint of it beside (not instead of)
    // the interval checkpoints, which hold the last good states; a restart refuses this one.
    try {
      write_frame();
      msg += "; last frame written";
    } catch (const std::exception& e) {
      msg += std::string("; the last frame could not be written: ") + e.what();
    }
    try {
      std::ostringstream name;
      name << out_dir_ << "/checkpoints/unstable_step_" << std::setw(9) << std::setfill('0')
           << step_ << ".ckpt";
      unstable_reason_ = m.str();
      msg += ", checkpoint " + write_checkpoint(name.str());
    } catch (const std::exception& e) {
      msg += std::string("; the checkpoint could not be written: ") + e.what();
    }
    try {
      collect_timings();
      write_run_json("unstable", msg);
    } catch (const std::exception& e) {
      msg += std::string("; run.json could not be written: ") + e.what();
    }
  }
  throw InstabilityError(msg);
}

int Simulation::dem_batch_length(long long sort_interval) const {
  // Classes still being inserted: one step at a time (insert_due() looks at every step).
  for (std::size_t c = 0; c < scene_.classes.size(); ++c)
    if (inserted_[c] < scene_.classes[c].count) return 1;
  long long n = sort_interval - step_ % sort_interval;  // the next sort is at a multiple
  // The fewest steps k >= 1 after which (step_ + k) dt_ >= t, the driver's test for a due time.
  auto steps_to = [&](double t) {
    const double k0 = std::ceil(t / dt_) - static_cast<double>(step_);
    if (!(k0 < static_cast<double>(n))) return n;  // (also for an infinite t)
    long long k = std::max<long long>(1, static_cast<long long>(k0) - 1);
    while (k > 1 && (step_ + k - 1) * dt_ >= t) --k;
    while ((step_ + k) * dt_ < t) ++k;
    return k;
  };
  if (options_.write_output) n = std::min(n, steps_to(next_output_ - 0.5 * dt_));
  n = std::min(n, steps_to(next_checkpoint_ - 0.5 * dt_));
  n = std::min(n, steps_to(scene_.run.end_time - 0.5 * dt_));
  return static_cast<int>(std::max<long long>(1, n));
}

long long Simulation::advance_up_to(long long max_steps) {
  const long long step_before = step_;
  insert_due(time_);
  // Renumber particles in cell order on a fixed schedule (a restart then reproduces the order).
  constexpr long long kSortInterval = 500;
  if (solids_ && step_ % kSortInterval == 0) solids_->sort_by_cell();
  if (!fluid_) {
    // The steps until the next thing the driver does between steps (a sort, an insertion, an
    // output or checkpoint time, the end), in one parallel region; it stops early after a step
    // whose particles must be removed or are unstable.
    const int n = static_cast<int>(
        std::min<long long>(std::max<long long>(1, max_steps), dem_batch_length(kSortInterval)));
    step_ += solids_->steps(dt_, step_, n, dem_batch_stop_);
    time_ = step_ * dt_;
  } else {
    constexpr long long kFluidSortInterval = 50;
    if (step_ % kFluidSortInterval == 0) fluid_->sort_by_cell();
    const FluidSettings& f = *scene_.fluid;
    if (f.time_step) {
      dt_ = *f.time_step;
      ++timings_.bound_fixed;
    } else {
      const sph::TimeStepLimits lim = fluid_->stable_time_step();
      dt_ = lim.dt;
      switch (lim.binding) {
        case sph::TimeStepLimits::Binding::cfl:
          ++timings_.bound_cfl;
          break;
        case sph::TimeStepLimits::Binding::viscous:
          ++timings_.bound_viscous;
          break;
        case sph::TimeStepLimits::Binding::force:
          ++timings_.bound_force;
          break;
      }
    }
    const double t_new = time_ + dt_;
    if (coupling_) couple_forces();
    if (solids_) {
      // The DEM sub-cycles inside the fluid step with its own (smaller) step.
      const long long n =
          std::max<long long>(1, static_cast<long long>(std::ceil(dt_ / dem_dt_ - 1e-9)));
      const double h = dt_ / n;
      for (long long k = 1; k <= n; ++k) solids_->step(h, time_ + k * h);
      timings_.dem_substeps += n;
    }
    if (coupling_) {
      // The fluid fraction at the new positions of both phases, before the fluid's forces.
      fluid_->step(dt_, t_new, [&] {
        coupling_->update_fluid_fraction(solids_->particles(), fluid_->particles());
      });
    } else {
      fluid_->step(dt_, t_new);
    }
    ++step_;
    time_ = t_new;
  }
  check_stability();
  apply_removal();
  if (options_.write_output && time_ >= next_output_ - 0.5 * dt_) {
    write_frame();
    next_output_ = frame_ * scene_.output.interval;
  }
  if (time_ >= next_checkpoint_ - 0.5 * dt_) {
    // The next one first: the checkpoint stores it, so a restart does not write this one again.
    next_checkpoint_ += scene_.checkpoint.interval;
    if (options_.write_output) write_checkpoint();
  }
  return step_ - step_before;
}

void Simulation::finish() {
  collect_timings();
  if (fluid_) {
    std::ostringstream m;
    m << "fluid steps bound by: cfl " << timings_.bound_cfl << ", viscous "
      << timings_.bound_viscous << ", force " << timings_.bound_force << ", fixed "
      << timings_.bound_fixed
      << "; fluid particles removed (left the domain): " << fluid_->removed()
      << "; put back on the water side of a wall: " << fluid_->pushed_back();
    log_.info(m.str());
  }
  if (options_.write_output) write_run_json("finished");
}

RunStatus Simulation::run(const RunOptions& options) {
  initialize(options);
  const double end = scene_.run.end_time;
  double last_report = wall_now();
  const double run_start = last_report;
  while (time_ < end - 0.5 * dt_) {
    advance_up_to(kMaxBatch);
    if (options.stop && options.stop->load()) {
      const std::string path = write_checkpoint();
      log_.info("stopped at t = " + std::to_string(time_) + " s; checkpoint " + path);
      collect_timings();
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
        pr.particles =
            (solids_ ? solids_->particles().size() : 0) + (fluid_ ? fluid_->particles().size() : 0);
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
  w.put_string(unstable_reason_);  // empty but for the state the stability monitor stopped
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
  w.put_vector(inserted_mass_);
  w.put_vector(product_mass_[0]);
  w.put_vector(product_mass_[1]);
  w.put(product_mass_last_row_[0]);
  w.put(product_mass_last_row_[1]);
  w.put(last_row_time_);
  w.put<std::uint8_t>(solids_ ? 1 : 0);
  if (solids_) {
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
  }
  w.put<std::uint8_t>(fluid_ ? 1 : 0);
  if (fluid_) {
    const sph::FluidParticles& f = fluid_->particles();
    w.put_vector(f.id);
    w.put_vector(f.x);
    w.put_vector(f.v);
    w.put_vector(f.a);
    w.put_vector(f.rho);
    w.put_vector(f.drho);
    w.put_vector(f.mass);
    w.put_vector(f.eps);
    w.put_vector(f.a_p);
    w.put_vector(fluid_->wall_particles().wet);
    w.put(fluid_->removed());
    w.put(fluid_->pushed_back());
    w.put(fluid_->next_id());
    const auto d = fluid_->step_diagnostics();
    w.put(d[0]);
    w.put(d[1]);
    w.put(d[2]);
    w.put(timings_.bound_cfl);
    w.put(timings_.bound_viscous);
    w.put(timings_.bound_force);
    w.put(timings_.bound_fixed);
  }
  w.put<std::uint8_t>(coupling_ ? 1 : 0);
  if (coupling_) w.put(coupling_->clamped_total());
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
  if (!path_in.empty()) return path;
  last_checkpoint_step_ = step_;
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
  const std::string unstable = r.get_string();
  if (!unstable.empty())
    throw Error(
        "this checkpoint holds the state in which the run went unstable (" + unstable +
        "); it is for a look, not for a restart: continue from an interval checkpoint written "
        "before it (checkpoints/step_*.ckpt), e.g. with a smaller time step");
  if (checksum != scene_.checksum)
    log_.warn(
        "the case file or its profile changed since the checkpoint was written (checksum " +
        checksum + " -> " + scene_.checksum +
        (scene_.profile.empty() ? std::string(", no profile") : ", profile " + scene_.profile) +
        "); continuing with the new settings");
  time_ = r.get<double>();
  step_ = r.get<long long>();
  frame_ = r.get<long long>();
  const double dt = r.get<double>();
  if (fluid_) dt_ = dt;
  if (!fluid_ && dt != dt_)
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
  inserted_mass_ = r.get_vector<double>();
  product_mass_[0] = r.get_vector<double>();
  product_mass_[1] = r.get_vector<double>();
  product_mass_last_row_[0] = r.get<double>();
  product_mass_last_row_[1] = r.get<double>();
  last_row_time_ = r.get<double>();
  if (inserted_.size() != scene_.classes.size() || inserted_mass_.size() != scene_.classes.size() ||
      product_mass_[0].size() != scene_.classes.size())
    throw Error(path + ": checkpoint has a different number of particle classes than the case");
  if ((r.get<std::uint8_t>() != 0) != (solids_ != nullptr))
    throw Error(path + ": the checkpoint and the case differ in having solid particles");
  if (solids_) {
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
    p.f_ext.assign(np, Vec3::Zero());  // the coupling sets it before the next step
    if (p.cls.size() != np || p.material.size() != np || p.radius.size() != np ||
        p.mass.size() != np || p.inv_mass.size() != np || p.inv_inertia.size() != np ||
        p.x.size() != np || p.v.size() != np || p.omega.size() != np || p.force.size() != np ||
        p.torque.size() != np || p.contacts.size() != np || retry_step_.size() != inserted_.size())
      throw Error("inconsistent particle arrays (corrupt checkpoint)");
    for (std::size_t i = 0; i < np; ++i)
      if (p.cls[i] < 0 || p.cls[i] >= static_cast<int>(scene_.classes.size()) ||
          p.material[i] < 0 || p.material[i] >= static_cast<int>(scene_.materials.size()))
        throw Error("particle " + std::to_string(p.id[i]) +
                    " refers to a class or material the case does not define");
    const auto history = r.get_vector<SolidSystem::PairHistory>();
    auto slots = r.get_vector<SolidSystem::WallSlot>();
    solids_->sync_sizes();
    if (slots.size() != solids_->wall_slots().size())
      throw Error(path + ": checkpoint has a different set of walls than the case");
    solids_->wall_slots() = std::move(slots);
    solids_->set_pair_history(history);
  }
  if ((r.get<std::uint8_t>() != 0) != (fluid_ != nullptr))
    throw Error(path + ": the checkpoint and the case differ in having a fluid");
  if (fluid_) {
    sph::FluidParticles& f = fluid_->particles();
    f.id = r.get_vector<std::uint64_t>();
    f.x = r.get_vector<Vec3>();
    f.v = r.get_vector<Vec3>();
    f.a = r.get_vector<Vec3>();
    f.rho = r.get_vector<double>();
    f.drho = r.get_vector<double>();
    f.mass = r.get_vector<double>();
    f.eps = r.get_vector<double>();
    const std::vector<Vec3> r_ap = r.get_vector<Vec3>();
    f.a_p = r_ap;
    const std::vector<double> wet = r.get_vector<double>();
    const std::size_t n = f.id.size();
    if (f.x.size() != n || f.v.size() != n || f.a.size() != n || f.rho.size() != n ||
        f.drho.size() != n || f.mass.size() != n || f.eps.size() != n)
      throw Error("inconsistent fluid arrays (corrupt checkpoint)");
    f.p.assign(n, 0.0);
    fluid_->set_removed(r.get<long long>());
    fluid_->set_pushed_back(r.get<long long>());
    fluid_->set_next_id(r.get<std::uint64_t>());
    std::array<double, 3> d;
    for (double& v : d) v = r.get<double>();
    fluid_->set_step_diagnostics(d);
    timings_.bound_cfl = r.get<long long>();
    timings_.bound_viscous = r.get<long long>();
    timings_.bound_force = r.get<long long>();
    timings_.bound_fixed = r.get<long long>();
    fluid_->refresh_after_restart(time_);
    // What the coupling reads from the last evaluation, which saw the predicted state.
    if (f.a_p.size() != n || wet.size() != fluid_->wall_particles().size())
      throw Error("inconsistent fluid arrays (corrupt checkpoint)");
    f.a_p = r_ap;
    fluid_->set_wall_wet(wet);
  }
  if ((r.get<std::uint8_t>() != 0) != (coupling_ != nullptr))
    throw Error(path + ": the checkpoint and the case differ in coupling fluid and solids");
  if (coupling_) coupling_->set_clamped_total(r.get<long long>());
  if (solids_) solids_->set_wall_time(time_);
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

void Simulation::write_run_json(const std::string& status, const std::string& error) const {
  RunReport rep;
  rep.status = status;
  rep.error = error;
  rep.case_name = scene_.name;
  rep.case_file = scene_.source_path;
  rep.checksum = scene_.checksum;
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
    for (auto [on, name] : {std::pair{cp.drag_force, "drag"},
                            std::pair{cp.pressure_gradient_force, "pressure_gradient"},
                            std::pair{cp.back_reaction, "back_reaction"},
                            std::pair{cp.mean_pressure_gradient, "mean_pressure_gradient"}})
      if (on) terms += (terms.empty() ? "" : ",") + std::string(name);
    rep.coupling_terms = terms;
    rep.averaging_length = cp.h_c;
    rep.min_fluid_fraction = cp.min_fluid_fraction;
    rep.lowest_fluid_fraction = coupling_->min_fluid_fraction_seen();
    rep.fluid_fraction_clamps = coupling_->clamped_total();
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
    rep.separation_final = separation_state();
    rep.partition = analysis::partition_curve(*separation_, rep.separation_final);
  }
  io::write_file_atomically(out_dir_ + "/run.json", run_json(rep));
}

}  // namespace wetsep
