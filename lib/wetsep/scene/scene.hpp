// A case file turned into typed data. Built by load_case() (case_file.cpp), read by the solver.
// Every field here has a key in the case-file schema (schema.cpp) with its documentation.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "wetsep/core/types.hpp"
#include "wetsep/core/up.hpp"

namespace wetsep {

// Where a value came from in the case file, so later checks can name file:line:column and key.
struct SourceRef {
  std::string file;
  int line = 0;
  int column = 0;
  std::string key;
};

struct Material {
  std::string name;
  double young_modulus = 1.0e7;  // Pa
  double poisson_ratio = 0.3;
  double restitution = 0.5;       // normal coefficient of restitution, 0 < e <= 1
  double friction = 0.5;          // Coulomb sliding friction coefficient
  double rolling_friction = 0.0;  // rolling resistance coefficient (dimensionless)
  SourceRef where;
};

// Optional per-pair override of the mixed contact parameters.
struct PairOverride {
  std::string material_a, material_b;
  std::optional<double> restitution, friction, rolling_friction;
  SourceRef where;
};

struct SizeDistribution {
  enum class Kind { fixed, uniform, normal, lognormal };
  Kind kind = Kind::fixed;
  double diameter = 0.0;        // fixed
  double min = 0.0, max = 0.0;  // uniform range; truncation bounds for normal / lognormal
  double mean = 0.0,
         std_dev = 0.0;  // normal: of d; lognormal: of ln d is derived from mean/std of d

  double min_diameter() const { return kind == Kind::fixed ? diameter : min; }
  double max_diameter() const { return kind == Kind::fixed ? diameter : max; }
};

struct Insertion {
  enum class Kind { at_start, rate, lattice };
  Kind kind = Kind::at_start;
  double spacing = 0.0;  // lattice: distance between neighbouring particle centres
  Box region;
  double start = 0.0;            // s, rate insertion window
  double end = 0.0;              // s
  double rate = 0.0;             // particles per second (rate insertion)
  Vec3 velocity = Vec3::Zero();  // initial velocity of inserted particles
  int max_attempts = 1000;       // placement attempts per particle before giving up
};

struct ParticleClass {
  std::string name;
  double density = 0.0;  // kg/m^3
  SizeDistribution size;
  std::string material;  // name of a Material
  int count = 0;
  Insertion insertion;
  bool rigid = false;  // the class moves as one rigid body without rotation (a porous block)
  SourceRef where;
};

struct WallMotion {
  enum class Kind { fixed, rotation, translation };
  Kind kind = Kind::fixed;
  Vec3 axis = Vec3::UnitY();     // rotation axis (normalised by the parser)
  Vec3 center = Vec3::Zero();    // a point on the axis
  double omega = 0.0;            // rad/s, positive = right-handed about axis (rpm converted)
  double ramp_time = 0.0;        // s, linear ramp of omega (or velocity) from 0
  Vec3 velocity = Vec3::Zero();  // translation velocity, m/s
};

struct Wall {
  std::string name;
  std::string mesh;             // path as written in the case file
  std::string mesh_path;        // resolved against the case file's directory; checked to exist
  SourceRef mesh_where;         // the `mesh` key, for errors found when the mesh is read
  double scale = 1.0;           // applied first (0.001 for millimetres; `units = "mm"` sets it)
  std::string part;             // one named part of the file; "" = all parts as one surface
  double tolerance = 0.0;       // STEP / IGES tessellation tolerance, m; 0 = automatic
  double weld_tolerance = 0.0;  // m, in the file's units after `scale`: vertices merged; 0 = exact
  enum class FluidSide { normals, inside, outside };
  FluidSide fluid_side = FluidSide::normals;
  bool check_scale = true;
  Vec3 rotate_axis = Vec3::UnitZ();
  double rotate_angle = 0.0;      // rad (the file gives degrees: `rotate_deg`)
  Vec3 translate = Vec3::Zero();  // applied after scale and rotation
  std::string material;
  WallMotion motion;
  bool output = true;
  SourceRef where;
};

struct RemovalZone {
  std::string name;
  Box box;
  // The product the zone collects (a discharge chute: sink; an overflow or skimmer: float); the
  // products' mass flow, purity and recovery go in stats.csv. none: only counted in removed.csv.
  enum class Product { none, sink, float_product };
  Product product = Product::none;
  SourceRef where;
};

// A probe of the water (probes.csv; sph/probes.hpp): its height on the line up from `position`,
// or its pressure at `position`.
struct Probe {
  std::string name;
  enum class Kind { height, pressure };
  Kind kind = Kind::height;
  Vec3 position = Vec3::Zero();
  SourceRef where;
};

struct ContactModel {
  std::string normal = "hertz";                   // hertz | linear
  std::string tangential = "mindlin";             // mindlin | linear | none
  std::string rolling = "none";                   // none | constant_torque
  double linear_stiffness = 0.0;                  // N/m, normal spring of the linear model
  double tangential_stiffness_ratio = 2.0 / 7.0;  // k_t/k_n of the linear model
  bool clip_attractive = true;  // total normal force >= 0; damping calibrated for it
};

// Water as weakly compressible SPH ([fluid] and [[fluid.fill]] in the case file).
struct FluidFillRegion {
  enum class Kind { box, wall };
  Kind kind = Kind::box;
  Box box;                      // Kind::box
  std::string wall;             // Kind::wall: fill the fluid side of this wall mesh
  std::optional<double> level;  // water level (height along up); default: the box's / wall's top
  SourceRef where;
};

struct FluidSettings {
  double density = 1000.0;       // kg/m^3, reference density rho0
  double viscosity = 1e-3;       // Pa s, dynamic
  double spacing = 0.0;          // m, lattice spacing dx
  double smoothing_ratio = 1.7;  // h / dx
  std::string kernel = "wendland_c2";
  double gamma = 7.0;                  // Tait exponent
  std::optional<double> sound_speed;   // m/s; default: factor x max_velocity
  std::optional<double> max_velocity;  // m/s; default: free fall over the fluid height
  double sound_speed_factor = 10.0;
  std::optional<double> time_step;  // s; default: adaptive
  SourceRef time_step_where;
  double time_step_factor = 1.0;           // multiplies the adaptive step
  std::string density_diffusion = "none";  // none | molteni_colagrossi | fourtakas
  double diffusion_delta = 0.1;
  double artificial_viscosity = 0.0;                  // Monaghan alpha; 0 = off
  std::string wall_artificial_viscosity = "no_slip";  // no_slip | free_slip | none
  std::string boundary = "adami";
  int boundary_layers = 0;  // 0 = enough for the kernel support
  bool output_boundary = false;
  std::vector<FluidFillRegion> fills;
  SourceRef where;
};

// The fluid-solid coupling (used when a case has both fluid and solid particles).
struct CouplingSettings {
  bool enabled = true;
  std::string drag = "di_felice";
  std::optional<double> averaging_length;  // m; default max(h, 3 d_max)
  double min_fluid_fraction = 0.35;
  bool drag_force = true, pressure_gradient_force = true, back_reaction = true;
  bool undisturbed = false;  // the drag without the sphere's own share of eps and of the flux
  std::string mean_pressure_gradient = "none";  // none | mixture_weight
  std::string free_surface = "completeness";    // completeness | submerged
  SourceRef where;
};

// How a float-sink run is measured (cases with fluid and solids; [separation]).
struct SeparationSettings {
  std::optional<double> height;  // m, along up; default: the middle of the water
  double criterion = 0.95;       // fraction of each class on its side for "separated"
  SourceRef where;
};

// The largest DEM time step accepted, as a fraction of the Rayleigh time (run.time_step,
// run.rayleigh_fraction): the paper's 1000 spheres dropped into the tank settle to rest at 0.7
// of it and blow up at 1.0 (docs/models.md).
inline constexpr double kMaxRayleighFraction = 0.5;

struct RunSettings {
  double end_time = 1.0;            // s
  std::optional<double> time_step;  // s; default: rayleigh_fraction * Rayleigh time
  SourceRef time_step_where;        // where time_step is written (for stability errors)
  double rayleigh_fraction = 0.2;
  std::optional<double> max_speed;  // m/s; the stability monitor's limit (default: derived)
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);
  std::optional<UpAxis> up;  // run.up; default: the axis nearest -gravity (up_of())
  std::uint64_t seed = 1;
  int threads = 0;               // 0 = OpenMP default
  double rebalance_above = 1.1;  // runs across ranks: the time imbalance that remakes the boxes
  std::optional<Box> domain;     // particles leaving it are removed; default: walls' box + margin
  std::array<bool, 3> periodic{false, false, false};  // periodic axes (need `domain`)
  SourceRef periodic_where;
};

// Up for this run: run.up as given, else the coordinate axis nearest -gravity
// (core/up.hpp).
inline UpAxis up_of(const RunSettings& run) {
  return run.up ? *run.up : up_from_gravity(run.gravity);
}

struct OutputSettings {
  std::string directory;   // as given, relative to the working directory; default out/<case name>
  double interval = 0.01;  // s
  std::string compression = "lz4";  // none | lz4 | zlib
  bool walls = true;
  double probe_interval = 0.01;  // s: between the rows of probes.csv (default: `interval`)
};

struct CheckpointSettings {
  double interval = 0.0;  // s, 0 = only on SIGINT/SIGTERM and at the end
  int keep = 2;           // how many interval checkpoints to keep
};

struct Scene {
  std::string name;         // case name (file stem unless [case] name is given)
  std::string description;  // [case] description, free text
  std::string source_path;  // the case file
  std::string checksum;     // FNV-1a 64 of the case file's bytes (and the profile), hex
  std::string profile;      // the [profiles.<name>] applied over the file, "" = none
  RunSettings run;
  ContactModel contact;
  std::vector<Material> materials;
  std::vector<PairOverride> pairs;
  std::vector<ParticleClass> classes;
  std::optional<FluidSettings> fluid;
  CouplingSettings coupling;
  SeparationSettings separation;
  std::vector<Wall> walls;
  std::vector<RemovalZone> removal_zones;
  std::vector<Probe> probes;
  OutputSettings output;
  CheckpointSettings checkpoint;

  int material_index(const std::string& name) const {
    for (std::size_t i = 0; i < materials.size(); ++i)
      if (materials[i].name == name) return static_cast<int>(i);
    return -1;
  }
};

}  // namespace wetsep
