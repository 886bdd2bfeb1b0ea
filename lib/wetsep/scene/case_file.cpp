// Reading case files: TOML (toml++, included only here) checked against the schema (schema.cpp),
// then turned into a Scene with the semantic checks that involve several keys.
//
// Two passes. validate() walks the whole document against the schema: unknown keys (with the
// nearest valid key suggested), types, ranges, allowed values, required keys. read() then builds
// the Scene, taking defaults from the schema, and checks what involves more than one key:
// references to materials, duplicate names, mesh files, boxes, motion and insertion consistency.
// Every error is an InputError with the file, line, column and dotted key of the offending node.
#include "wetsep/scene/case_file.hpp"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "wetsep/core/error.hpp"
#include "wetsep/scene/case_detail.hpp"
#include "wetsep/scene/schema.hpp"

namespace wetsep {

using namespace case_detail;

namespace {

namespace fs = std::filesystem;

std::string fnv1a64_hex(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// ------------------------------------------------------------------------------------------------
// Pass 2: typed reading. A Tbl is one table of the document (possibly absent: then every getter
// returns the schema default) with its schema path and its key path for messages.

struct Tbl {
  const std::string* file = nullptr;
  const toml::table* table = nullptr;
  std::string spath;  // "solids.class[]"
  std::string kpath;  // "solids.class[1]"

  bool present() const { return table != nullptr; }
  const toml::node* node(std::string_view name) const { return table ? table->get(name) : nullptr; }
  bool has(std::string_view name) const { return node(name) != nullptr; }
  std::string key(std::string_view name) const { return join_path(kpath, name); }
  std::string in() const { return in_table(kpath); }
  toml::source_region source() const { return table ? table->source() : toml::source_region{}; }

  SourceRef where() const {
    const auto src = source();
    return SourceRef{*file, static_cast<int>(src.begin.line), static_cast<int>(src.begin.column),
                     kpath};
  }
  SourceRef where(std::string_view name) const {
    const toml::node* n = node(name);
    const auto src = n ? n->source() : source();
    return SourceRef{*file, static_cast<int>(src.begin.line), static_cast<int>(src.begin.column),
                     key(name)};
  }

  // An error at the key `name` (at the table if the key is absent).
  [[noreturn]] void fail(std::string_view name, const std::string& message) const {
    const toml::node* n = node(name);
    raise(*file, n ? n->source() : source(), key(name), message);
  }
  // An error about the table as a whole.
  [[noreturn]] void fail_table(const std::string& message) const {
    raise(*file, source(), kpath, message);
  }
  void reject(std::string_view name, const std::string& why) const {
    if (has(name)) fail(name, "'" + std::string(name) + "' " + why);
  }
  void require(std::string_view name, const std::string& why) const {
    if (!has(name)) fail(name, "missing key '" + std::string(name) + "' " + in() + ": " + why);
  }

  template <class T>
  T default_of(std::string_view name) const {
    const Key& k = schema::key(join_path(spath, name));
    if (const T* v = std::get_if<T>(&k.default_value)) return *v;
    throw std::logic_error("case-file schema key '" + k.path + "' has no default of this type");
  }

  std::optional<double> opt_f(std::string_view name) const {
    const toml::node* n = node(name);
    return n ? std::optional<double>(number(*n)) : std::nullopt;
  }
  double f(std::string_view name) const {
    auto v = opt_f(name);
    return v ? *v : default_of<double>(name);
  }
  std::int64_t i(std::string_view name) const {
    const toml::node* n = node(name);
    return n ? n->as_integer()->get() : default_of<std::int64_t>(name);
  }
  int i32(std::string_view name) const {
    const std::int64_t v = i(name);
    if (v > INT_MAX) fail(name, "out of range: at most " + std::to_string(INT_MAX));
    return static_cast<int>(v);
  }
  std::string s(std::string_view name) const {
    const toml::node* n = node(name);
    return n ? n->as_string()->get() : default_of<std::string>(name);
  }
  bool b(std::string_view name) const {
    const toml::node* n = node(name);
    return n ? n->as_boolean()->get() : default_of<bool>(name);
  }
  std::optional<Vec3> opt_v3(std::string_view name) const {
    const toml::node* n = node(name);
    if (!n) return std::nullopt;
    const toml::array& a = *n->as_array();
    return Vec3(number(*a.get(0)), number(*a.get(1)), number(*a.get(2)));
  }
  Vec3 v3(std::string_view name) const {
    if (auto v = opt_v3(name)) return *v;
    const auto d = default_of<std::array<double, 3>>(name);
    return Vec3(d[0], d[1], d[2]);
  }

  Tbl sub(std::string_view name) const {
    const toml::table* t = table ? table->get_as<toml::table>(name) : nullptr;
    return Tbl{file, t, join_path(spath, name), key(name)};
  }
  std::vector<Tbl> entries(std::string_view name) const {
    std::vector<Tbl> out;
    const toml::array* a = table ? table->get_as<toml::array>(name) : nullptr;
    if (!a) return out;
    for (std::size_t k = 0; k < a->size(); ++k)
      out.push_back(Tbl{file, a->get(k)->as_table(), join_path(spath, name) + "[]",
                        key(name) + "[" + std::to_string(k) + "]"});
    return out;
  }
};

// Names unique within their kind; the second definition is the error.
class UniqueNames {
 public:
  explicit UniqueNames(std::string what) : what_(std::move(what)) {}
  std::string add(const Tbl& t) {
    std::string name = t.s("name");
    const int line = t.where("name").line;
    auto [it, inserted] = first_line_.emplace(name, line);
    if (!inserted)
      t.fail("name", "duplicate " + what_ + " name '" + name + "' (first defined on line " +
                         std::to_string(it->second) + ")");
    return name;
  }

 private:
  std::string what_;
  std::map<std::string, int> first_line_;
};

Box read_box(const Tbl& t) {
  Box box{t.v3("min"), t.v3("max")};
  for (int a = 0; a < 3; ++a)
    if (!(box.min[a] < box.max[a]))
      t.fail("max", "must be greater than min in every component; " + axis_name(a) + ": max " +
                        schema::format_number(box.max[a]) + " <= min " +
                        schema::format_number(box.min[a]));
  return box;
}

class Reader {
 public:
  Reader(const std::string& file, const toml::table& root)
      : file_(file), root_{&file_, &root, "", ""} {}
  Reader(const Reader&) = delete;  // root_ points at file_
  Reader& operator=(const Reader&) = delete;

  Scene read() {
    validate_document(file_, *root_.table);
    Scene s;
    read_case(s);
    read_run(s);
    read_contact(s);
    read_materials(s);
    read_pairs(s);
    read_classes(s);
    read_walls(s);
    read_removal(s);
    read_fluid(s);
    read_coupling(s);
    read_separation(s);
    read_output(s);
    read_probes(s);
    read_checkpoint(s);
    return s;
  }

 private:
  void check_material(const Tbl& t, std::string_view key, const std::string& name) const {
    if (std::find(material_names_.begin(), material_names_.end(), name) != material_names_.end())
      return;
    t.fail(key, "undefined material '" + name + "'" +
                    (material_names_.empty()
                         ? std::string("; no [[materials]] are defined")
                         : suggestion(name, material_names_, "defined materials are")));
  }

  void read_case(Scene& s) const {
    const Tbl c = root_.sub("case");
    s.name = c.has("name") ? c.s("name") : fs::path(file_).stem().string();
    s.description = c.s("description");
  }

  void read_run(Scene& s) const {
    const Tbl r = root_.sub("run");
    RunSettings& run = s.run;
    run.end_time = r.f("end_time");
    run.time_step = r.opt_f("time_step");
    if (run.time_step) run.time_step_where = r.where("time_step");
    if (run.time_step)
      r.reject("rayleigh_fraction",
               "is not used when time_step is given; give either time_step or "
               "rayleigh_fraction");
    run.rayleigh_fraction = r.f("rayleigh_fraction");
    run.max_speed = r.opt_f("max_speed");
    run.gravity = r.v3("gravity");
    if (r.has("up")) run.up = up_from_name(r.s("up"));
    run.seed = static_cast<std::uint64_t>(r.i("seed"));
    run.threads = r.i32("threads");
    run.rebalance_above = r.f("rebalance_above");
    if (const Tbl d = r.sub("domain"); d.present()) run.domain = read_box(d);
    const std::string per = r.s("periodic");
    for (int a = 0; a < 3; ++a) run.periodic[a] = per.find("xyz"[a]) != std::string::npos;
    run.periodic_where = r.where("periodic");
    if (per != "none" && !run.domain)
      r.fail("periodic", "periodic axes need [run.domain]: its extent is the period");
  }

  void read_contact(Scene& s) const {
    const Tbl c = root_.sub("contact");
    ContactModel& m = s.contact;
    m.normal = c.s("normal");
    m.tangential = c.s("tangential");
    m.rolling = c.s("rolling");
    const bool linear = m.normal == "linear" || m.tangential == "linear";
    if (linear)
      c.require("linear_stiffness", "needed when normal or tangential is \"linear\"");
    else
      c.reject("linear_stiffness", "is only used when normal or tangential is \"linear\"");
    if (linear) m.linear_stiffness = c.f("linear_stiffness");
    if (m.tangential != "linear")
      c.reject("tangential_stiffness_ratio", "is only used with tangential = \"linear\"");
    m.tangential_stiffness_ratio = c.f("tangential_stiffness_ratio");
    m.clip_attractive = c.b("clip_attractive");
  }

  void read_materials(Scene& s) {
    UniqueNames names("material");
    for (const Tbl& t : root_.entries("materials")) {
      Material m;
      m.name = names.add(t);
      m.young_modulus = t.f("young_modulus");
      m.poisson_ratio = t.f("poisson_ratio");
      m.restitution = t.f("restitution");
      m.friction = t.f("friction");
      m.rolling_friction = t.f("rolling_friction");
      m.where = t.where();
      material_names_.push_back(m.name);
      s.materials.push_back(std::move(m));
    }
  }

  void read_pairs(Scene& s) const {
    std::map<std::pair<std::string, std::string>, int> seen;
    for (const Tbl& t : root_.entries("pairs")) {
      PairOverride p;
      const toml::array& names = *t.node("materials")->as_array();
      p.material_a = names.get(0)->as_string()->get();
      p.material_b = names.get(1)->as_string()->get();
      check_material(t, "materials", p.material_a);
      check_material(t, "materials", p.material_b);
      auto ordered = std::minmax(p.material_a, p.material_b);
      const int line = t.where("materials").line;
      auto [it, inserted] = seen.emplace(std::make_pair(ordered.first, ordered.second), line);
      if (!inserted)
        t.fail("materials", "duplicate pair '" + p.material_a + "', '" + p.material_b +
                                "' (first defined on line " + std::to_string(it->second) + ")");
      p.restitution = t.opt_f("restitution");
      p.friction = t.opt_f("friction");
      p.rolling_friction = t.opt_f("rolling_friction");
      if (!p.restitution && !p.friction && !p.rolling_friction)
        t.fail_table("the pair overrides nothing; give restitution, friction or rolling_friction");
      p.where = t.where();
      s.pairs.push_back(std::move(p));
    }
  }

  static SizeDistribution read_size(const Tbl& c, const std::string& name) {
    SizeDistribution d;
    const bool has_d = c.has("diameter"), has_s = c.has("size");
    if (has_d && has_s) c.fail("size", "give either 'diameter' or a 'size' distribution, not both");
    if (!has_d && !has_s)
      c.fail_table("class '" + name + "' needs either 'diameter' or a 'size' distribution");
    if (has_d) {
      d.kind = SizeDistribution::Kind::fixed;
      d.diameter = c.f("diameter");
      return d;
    }
    const Tbl t = c.sub("size");
    const std::string dist = t.s("distribution");
    if (dist == "uniform") {
      d.kind = SizeDistribution::Kind::uniform;
      t.require("min", "distribution \"uniform\" needs min and max");
      t.require("max", "distribution \"uniform\" needs min and max");
      t.reject("mean", "is not used by distribution \"uniform\" (give min and max)");
      t.reject("std", "is not used by distribution \"uniform\" (give min and max)");
      d.min = t.f("min");
      d.max = t.f("max");
    } else {
      d.kind =
          dist == "normal" ? SizeDistribution::Kind::normal : SizeDistribution::Kind::lognormal;
      t.require("mean", "distribution \"" + dist + "\" needs mean and std");
      t.require("std", "distribution \"" + dist + "\" needs mean and std");
      d.mean = t.f("mean");
      d.std_dev = t.f("std");
      d.min = t.has("min") ? t.f("min") : d.mean - 3.0 * d.std_dev;
      d.max = t.has("max") ? t.f("max") : d.mean + 3.0 * d.std_dev;
      if (!(d.min > 0.0))
        t.fail("min", "the default lower truncation mean - 3 std = " +
                          schema::format_number(d.min) + " is not positive; give min > 0");
      if (d.mean < d.min || d.mean > d.max)
        t.fail("mean", "mean " + schema::format_number(d.mean) + " lies outside [min, max] = [" +
                           schema::format_number(d.min) + ", " + schema::format_number(d.max) +
                           "]");
    }
    if (!(d.min < d.max))
      t.fail("max", "must be greater than min (" + schema::format_number(d.max) +
                        " <= " + schema::format_number(d.min) + ")");
    return d;
  }

  static Insertion read_insertion(const Tbl& t, const SizeDistribution& size, double density,
                                  const std::optional<Box>& domain) {
    Insertion in;
    const Tbl region = t.sub("region");
    in.region = read_box(region);
    const std::string kind = t.has("kind")                         ? t.s("kind")
                             : t.has("rate") || t.has("mass_rate") ? "rate"
                             : t.has("spacing")                    ? "lattice"
                                                                   : "at_start";
    if (kind != "lattice")
      t.reject("spacing", "is only used with lattice insertion (kind = \"lattice\")");
    if (kind == "rate") {
      in.kind = Insertion::Kind::rate;
      if (t.has("rate") && t.has("mass_rate"))
        t.fail("mass_rate", "give either rate (particles per second) or mass_rate (kg/s)");
      if (!t.has("mass_rate"))
        t.require("rate", "rate insertion needs rate (particles per second) or mass_rate (kg/s)");
      t.require("end", "rate insertion needs end (s)");
      if (t.has("mass_rate")) {
        const double d = size.kind == SizeDistribution::Kind::fixed ? size.diameter
                         : size.kind == SizeDistribution::Kind::uniform
                             ? 0.5 * (size.min + size.max)
                             : size.mean;
        in.rate = t.f("mass_rate") / (density * kPi / 6.0 * d * d * d);
      } else {
        in.rate = t.f("rate");
      }
      in.start = t.f("start");
      in.end = t.f("end");
      if (!(in.end > in.start))
        t.fail("end", "must be later than start (" + schema::format_number(in.end) +
                          " <= " + schema::format_number(in.start) + ")");
    } else {
      in.kind = kind == "lattice" ? Insertion::Kind::lattice : Insertion::Kind::at_start;
      if (kind == "lattice") {
        t.require("spacing", "lattice insertion needs spacing (m)");
        in.spacing = t.f("spacing");
        if (in.spacing < size.max_diameter())
          t.fail("spacing", "the lattice spacing " + schema::format_number(in.spacing) +
                                " m is less than the particle diameter " +
                                schema::format_number(size.max_diameter()) + " m");
      }
      const std::string why = "is only used with rate insertion (give rate)";
      t.reject("rate", why);
      t.reject("mass_rate", why);
      t.reject("start", why);
      t.reject("end", why);
    }
    in.velocity = t.v3("velocity");
    in.max_attempts = t.i32("max_attempts");

    const Vec3 extent = in.region.size();
    const double d = size.max_diameter();
    for (int a = 0; a < 3; ++a)
      if (extent[a] < d)
        region.fail_table("the region is " + schema::format_number(extent[a]) + " m wide in " +
                          axis_name(a) + ", less than the particle diameter " +
                          schema::format_number(d) + " m");
    if (domain && !(domain->contains(in.region.min) && domain->contains(in.region.max)))
      region.fail_table("the insertion region is not inside run.domain");
    return in;
  }

  void read_classes(Scene& s) const {
    UniqueNames names("class");
    for (const Tbl& t : root_.sub("solids").entries("class")) {
      ParticleClass c;
      c.name = names.add(t);
      c.density = t.f("density");
      c.size = read_size(t, c.name);
      c.material = t.s("material");
      check_material(t, "material", c.material);
      c.count = t.i32("count");
      c.insertion = read_insertion(t.sub("insertion"), c.size, c.density, s.run.domain);
      c.rigid = t.b("rigid");
      if (c.insertion.kind == Insertion::Kind::lattice) {
        const Insertion& in = c.insertion;
        long long sites = 1;
        for (int a = 0; a < 3; ++a)
          sites *= static_cast<long long>(
              std::floor((in.region.max[a] - in.region.min[a]) / in.spacing + 1e-9));
        if (c.count > sites)
          t.fail("count", "the lattice of spacing " + schema::format_number(in.spacing) +
                              " m holds " + std::to_string(sites) +
                              " particles in the insertion region, fewer than count = " +
                              std::to_string(c.count));
      }
      c.where = t.where();
      s.classes.push_back(std::move(c));
    }
  }

  std::string resolve_mesh(const Tbl& t, const std::string& mesh) const {
    fs::path p(mesh);
    const fs::path dir = fs::path(file_).parent_path();
    if (p.is_relative()) p = dir / p;
    std::error_code ec;
    fs::path abs = fs::absolute(p, ec);
    if (ec) abs = p;
    abs = abs.lexically_normal();
    const auto st = fs::status(abs, ec);
    if (ec || !fs::exists(st))
      t.fail("mesh", "mesh file not found: " + abs.string() +
                         (fs::path(mesh).is_relative()
                              ? " (relative paths are resolved against the case file's directory)"
                              : ""));
    if (!fs::is_regular_file(st)) t.fail("mesh", "mesh path is not a file: " + abs.string());
    return abs.string();
  }

  static WallMotion read_motion(const Tbl& t) {
    WallMotion m;
    const std::string type = t.s("type");
    const std::string unused = "is not used by motion type \"" + type + "\"";
    if (type == "fixed") {
      m.kind = WallMotion::Kind::fixed;
      for (const char* k : {"axis", "center", "omega", "rpm", "ramp_time", "velocity"})
        t.reject(k, unused);
      return m;
    }
    m.ramp_time = t.f("ramp_time");
    if (type == "rotation") {
      m.kind = WallMotion::Kind::rotation;
      t.reject("velocity", unused);
      t.require("axis", "a rotation needs an axis");
      const Vec3 axis = t.v3("axis");
      if (axis.norm() == 0.0) t.fail("axis", "the rotation axis must be non-zero");
      m.axis = axis.normalized();
      m.center = t.v3("center");
      if (t.has("omega") && t.has("rpm"))
        t.fail("rpm", "give either omega (rad/s) or rpm, not both");
      if (!t.has("omega") && !t.has("rpm"))
        t.fail("omega",
               "missing key 'omega' " + t.in() + ": a rotation needs omega (rad/s) or rpm");
      m.omega = t.has("omega") ? t.f("omega") : *t.opt_f("rpm") * 2.0 * kPi / 60.0;
    } else {
      m.kind = WallMotion::Kind::translation;
      for (const char* k : {"axis", "center", "omega", "rpm"}) t.reject(k, unused);
      t.require("velocity", "a translation needs a velocity");
      m.velocity = t.v3("velocity");
    }
    return m;
  }

  void read_walls(Scene& s) const {
    UniqueNames names("wall");
    for (const Tbl& t : root_.entries("walls")) {
      Wall w;
      w.name = names.add(t);
      w.mesh = t.s("mesh");
      w.mesh_path = resolve_mesh(t, w.mesh);
      w.mesh_where = t.where("mesh");
      if (t.has("scale") && t.has("units"))
        t.fail("units",
               "'scale' and 'units' both given; units sets the scale (mm = 0.001), give one");
      std::string ext = fs::path(w.mesh_path).extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(),
                     [](unsigned char c) { return std::tolower(c); });
      const bool cad = ext == ".step" || ext == ".stp" || ext == ".iges" || ext == ".igs";
      if (cad && t.has("units"))
        t.fail("units",
               "a STEP or IGES file states its own length unit, which wetsep converts to metres; "
               "remove 'units'");
      if (!cad && t.has("tolerance"))
        t.fail("tolerance", "the tessellation tolerance is for STEP and IGES files only");
      if (t.has("part")) w.part = t.s("part");
      if (t.has("tolerance")) w.tolerance = t.f("tolerance");
      if (t.has("weld_tolerance")) w.weld_tolerance = t.f("weld_tolerance");
      const std::string side = t.s("fluid_side");
      w.fluid_side = side == "inside"    ? Wall::FluidSide::inside
                     : side == "outside" ? Wall::FluidSide::outside
                                         : Wall::FluidSide::normals;
      w.check_scale = t.b("check_scale");
      if (t.has("units")) {
        const std::string u = t.s("units");
        w.scale = u == "mm" ? 0.001 : u == "cm" ? 0.01 : u == "in" ? 0.0254 : 1.0;
      } else {
        w.scale = t.f("scale");
      }
      if (const Tbl r = t.sub("rotate_deg"); r.present()) {
        const Vec3 axis = r.v3("axis");
        if (axis.norm() == 0.0) r.fail("axis", "the rotation axis must be non-zero");
        w.rotate_axis = axis.normalized();
        w.rotate_angle = r.f("angle") * kPi / 180.0;
      }
      w.translate = t.v3("translate");
      if (!s.classes.empty())
        t.require("material", "walls need a material when the case has solid particles");
      if (t.has("material")) {
        w.material = t.s("material");
        check_material(t, "material", w.material);
      }
      w.output = t.b("output");
      w.motion = read_motion(t.sub("motion"));
      w.where = t.where();
      s.walls.push_back(std::move(w));
    }
  }

  void read_removal(Scene& s) const {
    UniqueNames names("removal zone");
    for (const Tbl& t : root_.entries("removal")) {
      RemovalZone z;
      z.name = names.add(t);
      z.box = read_box(t.sub("box"));
      z.where = t.where();
      const std::string product = t.s("product");
      z.product = product == "sink"    ? RemovalZone::Product::sink
                  : product == "float" ? RemovalZone::Product::float_product
                                       : RemovalZone::Product::none;
      s.removal_zones.push_back(std::move(z));
    }
  }

  void read_fluid(Scene& s) const {
    const Tbl t = root_.sub("fluid");
    if (!t.present()) return;
    FluidSettings f;
    f.density = t.f("density");
    f.viscosity = t.f("viscosity");
    f.spacing = t.f("spacing");
    f.smoothing_ratio = t.f("smoothing_ratio");
    f.kernel = t.s("kernel");
    f.gamma = t.f("gamma");
    f.sound_speed = t.opt_f("sound_speed");
    f.max_velocity = t.opt_f("max_velocity");
    if (f.sound_speed) {
      t.reject("max_velocity", "is not used when sound_speed is given; give one of them");
      t.reject("sound_speed_factor", "is not used when sound_speed is given");
    }
    f.sound_speed_factor = t.f("sound_speed_factor");
    f.time_step = t.opt_f("time_step");
    if (f.time_step) {
      f.time_step_where = t.where("time_step");
      t.reject("time_step_factor", "is not used when time_step is given");
    }
    f.time_step_factor = t.f("time_step_factor");
    f.density_diffusion = t.s("density_diffusion");
    if (f.density_diffusion == "none")
      t.reject("diffusion_delta", "is only used when density_diffusion is not \"none\"");
    f.diffusion_delta = t.f("diffusion_delta");
    f.artificial_viscosity = t.f("artificial_viscosity");
    f.wall_artificial_viscosity = t.s("wall_artificial_viscosity");
    f.boundary = t.s("boundary");
    f.boundary_layers = t.i32("boundary_layers");
    f.output_boundary = t.b("output_boundary");
    std::vector<std::string> wall_names;
    for (const Wall& w : s.walls) wall_names.push_back(w.name);
    for (const Tbl& e : t.entries("fill")) {
      FluidFillRegion r;
      const Tbl b = e.sub("box");
      if (b.present() == e.has("wall"))
        e.fail_table("give either 'box' or 'wall' " + e.in() + " (exactly one)");
      if (b.present()) {
        r.kind = FluidFillRegion::Kind::box;
        r.box = read_box(b);
      } else {
        r.kind = FluidFillRegion::Kind::wall;
        r.wall = e.s("wall");
        if (std::find(wall_names.begin(), wall_names.end(), r.wall) == wall_names.end())
          e.fail("wall",
                 "no wall named '" + r.wall + "'" +
                     (wall_names.empty() ? std::string("; no [[walls]] are defined")
                                         : suggestion(r.wall, wall_names, "defined walls are")));
      }
      r.level = e.opt_f("level");
      r.where = e.where();
      f.fills.push_back(std::move(r));
    }
    f.where = t.where();
    s.fluid = std::move(f);
  }

  void read_separation(Scene& s) const {
    const Tbl t = root_.sub("separation");
    s.separation.height = t.opt_f("height");
    s.separation.criterion = t.f("criterion");
    s.separation.where = t.where();
    if (t.present() && (!s.fluid || s.classes.empty()))
      t.fail_table("[separation] needs both [fluid] and solid particle classes");
  }

  void read_coupling(Scene& s) const {
    const Tbl t = root_.sub("coupling");
    CouplingSettings& c = s.coupling;
    c.enabled = t.b("enabled");
    c.drag = t.s("drag");
    c.averaging_length = t.opt_f("averaging_length");
    c.min_fluid_fraction = t.f("min_fluid_fraction");
    c.drag_force = t.b("drag_force");
    c.pressure_gradient_force = t.b("pressure_gradient_force");
    c.back_reaction = t.b("back_reaction");
    c.undisturbed = t.b("undisturbed");
    c.mean_pressure_gradient = t.s("mean_pressure_gradient");
    c.free_surface = t.s("free_surface");
    c.where = t.where();
    if (!t.present()) return;
    if (!s.fluid || s.classes.empty())
      t.fail_table("[coupling] needs both [fluid] and solid particle classes");
    if (c.mean_pressure_gradient == "mixture_weight") {
      bool along = false;
      for (int a = 0; a < 3; ++a) along = along || (s.run.periodic[a] && s.run.gravity[a] != 0.0);
      if (!along)
        t.fail("mean_pressure_gradient",
               "mixture_weight needs gravity along a periodic axis (run.periodic)");
    }
  }

  void read_output(Scene& s) const {
    const Tbl o = root_.sub("output");
    s.output.directory = o.has("directory") ? o.s("directory") : "out/" + s.name;
    s.output.interval = o.f("interval");
    s.output.compression = o.s("compression");
    s.output.walls = o.b("walls");
  }

  void read_probes(Scene& s) const {
    UniqueNames names("probe");
    for (const Tbl& t : root_.entries("probes")) {
      Probe p;
      p.name = names.add(t);
      p.kind = t.s("kind") == "pressure" ? Probe::Kind::pressure : Probe::Kind::height;
      p.position = t.v3("position");
      p.where = t.where();
      if (!s.fluid) t.fail("kind", "a probe of the water needs a [fluid]");
      s.probes.push_back(std::move(p));
    }
    const Tbl o = root_.sub("output");
    s.output.probe_interval = o.has("probe_interval") ? o.f("probe_interval") : s.output.interval;
  }

  void read_checkpoint(Scene& s) const {
    const Tbl c = root_.sub("checkpoint");
    s.checkpoint.interval = c.f("interval");
    s.checkpoint.keep = c.i32("keep");
  }

  std::string file_;
  Tbl root_;
  std::vector<std::string> material_names_;
};

}  // namespace

namespace {
// Lay `over` onto `base` key by key: tables merge, arrays of tables of the same length merge
// entry by entry (a profile's [[walls]] changes the case's walls in order), any other value
// replaces.
void overlay(toml::table& base, const toml::table& over) {
  for (const auto& [key, node] : over) {
    toml::table* b = base[key].as_table();
    toml::array* ba = base[key].as_array();
    const toml::array* oa = node.as_array();
    if (const toml::table* o = node.as_table(); o && b) {
      overlay(*b, *o);
    } else if (ba && oa && ba->size() == oa->size() && ba->is_array_of_tables() &&
               oa->is_array_of_tables()) {
      for (std::size_t k = 0; k < ba->size(); ++k)
        overlay(*ba->get(k)->as_table(), *oa->get(k)->as_table());
    } else {
      base.insert_or_assign(key, node);
    }
  }
}

// Take [profiles] out of the root and apply the one named (if any).
void apply_profile(toml::table& root, const std::string& path, const std::string& profile) {
  toml::table profiles;
  if (toml::node* n = root.get("profiles")) {
    if (!n->is_table()) raise(path, n->source(), "profiles", "must be a table of tables");
    profiles = *n->as_table();
    root.erase("profiles");
  }
  std::vector<std::string> names;
  for (const auto& [key, node] : profiles) {
    if (!node.is_table())
      raise(path, node.source(), "profiles." + std::string(key.str()),
            "a profile must be a table ([profiles." + std::string(key.str()) + "])");
    names.emplace_back(key.str());
  }
  if (profile.empty()) return;
  const toml::table* chosen = profiles[profile].as_table();
  if (!chosen) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InputError(
        path, 0, 0, "profiles",
        "no profile '" + profile + "' in this case" +
            (names.empty() ? std::string(" (it defines none)") : "; it defines: " + list));
  }
  overlay(root, *chosen);
}
}  // namespace

Scene load_case_from_string(const std::string& text, const std::string& path,
                            const std::string& profile) {
  toml::table root;
  try {
    root = toml::parse(std::string_view(text), std::string_view(path));
  } catch (const toml::parse_error& e) {
    raise(path, e.source(), "", "TOML syntax error: " + std::string(e.description()));
  }
  apply_profile(root, path, profile);
  Scene scene = Reader(path, root).read();
  scene.source_path = path;
  scene.profile = profile;
  scene.checksum = fnv1a64_hex(profile.empty() ? text : text + "\n[profile] " + profile);
  return scene;
}

Scene load_case(const std::string& path, const std::string& profile) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw InputError(path, 0, 0, "", "cannot read case file: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path, 0, 0, "", "cannot open case file: " + std::string(std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path, 0, 0, "", "cannot read case file");
  return load_case_from_string(text.str(), path, profile);
}

std::string case_reference_markdown() {
  return schema::reference_markdown();
}

}  // namespace wetsep
