// The case-file schema: every key of a case file, in documentation order. To add a key, add a row
// here (the reader rejects keys that have no row), read it in case_file.cpp, and regenerate
// docs/case_reference.md (the unit test unit_test_scene_case_file says how).
#include "wetsep/scene/schema.hpp"

#include "wetsep/scene/scene.hpp"

#include "wetsep/models/contact.hpp"
#include "wetsep/models/diffusion.hpp"
#include "wetsep/models/drag.hpp"
#include "wetsep/models/kernels.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace wetsep::schema {

namespace {

// The names of the drag laws' registry (models/drag.hpp), in its order.
std::vector<std::string> drag_law_names() {
  std::vector<std::string> names;
  for (const auto& d : coupling::drag_law_registry()) names.push_back(d.name);
  return names;
}

// Fluent rows: b.key("run.end_time", Type::floating, "...").req().gt(0).unit("s");
class Builder {
 public:
  Builder& key(std::string path, Type type, std::string doc) {
    Key k;
    k.path = std::move(path);
    k.type = type;
    k.doc = std::move(doc);
    keys_.push_back(std::move(k));
    return *this;
  }
  Builder& req() {
    return set([](Key& k) { k.required = true; });
  }
  Builder& def(Value v) {
    return set([&](Key& k) { k.default_value = std::move(v); });
  }
  Builder& note(std::string s) {
    return set([&](Key& k) { k.default_note = std::move(s); });
  }
  Builder& gt(double v) {
    return set([&](Key& k) { k.lower = Bound{v, false}; });
  }
  Builder& ge(double v) {
    return set([&](Key& k) { k.lower = Bound{v, true}; });
  }
  Builder& lt(double v) {
    return set([&](Key& k) { k.upper = Bound{v, false}; });
  }
  Builder& le(double v) {
    return set([&](Key& k) { k.upper = Bound{v, true}; });
  }
  Builder& one_of(std::vector<std::string> c) {
    return set([&](Key& k) { k.choices = std::move(c); });
  }
  Builder& rule(StringRule r) {
    return set([&](Key& k) { k.rule = r; });
  }
  Builder& unit(std::string u) {
    return set([&](Key& k) { k.unit = std::move(u); });
  }
  Builder& notes(std::string n) {
    return set([&](Key& k) { k.notes = std::move(n); });
  }
  std::vector<Key> take() { return std::move(keys_); }

 private:
  template <class Fn>
  Builder& set(Fn&& f) {
    f(keys_.back());
    return *this;
  }
  std::vector<Key> keys_;
};

using V3 = std::array<double, 3>;
constexpr Type F = Type::floating, I = Type::integer, S = Type::string, B = Type::boolean,
               V = Type::vec3, P = Type::string_pair, T = Type::table, A = Type::table_array;

std::vector<Key> build_schema() {
  Builder b;
  // ---------------------------------------------------------------- top level
  b.key("case", T, "Name and description of the case.");
  b.key("run", T, "Time span, time step, gravity, up axis, random seed, threads, domain.").req();
  b.key("contact", T, "Choice of the DEM contact laws.");
  b.key("materials", A, "Materials, referred to by name from classes, walls and pairs.");
  b.key("pairs", A, "Per-pair overrides of the mixed contact parameters.");
  b.key("solids", T, "Solid particles.");
  b.key("fluid", T, "Water as weakly compressible SPH; a case without it has no fluid.");
  b.key("coupling", T,
        "The two-way fluid-solid coupling of a case with fluid and solids (on by default).");
  b.key("separation", T,
        "How a float-sink run is measured: separating height and criterion (stats.csv, "
        "partition.csv, run.json).");
  b.key("profiles", T,
        "Named variants of the case (`wetsep run CASE --profile NAME`): each `[profiles.NAME]` "
        "table is laid over the file's own tables key by key before it is read; a value there "
        "replaces the file's, except that an array of tables as long as the file's (e.g. "
        "`[[profiles.NAME.walls]]`) is laid over it entry by entry.");
  b.key("walls", A, "Wall meshes, their placement and prescribed motion.");
  b.key("removal", A, "Zones that remove the particles entering them.");
  b.key("probes", A,
        "Probes of the water, sampled every `output.probe_interval` into probes.csv: its height "
        "on a line up from a point, or its pressure at a point.");
  b.key("output", T, "What is written, where, and how often.");
  b.key("checkpoint", T, "Restart checkpoints.");

  // ---------------------------------------------------------------- [case]
  b.key("case.name", S, "Case name: names the output directory and files.")
      .rule(StringRule::name)
      .note("the case file's stem");
  b.key("case.description", S, "Free text describing the case.").def(std::string());

  // ---------------------------------------------------------------- [run]
  b.key("run.end_time", F, "Simulated time at which the run stops.").req().gt(0).unit("s");
  b.key("run.time_step", F,
        "Fixed time step, at most half the Rayleigh time; give either this or "
        "`rayleigh_fraction`.")
      .gt(0)
      .unit("s")
      .note("`rayleigh_fraction` x Rayleigh time");
  b.key("run.rayleigh_fraction", F,
        "Time step as a fraction of the Rayleigh time of the smallest particle (when "
        "`time_step` is not given); at most 0.5, the stable limit.")
      .def(0.2)
      .gt(0)
      .le(kMaxRayleighFraction);
  b.key("run.max_speed", F,
        "Speed at which the stability monitor stops the run (any particle): exit 3, a last frame "
        "and a checkpoint (docs/output.md).")
      .gt(0)
      .unit("m/s")
      .note(
          "solids: 10 x (free fall over the scene + fastest wall + insertion speed); fluid: "
          "the speed of sound c0");
  b.key("run.gravity", V, "Gravitational acceleration.").def(V3{0.0, 0.0, -9.81}).unit("m/s^2");
  b.key("run.up", S,
        "The axis heights are measured along: stats.csv's heights, the free surface, "
        "`separation.height`, `fluid.fill[].level`, the layout of fill and insertion regions, "
        "the render's views. `y` or `+y`: y points up; `-z`: z points down.")
      .one_of({"x", "y", "z", "+x", "+y", "+z", "-x", "-y", "-z"})
      .note(
          "-gravity's axis (gravity [0, -9.81, 0]: +y); a tilted gravity: the axis of its "
          "largest component; none: +z");
  b.key("run.seed", I, "Seed of the random numbers (insertion positions, sampled diameters).")
      .def(std::int64_t{1})
      .ge(0);
  b.key("run.threads", I,
        "OpenMP threads; 0 = the OpenMP default (`OMP_NUM_THREADS` or all cores).")
      .def(std::int64_t{0})
      .ge(0);
  b.key("run.rebalance_above", F,
        "Runs across ranks: the boxes of the ranks are made anew (looked at every 1000 steps) "
        "where the slowest rank's measured step time exceeds the mean by this factor and its "
        "particles the mean by 5 %; 1 = wherever the particle counts are out of balance.")
      .def(1.1)
      .ge(1.0);
  b.key("run.domain", T, "Simulation box; particles leaving it are removed.")
      .note("bounding box of the walls plus a margin")
      .notes(
          "The simulation box. Particles whose centre leaves it are removed. Insertion regions "
          "must lie inside it.");
  b.key("run.periodic", S,
        "Periodic axes of `domain` (fluid and solids leaving one side enter at the other); "
        "each periodic extent must hold at least 3 interaction radii.")
      .def(std::string("none"))
      .one_of({"none", "x", "y", "z", "xy", "xz", "yz", "xyz"});
  b.key("run.domain.min", V, "Lower corner.").req().unit("m");
  b.key("run.domain.max", V, "Upper corner; greater than `min` in every component.")
      .req()
      .unit("m");

  // ---------------------------------------------------------------- [contact]
  b.key("contact.normal", S,
        "Normal force law: Hertz (from `young_modulus`, `poisson_ratio`) or a linear spring.")
      .def(std::string(HertzTsuji::name))
      .one_of(piece_names(NormalLaws{}));
  b.key("contact.tangential", S,
        "Tangential force law, limited by Coulomb friction; `none` = frictionless.")
      .def(std::string(Mindlin::name))
      .one_of(piece_names(TangentialLaws{}));
  b.key("contact.rolling", S,
        "Rolling resistance: none, or a constant torque `rolling_friction` x R x F_n.")
      .def(std::string(NoRolling::name))
      .one_of(piece_names(RollingLaws{}));
  b.key("contact.linear_stiffness", F,
        "Normal spring stiffness k_n of the linear laws; required when `normal` or `tangential` "
        "is `linear`, an error otherwise.")
      .gt(0)
      .unit("N/m")
      .note("required with `linear`");
  b.key("contact.tangential_stiffness_ratio", F,
        "k_t / k_n of the linear tangential law (only with `tangential = \"linear\"`).")
      .def(2.0 / 7.0)
      .note("2/7")
      .gt(0);
  b.key("contact.clip_attractive", B,
        "Clip the total normal force at zero (no attraction); the damping is calibrated for it.")
      .def(true);

  // ---------------------------------------------------------------- [[materials]]
  b.key("materials[].name", S, "Material name, referred to by classes, walls and pairs.")
      .req()
      .rule(StringRule::name);
  b.key("materials[].young_modulus", F, "Young's modulus.").def(1.0e7).gt(0).unit("Pa");
  b.key("materials[].poisson_ratio", F, "Poisson's ratio.").def(0.3).ge(0).lt(0.5);
  b.key("materials[].restitution", F, "Normal coefficient of restitution.").def(0.5).gt(0).le(1);
  b.key("materials[].friction", F, "Coulomb sliding friction coefficient.").def(0.5).ge(0);
  b.key("materials[].rolling_friction", F,
        "Rolling resistance coefficient (with `contact.rolling = \"constant_torque\"`).")
      .def(0.0)
      .ge(0);

  // ---------------------------------------------------------------- [[pairs]]
  b.key("pairs[].materials", P,
        "The two materials of the pair (any order; both may be the same material).")
      .req();
  b.key("pairs[].restitution", F, "Restitution of this pair, replacing the mixed value.")
      .gt(0)
      .le(1)
      .note("mixed");
  b.key("pairs[].friction", F, "Sliding friction of this pair, replacing the mixed value.")
      .ge(0)
      .note("mixed");
  b.key("pairs[].rolling_friction", F, "Rolling friction of this pair, replacing the mixed value.")
      .ge(0)
      .note("mixed");

  // ---------------------------------------------------------------- [solids]
  b.key("solids.class", A, "Particle classes: density, size, material, count, insertion.");
  b.key("solids.class[].name", S, "Class name, used in the output and statistics.")
      .req()
      .rule(StringRule::name);
  b.key("solids.class[].density", F, "Solid density.").req().gt(0).unit("kg/m^3");
  b.key("solids.class[].diameter", F,
        "Diameter of every particle of the class; give this or `size`, not both.")
      .gt(0)
      .unit("m");
  b.key("solids.class[].size", T, "Size distribution; give this or `diameter`, not both.")
      .notes(
          "Distribution of the particle diameter. `uniform`: uniform in [`min`, `max`] (both "
          "required; `mean` and `std` are not used). `normal`: normal with `mean` and `std` (both "
          "required), truncated to [`min`, `max`], by default mean -/+ 3 std (the lower bound must "
          "be > 0). `lognormal`: ln d is normal such that d has the given `mean` and `std`, "
          "truncated the same way.");
  b.key("solids.class[].size.distribution", S, "Distribution of the diameter.")
      .req()
      .one_of({"uniform", "normal", "lognormal"});
  b.key("solids.class[].size.min", F,
        "Smallest diameter: the range of `uniform`, the truncation of `normal`/`lognormal`.")
      .gt(0)
      .unit("m")
      .note("`mean` - 3 `std`");
  b.key("solids.class[].size.max", F,
        "Largest diameter: the range of `uniform`, the truncation of `normal`/`lognormal`.")
      .gt(0)
      .unit("m")
      .note("`mean` + 3 `std`");
  b.key("solids.class[].size.mean", F, "Mean diameter (`normal`, `lognormal`).").gt(0).unit("m");
  b.key("solids.class[].size.std", F, "Standard deviation of the diameter (`normal`, `lognormal`).")
      .gt(0)
      .unit("m");
  b.key("solids.class[].material", S, "Name of a `[[materials]]` entry.")
      .req()
      .rule(StringRule::non_empty);
  b.key("solids.class[].count", I, "Number of particles of the class.").req().ge(0);
  b.key("solids.class[].rigid", B,
        "The class moves as one rigid body without rotation: every particle has the class's "
        "velocity, driven by the sum of their forces (a porous block held in its lattice).")
      .def(false);
  b.key("solids.class[].insertion", T, "Where and when the particles are inserted.")
      .req()
      .notes(
          "`at_start` places all `count` particles at random in `region` at t = 0, without "
          "overlaps. `rate` inserts `rate` particles per second from `start` until `end` (or "
          "until `count` are in); `start`, `end` and `rate` are errors with `at_start`. "
          "`lattice` places `count` particles at t = 0 on a cubic lattice of `spacing`, the "
          "first centre at `region.min` + `spacing`/2 (x fastest, then y, then z).");
  b.key("solids.class[].insertion.kind", S,
        "`at_start`: all particles at t = 0; `rate`: `rate` per second from `start` to `end`; "
        "`lattice`: at t = 0 on a cubic lattice.")
      .one_of({"at_start", "rate", "lattice"})
      .note("`rate` if `rate` is given, `lattice` if `spacing` is, else `at_start`");
  b.key("solids.class[].insertion.spacing", F,
        "Lattice spacing (`lattice`): distance between neighbouring centres, at least the "
        "largest diameter.")
      .gt(0)
      .unit("m");
  b.key("solids.class[].insertion.region", T,
        "Box in which the particles are placed, each entirely inside it.")
      .req()
      .notes("Every side of the box must be at least the largest particle diameter.");
  b.key("solids.class[].insertion.region.min", V, "Lower corner.").req().unit("m");
  b.key("solids.class[].insertion.region.max", V,
        "Upper corner; greater than `min` in every component.")
      .req()
      .unit("m");
  b.key("solids.class[].insertion.rate", F, "Particles inserted per second (`rate`).")
      .gt(0)
      .unit("1/s");
  b.key("solids.class[].insertion.mass_rate", F,
        "Feed rate as mass per second, instead of `rate` (converted with the mass of a particle of "
        "the class's mean diameter).")
      .gt(0)
      .unit("kg/s");
  b.key("solids.class[].insertion.start", F, "Start of rate insertion.").def(0.0).ge(0).unit("s");
  b.key("solids.class[].insertion.end", F,
        "End of rate insertion (required with `rate`); later than `start`.")
      .gt(0)
      .unit("s");
  b.key("solids.class[].insertion.velocity", V, "Initial velocity of the inserted particles.")
      .def(V3{0.0, 0.0, 0.0})
      .unit("m/s");
  b.key("solids.class[].insertion.max_attempts", I,
        "Random placement attempts per particle before giving up.")
      .def(std::int64_t{1000})
      .ge(1);

  // ---------------------------------------------------------------- [[walls]]
  b.key("walls[].name", S, "Wall name, used in the output file names.")
      .req()
      .rule(StringRule::name);
  b.key("walls[].mesh", S,
        "Mesh or CAD file: STL (ascii or binary), OBJ, PLY, glTF 2 (.gltf, .glb), 3MF, DAE, STEP "
        "(.step, .stp), IGES (.iges, .igs); a relative path is relative to the case file's "
        "directory. Must exist.")
      .req()
      .rule(StringRule::non_empty);
  b.key("walls[].scale", F,
        "Factor applied to the mesh coordinates first (0.001 for a CAD export in millimetres); "
        "not together with `units`.")
      .def(1.0)
      .gt(0);
  b.key("walls[].units", S,
        "Length unit of the mesh file, sets `scale` (mm = 0.001, cm = 0.01, in = 0.0254); not "
        "together with `scale`. Not for STEP / IGES files, which state their own unit (it is "
        "converted to metres).")
      .one_of({"m", "mm", "cm", "in"})
      .note("`m`");
  b.key("walls[].part", S,
        "Use only this part of a file that holds several (a node or mesh of an OBJ, glTF, DAE or "
        "3MF file, a solid of a STEP file: `wetsep mesh-info` lists them); each part can be its "
        "own wall with its own material and motion.")
      .rule(StringRule::non_empty)
      .note("all parts, as one surface");
  b.key("walls[].tolerance", F,
        "STEP / IGES only: largest distance of the tessellation's triangles from the CAD "
        "surface.")
      .gt(0)
      .unit("m")
      .note("0.1 % of the shape's size");
  b.key("walls[].weld_tolerance", F,
        "Vertices closer than this are merged when the mesh is read (after `scale`): closes "
        "small gaps between faces that should meet, such as a crack of an export. `wetsep "
        "mesh-info FILE --weld TOL` shows what it repairs.")
      .gt(0)
      .unit("m")
      .note("1e-9 of the mesh's size (identical vertices only)");
  b.key("walls[].fluid_side", S,
        "Which side of the mesh is water and open space: `normals` (the side the triangle normals "
        "point to), `inside` or `outside` of a closed mesh (a drum exported as its water domain "
        "is `inside`; the normals are turned to match). A mesh of several closed bodies that "
        "cross one another (a shell and lifters exported as solids of their own) is merged into "
        "their union for the fluid: `outside`: every body is material; `inside`: the largest "
        "body is the water's domain and the others are material within it; `normals`: the "
        "material lies behind every face.")
      .def(std::string("normals"))
      .one_of({"normals", "inside", "outside"});
  b.key("walls[].check_scale", B,
        "Stop when the wall's size is implausible for the particles (over 10,000 particle "
        "diameters, or under two: a mesh in millimetres read as metres, or the reverse).")
      .def(true);
  b.key("walls[].rotate_deg", T, "Rotation applied after scaling: axis and angle in degrees.")
      .note("no rotation");
  b.key("walls[].rotate_deg.axis", V, "Rotation axis (non-zero; normalised by the reader).").req();
  b.key("walls[].rotate_deg.angle", F, "Rotation angle, right-handed about `axis`.")
      .req()
      .unit("deg");
  b.key("walls[].translate", V, "Translation applied after scaling and rotation.")
      .def(V3{0.0, 0.0, 0.0})
      .unit("m");
  b.key("walls[].material", S,
        "Name of a `[[materials]]` entry; required when the case has solid particles.")
      .rule(StringRule::non_empty)
      .note("none (fluid-only cases)");
  b.key("walls[].output", B, "Write this wall to the output (if `output.walls` is true).")
      .def(true);
  b.key("walls[].motion", T, "Prescribed motion of the wall.")
      .note("fixed")
      .notes(
          "Motion of the placed wall (after `scale`, `rotate_deg`, `translate`; `axis` and "
          "`center` are in simulation coordinates). `fixed`: no other key. `rotation`: `axis` "
          "(required), `center`, exactly one of `omega` or `rpm`, `ramp_time`. `translation`: "
          "`velocity` (required), `ramp_time`. Keys that the chosen type does not use are "
          "errors.");
  b.key("walls[].motion.type", S, "Kind of motion.")
      .def(std::string("fixed"))
      .one_of({"fixed", "rotation", "translation"});
  b.key("walls[].motion.axis", V,
        "Rotation axis (`rotation`, required; non-zero, normalised by the reader).");
  b.key("walls[].motion.center", V, "A point on the rotation axis (`rotation`).")
      .def(V3{0.0, 0.0, 0.0})
      .unit("m");
  b.key("walls[].motion.omega", F,
        "Angular velocity, right-handed about `axis` (`rotation`; this or `rpm`).")
      .unit("rad/s");
  b.key("walls[].motion.rpm", F,
        "Revolutions per minute, right-handed about `axis` (`rotation`; this or `omega`).")
      .unit("1/min");
  b.key("walls[].motion.ramp_time", F,
        "Time over which `omega` or `velocity` rises linearly from zero.")
      .def(0.0)
      .ge(0)
      .unit("s");
  b.key("walls[].motion.velocity", V, "Translation velocity (`translation`, required).")
      .unit("m/s");

  // ---------------------------------------------------------------- [fluid]
  b.key("fluid.density", F, "Reference density rho0 of the water.")
      .def(1000.0)
      .gt(0)
      .unit("kg/m^3");
  b.key("fluid.viscosity", F, "Dynamic viscosity (Morris et al. 1997 laminar viscosity).")
      .def(1.0e-3)
      .ge(0)
      .unit("Pa s");
  b.key("fluid.spacing", F, "Particle spacing dx of the fluid lattice and of the wall particles.")
      .req()
      .gt(0)
      .unit("m");
  b.key("fluid.smoothing_ratio", F,
        "Smoothing length h as a multiple of `spacing` (support 2h; 1.7 gives ~160 neighbours "
        "in 3-D, below ~1.5 the Wendland kernel lets particle noise grow).")
      .def(1.7)
      .ge(1.0)
      .le(3.0);
  b.key("fluid.kernel", S, "Smoothing kernel.")
      .def(std::string(sph::WendlandC2::name))
      .one_of(piece_names(sph::Kernels{}));
  b.key("fluid.gamma", F, "Exponent of the Tait equation of state.").def(7.0).ge(1.0);
  b.key("fluid.sound_speed", F, "Reference speed of sound c0.")
      .gt(0)
      .unit("m/s")
      .note("`sound_speed_factor` x `max_velocity`");
  b.key("fluid.max_velocity", F, "Largest velocity expected in the fluid (sets c0).")
      .gt(0)
      .unit("m/s")
      .note("free-fall velocity sqrt(2 g H) over the fluid height H");
  b.key("fluid.sound_speed_factor", F, "c0 / `max_velocity`; 10 keeps density variations ~1 %.")
      .def(10.0)
      .ge(1.0);
  b.key("fluid.time_step", F,
        "Fixed fluid time step; an error above the stable limit (CFL, viscous, force).")
      .gt(0)
      .unit("s")
      .note("adaptive, from the CFL, viscous and force criteria");
  b.key("fluid.time_step_factor", F, "Safety factor on the adaptive time step.")
      .def(1.0)
      .gt(0)
      .le(1.0);
  b.key("fluid.density_diffusion", S,
        "delta-SPH density diffusion: none, Molteni & Colagrossi (2009) or Fourtakas et al. "
        "(2019, hydrostatic part removed).")
      .def(std::string(sph::NoDiffusion::name))
      .one_of(piece_names(sph::Diffusions{}));
  b.key("fluid.diffusion_delta", F, "Coefficient delta of the density diffusion.")
      .def(0.1)
      .ge(0)
      .le(1.0);
  b.key("fluid.artificial_viscosity", F,
        "Monaghan artificial viscosity alpha; 0 = off (the Morris viscosity alone).")
      .def(0.0)
      .ge(0)
      .le(1.0);
  b.key("fluid.wall_artificial_viscosity", S,
        "What the artificial viscosity does against wall particles: `no_slip` acts on the "
        "no-slip ghost velocity (the wall resists the water sliding along it, as the Morris term "
        "does), `free_slip` on the wall's own velocity (it resists only approach to the wall), "
        "`none` leaves the walls out of it (docs/models.md).")
      .def(std::string("no_slip"))
      .one_of({"no_slip", "free_slip", "none"});
  b.key("fluid.boundary", S,
        "Wall boundary condition of the fluid: the generalised wall boundary of Adami, Hu & "
        "Adams (2012), no-slip.")
      .def(std::string("adami"))
      .one_of({"adami"});
  b.key("fluid.boundary_layers", I, "Layers of wall particles; 0 = enough for the kernel support.")
      .def(std::int64_t{0})
      .ge(0);
  b.key("fluid.output_boundary", B, "Write the wall particles as a part `boundary`.").def(false);
  b.key("fluid.fill", A, "Regions filled with water at rest (hydrostatic) at the start.").req();
  b.key("fluid.fill[].box", T, "Fill this box (up to `level`); give `box` or `wall`.");
  b.key("fluid.fill[].box.min", V, "Lower corner.").req().unit("m");
  b.key("fluid.fill[].box.max", V, "Upper corner; greater than `min` in every component.")
      .req()
      .unit("m");
  b.key("fluid.fill[].wall", S,
        "Fill the inside (the side the normals point to) of this wall's mesh, within its "
        "bounding box, up to `level`.");
  b.key("fluid.fill[].level", F, "Water level (the height of the free surface along `run.up`).")
      .unit("m")
      .note("the top of the box or wall");

  // ---------------------------------------------------------------- [coupling]
  b.key("coupling.enabled", B,
        "Couple fluid and solids (false: each moves as if the other were absent).")
      .def(true);
  b.key("coupling.drag", S,
        "Drag law (registry): `di_felice` with its voidage factor, `schiller_naumann` for an "
        "isolated sphere, `stokes` for tests at Re << 1.")
      .def(std::string("di_felice"))
      .one_of(drag_law_names());
  b.key("coupling.averaging_length", F,
        "Smoothing length h_c of the volume averaging (fluid fraction, interpolation to the "
        "particles, back-reaction); kernel support 2 h_c.")
      .gt(0)
      .unit("m")
      .note(
          "max(fluid h, 3 x largest diameter); below 1.65 d (an isolated sphere lowers eps "
          "below 0.95 at its centre) a warning");
  b.key("coupling.min_fluid_fraction", F,
        "Fluid fraction eps is clamped at this value (each clamp is counted in run.json and "
        "stats.csv).")
      .def(0.35)
      .gt(0)
      .lt(1.0);
  b.key("coupling.drag_force", B, "Apply the drag force (switch off to study the other terms).")
      .def(true);
  b.key("coupling.pressure_gradient_force", B,
        "Apply the pressure-gradient force -V grad p (buoyancy in still water).")
      .def(true);
  b.key("coupling.back_reaction", B,
        "Spread the reaction of the interaction force onto the fluid (false: one-way coupling).")
      .def(true);
  b.key("coupling.undisturbed", B,
        "The drag sees the fluid as it would be without the sphere: its own share of the "
        "averaged fluid fraction and of the fluid's volume flux taken out (an isolated sphere "
        "sees eps = 1 at any averaging length). false: the averaged fluid, the sphere's own "
        "disturbance included, as in the paper.")
      .def(false);
  b.key("coupling.mean_pressure_gradient", S,
        "`mixture_weight`: along periodic axes a uniform pressure gradient carries the weight of "
        "fluid and solids (an unbounded suspension, a fluidised bed); `none`: no such gradient.")
      .def(std::string("none"))
      .one_of({"none", "mixture_weight"});
  b.key("coupling.free_surface", S,
        "How a sphere at the free surface couples. `completeness`: drag and pressure-gradient "
        "force fade with the water's kernel sum over the averaging support, min(1, C / 0.95), and "
        "every sphere in reach displaces water (floats sit about 1 d too deep; smooth entry). "
        "`submerged`: both forces act on the share of the sphere below the free surface (where "
        "the fluid's own kernel sum falls through 1/2), so floats rest at the Archimedes depth, "
        "and only that share displaces water (spheres in the air leave it as it is); "
        "experimental: many spheres entering the water at once churn it (docs/models.md).")
      .def(std::string("completeness"))
      .one_of({"completeness", "submerged"});

  // ---------------------------------------------------------------- [separation]
  b.key("separation.height", F,
        "Separating height (along `run.up`): particles above it form the float product, below it "
        "the sink product.")
      .unit("m")
      .note("the middle of the initial water depth");
  b.key("separation.criterion", F,
        "A run counts as separated when at least this fraction of every class lighter than the "
        "fluid is above the separating height and of every heavier class below it.")
      .def(0.95)
      .gt(0.5)
      .le(1.0);

  // ---------------------------------------------------------------- [[removal]]
  b.key("removal[].name", S, "Zone name.").req().rule(StringRule::name);
  b.key("removal[].box", T, "Particles whose centre enters this box are removed.").req();
  b.key("removal[].product", S,
        "The product this zone collects: `sink` (a discharge chute for what the lifters carry "
        "out), `float` (an overflow or skimmer at the water surface) or `none`. Zones with a "
        "product add its mass, mass flow, purity and recovery to stats.csv.")
      .def(std::string("none"))
      .one_of({"none", "sink", "float"});
  b.key("removal[].box.min", V, "Lower corner.").req().unit("m");
  b.key("removal[].box.max", V, "Upper corner; greater than `min` in every component.")
      .req()
      .unit("m");

  // ---------------------------------------------------------------- [[probes]]
  b.key("probes[].name", S, "Probe name: its column in probes.csv (`NAME_m` or `NAME_Pa`).")
      .req()
      .rule(StringRule::name);
  b.key("probes[].kind", S,
        "`height`: the water's thickness on the line up from `position` (the fluid's share of "
        "what the walls leave of the kernel, integrated along the line; over water at rest the "
        "depth above `position`: a gauge on the floor has its foot on the floor). `pressure`: "
        "the Shepard-interpolated pressure of the fluid particles at `position` (0 where the "
        "fluid fills under a tenth of the kernel: the air); a sensor on a wall has its point on "
        "the wall's face. docs/output.md, probes.csv.")
      .req()
      .one_of({"height", "pressure"});
  b.key("probes[].position", V, "The probe's point (height: the foot of its line).")
      .req()
      .unit("m");

  // ---------------------------------------------------------------- [output]
  b.key("output.directory", S,
        "Output directory; a relative path is relative to the working directory wetsep runs in "
        "(not to the case file).")
      .rule(StringRule::non_empty)
      .note("`out/<name>`");
  b.key("output.interval", F, "Simulated time between output frames.").def(0.01).gt(0).unit("s");
  b.key("output.compression", S, "Compression of the binary data in the VTK files.")
      .def(std::string("lz4"))
      .one_of({"none", "lz4", "zlib"});
  b.key("output.probe_interval", F, "Simulated time between the rows of probes.csv.")
      .gt(0)
      .unit("s")
      .note("`output.interval`");
  b.key("output.walls", B, "Write the wall meshes (moving walls at every frame).").def(true);

  // ---------------------------------------------------------------- [checkpoint]
  b.key("checkpoint.interval", F,
        "Simulated time between checkpoints; 0 = only at the end and on SIGINT/SIGTERM.")
      .def(0.0)
      .ge(0)
      .unit("s");
  b.key("checkpoint.keep", I, "Number of interval checkpoints kept; older ones are deleted.")
      .def(std::int64_t{2})
      .ge(1);
  return b.take();
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) s += sep;
    s += items[i];
  }
  return s;
}

}  // namespace

std::string_view type_name(Type type) {
  switch (type) {
    case Type::floating:
      return "float";
    case Type::integer:
      return "integer";
    case Type::string:
      return "string";
    case Type::boolean:
      return "bool";
    case Type::vec3:
      return "vec3";
    case Type::string_pair:
      return "array of 2 strings";
    case Type::table:
      return "table";
    case Type::table_array:
      return "array of tables";
  }
  return "?";
}

std::string_view Key::name() const {
  std::string_view p = path;
  auto dot = p.rfind('.');
  return dot == std::string_view::npos ? p : p.substr(dot + 1);
}

std::string_view Key::parent() const {
  std::string_view p = path;
  auto dot = p.rfind('.');
  return dot == std::string_view::npos ? std::string_view() : p.substr(0, dot);
}

std::string Key::child_prefix() const {
  return type == Type::table_array ? path + "[]" : path;
}

bool Key::in_range(double v) const {
  if (lower && (lower->inclusive ? v < lower->value : v <= lower->value)) return false;
  if (upper && (upper->inclusive ? v > upper->value : v >= upper->value)) return false;
  return true;
}

std::string Key::range_text() const {
  // Bounds read as plain numbers ("(0, 1]"), whatever the key's type.
  const bool as_float = false;
  if (!choices.empty()) return join(choices, ", ");
  if (lower && upper)
    return std::string(lower->inclusive ? "[" : "(") + format_number(lower->value, as_float) +
           ", " + format_number(upper->value, as_float) + (upper->inclusive ? "]" : ")");
  if (lower)
    return std::string(lower->inclusive ? ">= " : "> ") + format_number(lower->value, as_float);
  if (upper)
    return std::string(upper->inclusive ? "<= " : "< ") + format_number(upper->value, as_float);
  switch (rule) {
    case StringRule::any:
      return "";
    case StringRule::non_empty:
      return "non-empty";
    case StringRule::name:
      return "non-empty; letters, digits, _ - .";
  }
  return "";
}

std::string Key::requirement_text() const {
  if (!choices.empty()) return "must be one of: " + join(choices, ", ");
  if (lower && upper) return "must be in " + range_text();
  if (lower || upper) return "must be " + range_text();
  if (rule == StringRule::non_empty) return "must not be empty";
  if (rule == StringRule::name)
    return "must be a non-empty name of letters, digits, '_', '-' and '.'";
  return "";
}

std::string Key::default_text() const {
  if (required) return "required";
  if (!default_note.empty()) return default_note;
  struct Visitor {
    std::string operator()(std::monostate) const { return "—"; }
    std::string operator()(double v) const { return "`" + format_number(v) + "`"; }
    std::string operator()(std::int64_t v) const { return "`" + std::to_string(v) + "`"; }
    std::string operator()(const std::string& v) const { return "`\"" + v + "\"`"; }
    std::string operator()(bool v) const { return v ? "`true`" : "`false`"; }
    std::string operator()(const std::array<double, 3>& v) const {
      return "`[" + format_number(v[0]) + ", " + format_number(v[1]) + ", " + format_number(v[2]) +
             "]`";
    }
  };
  return std::visit(Visitor{}, default_value);
}

const std::vector<Key>& case_schema() {
  static const std::vector<Key> keys = build_schema();
  return keys;
}

const Key* find_key(std::string_view path) {
  for (const Key& k : case_schema())
    if (k.path == path) return &k;
  return nullptr;
}

const Key& key(std::string_view path) {
  const Key* k = find_key(path);
  if (!k) throw std::logic_error("case-file schema has no key '" + std::string(path) + "'");
  return *k;
}

std::vector<const Key*> children(std::string_view parent) {
  std::vector<const Key*> out;
  for (const Key& k : case_schema()) {
    std::string_view p = k.path;
    if (parent.empty() ? p.find('.') == std::string_view::npos
                       : (p.size() > parent.size() + 1 && p.substr(0, parent.size()) == parent &&
                          p[parent.size()] == '.' &&
                          p.substr(parent.size() + 1).find('.') == std::string_view::npos))
      out.push_back(&k);
  }
  return out;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0u : 1u)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::optional<std::string> nearest(std::string_view word,
                                   const std::vector<std::string>& candidates) {
  std::optional<std::string> best;
  std::size_t best_d = 0;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (!best || d < best_d) {
      best = c;
      best_d = d;
    }
  }
  // A likely typo: at most max(2, n/3) edits, and not a complete replacement of the word.
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  if (best && best_d <= limit && best_d < word.size()) return best;
  return std::nullopt;
}

std::string format_number(double v, bool as_float) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  if (!std::isfinite(v)) return s;
  // TOML spelling: "1e+07" -> "1.0e7", "2.5e-05" -> "2.5e-5".
  std::string exponent;
  if (auto e = s.find('e'); e != std::string::npos) {
    std::string digits = s.substr(e + 2);
    digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size() - 1));
    exponent = "e" + std::string(s[e + 1] == '-' ? "-" : "") + digits;
    s.resize(e);
  }
  if (as_float && s.find('.') == std::string::npos) s += ".0";
  return s + exponent;
}

}  // namespace wetsep::schema
