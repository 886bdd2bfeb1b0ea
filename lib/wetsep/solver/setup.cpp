// The setup of a run (docs/architecture.md): the walls, the systems the scene needs, the time
// step, the fluid filled in (sph/fill.hpp) with its wall particles, the coupling.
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
#include <unordered_map>

#include "wetsep/core/error.hpp"
#include "wetsep/coupling/coupling.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/import/mesh_union.hpp"
#include "wetsep/geometry/wall_sampling.hpp"
#include "wetsep/io/vtk_series.hpp"  // (the constructor may destroy the series on a throw)
#include "wetsep/models/contact.hpp"
#include "wetsep/models/diffusion.hpp"
#include "wetsep/models/kernels.hpp"
#include "wetsep/solver/fluid_parts.hpp"
#include "wetsep/solver/run_support.hpp"
#include "wetsep/solver/solid_parts.hpp"
#include "wetsep/sph/fill.hpp"
#include "wetsep/sph/fluid_system.hpp"
#include "wetsep/sph/probes.hpp"

namespace wetsep {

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
                                                  water_level0_, ss.height, dmax, ss.criterion,
                                                  up_of(scene_.run));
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
    if (w.weld_tolerance > 0.0) weld_vertices(mesh, w.weld_tolerance / w.scale);
    MeshCheck check = check_and_repair(mesh, true);
    const bool for_fluid = scene_.fluid.has_value();
    if (for_fluid && check.self_intersections > 0) {
      // Closed bodies that cross (a shell and its lifters as solids of their own): their union.
      const BodyWater water = w.fluid_side == Wall::FluidSide::inside    ? BodyWater::inside
                              : w.fluid_side == Wall::FluidSide::outside ? BodyWater::outside
                                                                         : BodyWater::normals;
      BodyMerge m;
      try {
        m = merge_crossing_bodies(mesh, water);
      } catch (const Error& e) {
        fail(e.what());
      }
      if (!m.problem.empty()) fail(m.problem);
      if (m.merged) {
        log_.info("wall '" + w.name + "' (" + w.mesh_path +
                  "): " + std::to_string(m.crossing_bodies) + " of its " +
                  std::to_string(m.bodies) + " bodies cross (" + std::to_string(m.crossing_pairs) +
                  " pairs of triangles): merged into their union for the fluid, " +
                  std::to_string(m.triangles_after) + " triangles");
        check = check_and_repair(mesh, true);
      }
    }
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
  // The time scale of the normal law's contacts (NormalLaws' time_scale: the Rayleigh time for
  // Hertz), the smallest over the particle classes: the smallest, lightest, stiffest one.
  double t_ray = 1e300;
  std::string which, ref_name;
  const int law = piece_index(NormalLaws{}, scene_.contact.normal);
  if (law < 0) throw Error("unknown normal contact law '" + scene_.contact.normal + "'");
  with_piece(NormalLaws{}, law, [&](auto piece) {
    using Normal = typename decltype(piece)::type;
    ref_name = Normal::time_scale_name;
    for (const auto& c : scene_.classes) {
      const Material& m = scene_.materials[scene_.material_index(c.material)];
      const double t = Normal::time_scale({0.5 * min_diameter(c.size), c.density, m.young_modulus,
                                           m.poisson_ratio, scene_.contact.linear_stiffness});
      if (t < t_ray) {
        t_ray = t;
        which = c.name;
      }
    }
  });
  std::ostringstream why;
  why << std::setprecision(4);
  // The stable limit: half the Rayleigh time. The paper's 1000 spheres dropped into the tank
  // (cases/dry_drop.toml) settle to rest at 0.7 t_R and blow up at 1.0 t_R (the stability
  // monitor stops them at 0.15 s, tests/validation/test_time_step_limits.cpp).
  constexpr double kStableFraction = kMaxRayleighFraction;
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
                " of the " + ref_name +
                ": contacts in dense packings may be unstable (0.1-0.3 is safe)");
    why << "time step " << dt_ << " s given in the case (" << dt_ / t_ray << " of the " << ref_name
        << " " << t_ray << " s of class '" << which << "')";
  } else {
    dt_ = scene_.run.rayleigh_fraction * t_ray;
    if (scene_.run.rayleigh_fraction > 0.35)
      log_.warn("rayleigh_fraction " + std::to_string(scene_.run.rayleigh_fraction) +
                ": contacts in dense packings may be unstable (0.1-0.3 is safe)");
    why << "time step " << dt_ << " s = " << scene_.run.rayleigh_fraction << " x " << ref_name
        << " " << t_ray << " s of class '" << which << "'";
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
  cp.undisturbed = c.undisturbed;
  cp.rho_f = f.density;
  cp.mu = f.viscosity;
  cp.wall_volume = f.spacing * f.spacing * f.spacing;
  if (c.free_surface == "submerged") {
    cp.surface_h = fp.h;
    log_.warn(
        "coupling.free_surface = \"submerged\" is experimental: right for a float at rest (the "
        "Archimedes depth), but many spheres entering the water at once churn it (a feed of 1000 "
        "spheres: fastest water 1.3-1.8 m/s, density off by up to 20 %; docs/models.md, \"At the "
        "free surface\")");
  }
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
  add(cp.undisturbed, "drag without the sphere's own share (undisturbed)");
  add(cp.mean_pressure_gradient, "mean pressure gradient (mixture weight)");
  if (terms.empty()) terms = "none (fluid fraction only)";
  terms += cp.surface_h > 0.0 ? "; at the free surface: the submerged share"
                              : "; at the free surface: faded by the completeness";
  m << "terms: " << terms << "; averaging length h_c = " << cp.h_c << " m (" << cp.h_c / dmax
    << " d, " << cp.h_c / fp.h << " h), eps of an isolated particle " << eps_self
    << ", eps clamped at " << cp.min_fluid_fraction
    << "; DEM sub-cycles with the interaction force held fixed over each fluid step";
  coupling_summary_ = m.str();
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
  fp.diffusion = f.density_diffusion;
  fp.delta = f.diffusion_delta;
  fp.alpha = f.artificial_viscosity;
  fp.wall_artificial_viscosity =
      f.wall_artificial_viscosity == "free_slip" ? sph::FluidParams::WallViscosity::free_slip
      : f.wall_artificial_viscosity == "none"    ? sph::FluidParams::WallViscosity::none
                                                 : sph::FluidParams::WallViscosity::no_slip;
  // With coupled solids the fluid fraction varies across one kernel: the volume form of the
  // pressure term keeps the hydrostatic balance there (docs/models.md).
  if (!scene_.classes.empty() && scene_.coupling.enabled)
    fp.pressure_form = sph::FluidParams::PressureForm::volume;
  const double support = sph::kernel(f.kernel).support * fp.h;

  // Fill regions: lattice points, their level, on the fluid side of the walls.
  std::vector<std::string> wall_names;
  for (const auto& w : scene_.walls) wall_names.push_back(w.name);
  const UpAxis up = up_of(scene_.run);
  const sph::LatticeFill filled =
      sph::fill_regions(f.fills, file, walls_, wall_names, dx, domain_, scene_.run.periodic, up);
  const double zmin = filled.floor, zmax = filled.top;
  const Vec3 lattice_origin = filled.origin;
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
  // A column periodic along up has no free surface to hang from: it starts at uniform density
  // (with solids, a mean pressure gradient may carry its weight).
  const double gz = scene_.run.periodic[up.axis] ? 0.0 : std::max(0.0, -up.along(g));
  for (const sph::FilledRegion& fl : filled.regions) {
    const sph::FluidFill hydrostatic = sph::hydrostatic_fill(fl, dx, fp.eos, gz, up);
    fluid_->add_particles(hydrostatic.x, hydrostatic.density, hydrostatic.mass);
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
  if (fp.diffusion != sph::NoDiffusion::name) log << " (delta " << fp.delta << ")";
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

}  // namespace wetsep
