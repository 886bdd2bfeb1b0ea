// The case-file reader: the shipped case loads, every family of input error names the right file,
// line, column and key, conversions and defaults are applied, and docs/case_reference.md is the
// text generated from the schema.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/scene/schema.hpp"

namespace fs = std::filesystem;
using namespace wetsep;

namespace {

using test::read_text;

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// A fresh directory under the system temp dir, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path = fs::temp_directory_path() /
           ("wetsep_scene_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

const char* kStandInStl =
    "solid standin\n"
    "  facet normal 0 0 1\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 1 0 0\n"
    "      vertex 0 1 0\n"
    "    endloop\n"
    "  endfacet\n"
    "endsolid standin\n";

// A valid case; tests replace or insert single lines, so the line numbers below are exact.
const std::string kBase =
    "[case]\n"                                                                     // 1
    "name = \"t\"\n"                                                               // 2
    "\n"                                                                           // 3
    "[run]\n"                                                                      // 4
    "end_time = 0.5\n"                                                             // 5
    "\n"                                                                           // 6
    "[[materials]]\n"                                                              // 7
    "name = \"particle\"\n"                                                        // 8
    "restitution = 0.5\n"                                                          // 9
    "poisson_ratio = 0.3\n"                                                        // 10
    "\n"                                                                           // 11
    "[[materials]]\n"                                                              // 12
    "name = \"steel\"\n"                                                           // 13
    "\n"                                                                           // 14
    "[[solids.class]]\n"                                                           // 15
    "name = \"light\"\n"                                                           // 16
    "density = 800.0\n"                                                            // 17
    "diameter = 0.004\n"                                                           // 18
    "material = \"particle\"\n"                                                    // 19
    "count = 10\n"                                                                 // 20
    "insertion = { region = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] } }\n"  // 21
    "\n"                                                                           // 22
    "[[walls]]\n"                                                                  // 23
    "name = \"tank\"\n"                                                            // 24
    "mesh = \"tank.stl\"\n"                                                        // 25
    "material = \"steel\"\n";                                                      // 26

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

// Line `n` (1-based) replaced by `line`.
std::string with_line(const std::string& text, int n, const std::string& line) {
  auto lines = split_lines(text);
  lines.at(n - 1) = line;
  return join_lines(lines);
}

// `more` inserted after line `n` (0 = at the start); its first line becomes line n + 1.
std::string insert_after(const std::string& text, int n, const std::string& more) {
  auto lines = split_lines(text);
  auto extra = split_lines(more);
  lines.insert(lines.begin() + n, extra.begin(), extra.end());
  return join_lines(lines);
}

class CaseFile : public ::testing::Test {
 protected:
  void SetUp() override { write_file(dir_.path / "tank.stl", kStandInStl); }

  std::string case_path() const { return (dir_.path / "case.toml").string(); }
  Scene load(const std::string& text) const { return load_case_from_string(text, case_path()); }

  // Loading `text` must fail with an InputError at file:line:column, key, containing `fragment`.
  void expect_error(const std::string& text, int line, int column, const std::string& key,
                    const std::string& fragment) const {
    try {
      load(text);
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), case_path()) << what;
      EXPECT_EQ(e.line(), line) << what;
      EXPECT_EQ(e.column(), column) << what;
      EXPECT_EQ(e.key(), key) << what;
      EXPECT_NE(what.find(fragment), std::string::npos)
          << "message lacks \"" << fragment << "\": " << what;
      EXPECT_EQ(what.rfind(case_path() + ":" + std::to_string(line) + ":", 0), 0u) << what;
      return;
    }
    ADD_FAILURE() << "no InputError for:\n" << text;
  }

  TempDir dir_;
};

// ---------------------------------------------------------------------------- the shipped case

TEST(SceneCaseFileShipped, DryDropLoadsWithExpectedValues) {
  const fs::path source = fs::path(WETSEP_SOURCE_DIR) / "cases" / "dry_drop.toml";
  ASSERT_TRUE(fs::exists(source)) << source;
  fs::path case_path = source;
  TempDir tmp;
  if (!fs::exists(fs::path(WETSEP_SOURCE_DIR) / "geometry" / "tank.stl")) {
    // The tank mesh is not in the repository yet: the same file in a copy of the layout.
    case_path = tmp.path / "cases" / "dry_drop.toml";
    write_file(case_path, read_text(source));
    write_file(tmp.path / "geometry" / "tank.stl", kStandInStl);
  }
  const Scene s = load_case(case_path.string());

  EXPECT_EQ(s.name, "dry_drop");
  EXPECT_NE(s.description.find("1000 spheres"), std::string::npos);
  EXPECT_EQ(s.source_path, case_path.string());
  EXPECT_EQ(s.checksum, load_case_from_string(read_text(source), case_path.string()).checksum);
  EXPECT_DOUBLE_EQ(s.run.end_time, 1.0);
  EXPECT_FALSE(s.run.time_step.has_value());
  EXPECT_DOUBLE_EQ(s.run.rayleigh_fraction, 0.2);
  EXPECT_EQ(s.run.gravity, Vec3(0.0, 0.0, -9.81));
  EXPECT_EQ(s.run.seed, 1u);
  EXPECT_EQ(s.contact.normal, "hertz");
  EXPECT_EQ(s.contact.tangential, "mindlin");
  EXPECT_EQ(s.contact.rolling, "none");

  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[0].name, "particle");
  EXPECT_EQ(s.materials[1].name, "steel_wall");
  for (const Material& m : s.materials) {
    EXPECT_DOUBLE_EQ(m.young_modulus, 1.0e7);
    EXPECT_DOUBLE_EQ(m.poisson_ratio, 0.3);
    EXPECT_DOUBLE_EQ(m.restitution, 0.5);
    EXPECT_DOUBLE_EQ(m.friction, 0.5);
    EXPECT_DOUBLE_EQ(m.rolling_friction, 0.0);
  }
  EXPECT_EQ(s.materials[0].where.line, 21);
  EXPECT_EQ(s.material_index("steel_wall"), 1);

  ASSERT_EQ(s.classes.size(), 2u);
  EXPECT_EQ(s.classes[0].name, "light");
  EXPECT_EQ(s.classes[1].name, "heavy");
  EXPECT_DOUBLE_EQ(s.classes[0].density, 800.0);
  EXPECT_DOUBLE_EQ(s.classes[1].density, 1200.0);
  for (const ParticleClass& c : s.classes) {
    EXPECT_EQ(c.size.kind, SizeDistribution::Kind::fixed);
    EXPECT_DOUBLE_EQ(c.size.diameter, 0.004);
    EXPECT_EQ(c.material, "particle");
    EXPECT_EQ(c.count, 500);
    EXPECT_EQ(c.insertion.kind, Insertion::Kind::at_start);
    EXPECT_EQ(c.insertion.region.min, Vec3(0.002, 0.002, 0.105));
    EXPECT_EQ(c.insertion.region.max, Vec3(0.098, 0.038, 0.145));
    EXPECT_EQ(c.insertion.max_attempts, 1000);
  }
  ASSERT_EQ(s.walls.size(), 1u);
  const Wall& w = s.walls[0];
  EXPECT_EQ(w.name, "tank");
  EXPECT_EQ(w.mesh, "../geometry/tank.stl");
  EXPECT_EQ(
      fs::path(w.mesh_path),
      fs::absolute(case_path.parent_path() / ".." / "geometry" / "tank.stl").lexically_normal());
  EXPECT_TRUE(fs::path(w.mesh_path).is_absolute());
  EXPECT_EQ(w.mesh_where.key, "walls[0].mesh");
  EXPECT_DOUBLE_EQ(w.scale, 1.0);
  EXPECT_EQ(w.material, "steel_wall");
  EXPECT_EQ(w.motion.kind, WallMotion::Kind::fixed);
  EXPECT_TRUE(s.removal_zones.empty());
  EXPECT_EQ(s.output.directory, "out/dry_drop");
  EXPECT_DOUBLE_EQ(s.output.interval, 0.01);
  EXPECT_EQ(s.output.compression, "lz4");
  EXPECT_DOUBLE_EQ(s.checkpoint.interval, 0.25);
  EXPECT_EQ(s.checkpoint.keep, 2);
}

TEST_F(CaseFile, BaseCaseLoads) {
  const Scene s = load(kBase);
  EXPECT_EQ(s.name, "t");
  ASSERT_EQ(s.walls.size(), 1u);
  EXPECT_EQ(fs::path(s.walls[0].mesh_path), dir_.path / "tank.stl");
  EXPECT_EQ(s.classes.at(0).where.line, 15);
  EXPECT_EQ(s.classes.at(0).where.key, "solids.class[0]");
  EXPECT_EQ(s.walls[0].mesh_where.line, 25);
  EXPECT_EQ(s.walls[0].mesh_where.column, 8);
}

// ---------------------------------------------------------------------------- error families

TEST_F(CaseFile, MissingFileIsNamed) {
  const std::string path = (dir_.path / "nothere.toml").string();
  try {
    load_case(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("cannot open case file"), std::string::npos);
    EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
  }
}

TEST_F(CaseFile, LoadCaseReadsTheFile) {
  write_file(case_path(), kBase);
  const Scene from_file = load_case(case_path());
  EXPECT_EQ(from_file.checksum, load(kBase).checksum);
  EXPECT_EQ(from_file.source_path, case_path());
}

TEST_F(CaseFile, SyntaxErrorHasTomlLineAndColumn) {
  expect_error(with_line(kBase, 17, "density = = 800.0"), 17, 11, "", "TOML syntax error");
  // An unclosed array runs on over the blank line 7: toml++ stops at the header on line 8.
  expect_error(insert_after(kBase, 5, "gravity = [0.0, 0.0, -9.81"), 8, 1, "",
               "TOML syntax error: Error while parsing array");
}

TEST_F(CaseFile, UnknownKeySuggestsNearest) {
  expect_error(with_line(kBase, 5, "end_tme = 1.0"), 5, 1, "run.end_tme",
               "unknown key 'end_tme' in [run]; did you mean 'end_time'?");
  expect_error(
      with_line(kBase, 21,
                "insertion = { region = { mni = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] } }"),
      21, 26, "solids.class[0].insertion.region.mni",
      "unknown key 'mni' in [solids.class[0].insertion.region]; did you mean 'min'?");
  expect_error(with_line(kBase, 10, "poison_ratio = 0.3"), 10, 1, "materials[0].poison_ratio",
               "did you mean 'poisson_ratio'?");
  expect_error(insert_after(kBase, 5, "\"domain.min\" = [0, 0, 0]"), 6, 1, "run.domain.min",
               "unknown key 'domain.min' in [run]");
  // Nothing close: the valid keys are listed.
  expect_error(insert_after(kBase, 2, "[turbulence]\nmodel = \"les\""), 3, 2, "turbulence",
               "unknown key 'turbulence' at the top level; valid keys are: case, run,");
}

TEST_F(CaseFile, WrongTypeNamesExpectedAndFound) {
  expect_error(with_line(kBase, 5, "end_time = \"long\""), 5, 12, "run.end_time",
               "expected float, found string");
  expect_error(with_line(kBase, 20, "count = 10.0"), 20, 9, "solids.class[0].count",
               "expected integer, found float");
  expect_error(insert_after(kBase, 26, "output = \"yes\""), 27, 10, "walls[0].output",
               "expected bool, found string");
  expect_error("[run]\nend_time = 1.0\n[materials]\nname = \"a\"\n", 3, 1, "materials",
               "expected array of tables, found table; write each entry as [[materials]]");
  // Integers are accepted where floats are expected.
  EXPECT_DOUBLE_EQ(load(with_line(kBase, 5, "end_time = 2")).run.end_time, 2.0);
}

TEST_F(CaseFile, OutOfRange) {
  expect_error(with_line(kBase, 17, "density = -800.0"), 17, 11, "solids.class[0].density",
               "out of range: must be > 0, got -800.0");
  expect_error(with_line(kBase, 9, "restitution = 1.5"), 9, 15, "materials[0].restitution",
               "must be in (0, 1], got 1.5");
  expect_error(with_line(kBase, 9, "restitution = 0.0"), 9, 15, "materials[0].restitution",
               "must be in (0, 1]");
  expect_error(with_line(kBase, 10, "poisson_ratio = 0.5"), 10, 17, "materials[0].poisson_ratio",
               "must be in [0, 0.5)");
  expect_error(with_line(kBase, 5, "end_time = 0.0"), 5, 12, "run.end_time", "must be > 0");
  expect_error(with_line(kBase, 20, "count = -1"), 20, 9, "solids.class[0].count",
               "must be >= 0, got -1");
  expect_error(insert_after(kBase, 5, "time_step = -1e-5"), 6, 13, "run.time_step", "must be > 0");
  expect_error(insert_after(kBase, 26, "[output]\ninterval = 0"), 28, 12, "output.interval",
               "must be > 0");
  expect_error(insert_after(kBase, 5, "rayleigh_fraction = 0.7"), 6, 21, "run.rayleigh_fraction",
               "must be in (0, 0.5]");
}

TEST_F(CaseFile, NotANumberRejected) {
  expect_error(with_line(kBase, 17, "density = nan"), 17, 11, "solids.class[0].density",
               "must be a finite number");
}

TEST_F(CaseFile, BoxMinMustBeBelowMax) {
  expect_error(
      with_line(kBase, 21,
                "insertion = { region = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, -0.1] } }"),
      21, 55, "solids.class[0].insertion.region.max",
      "must be greater than min in every component; z: max -0.1 <= min 0.0");
  expect_error(
      insert_after(kBase, 26,
                   "[[removal]]\nname = \"r\"\nbox = { min = [0, 0, 1], max = [1, 1, 1] }"),
      29, 32, "removal[0].box.max", "z: max 1.0 <= min 1.0");
}

TEST_F(CaseFile, MissingRequiredKeyNamesTable) {
  expect_error(with_line(kBase, 5, ""), 4, 1, "run.end_time",
               "missing required key 'end_time' in [run]");
  expect_error(with_line(kBase, 17, ""), 15, 1, "solids.class[0].density",
               "missing required key 'density' in [solids.class[0]]");
  expect_error(with_line(with_line(kBase, 4, ""), 5, ""), 1, 1, "run",
               "missing required table 'run' at the top level");
  expect_error(with_line(kBase, 21, "insertion = { region = { min = [0.0, 0.0, 0.0] } }"), 21, 24,
               "solids.class[0].insertion.region.max",
               "missing required key 'max' in [solids.class[0].insertion.region]");
}

TEST_F(CaseFile, UndefinedMaterialSuggestsNearest) {
  expect_error(with_line(kBase, 19, "material = \"partcle\""), 19, 12, "solids.class[0].material",
               "undefined material 'partcle'; did you mean 'particle'?");
  expect_error(with_line(kBase, 26, "material = \"steal\""), 26, 12, "walls[0].material",
               "undefined material 'steal'; did you mean 'steel'?");
  expect_error(with_line(kBase, 26, "material = \"concrete\""), 26, 12, "walls[0].material",
               "defined materials are: particle, steel");
  expect_error(
      insert_after(kBase, 14, "[[pairs]]\nmaterials = [\"particle\", \"stel\"]\nfriction = 0.2"),
      16, 13, "pairs[0].materials", "did you mean 'steel'?");
}

TEST_F(CaseFile, MissingMeshFile) {
  expect_error(with_line(kBase, 25, "mesh = \"nothere.stl\""), 25, 8, "walls[0].mesh",
               "mesh file not found: " + (dir_.path / "nothere.stl").string());
  fs::create_directories(dir_.path / "adir");
  expect_error(with_line(kBase, 25, "mesh = \"adir\""), 25, 8, "walls[0].mesh", "is not a file");
}

TEST_F(CaseFile, MeshResolvedAgainstCaseDirectory) {
  write_file(dir_.path / "geometry" / "drum.stl", kStandInStl);
  const std::string text = with_line(kBase, 25, "mesh = \"geometry/../geometry/drum.stl\"");
  const Scene s = load(text);  // the working directory is not the case's directory
  EXPECT_EQ(fs::path(s.walls.at(0).mesh_path), dir_.path / "geometry" / "drum.stl");
  EXPECT_EQ(s.walls[0].mesh, "geometry/../geometry/drum.stl");
}

TEST_F(CaseFile, ScaleAndUnitsInconsistent) {
  expect_error(insert_after(kBase, 26, "scale = 0.001\nunits = \"mm\""), 28, 9, "walls[0].units",
               "'scale' and 'units' both given");
}

TEST_F(CaseFile, BadVec3NamesKey) {
  expect_error(with_line(kBase, 6, "gravity = [0.0, -9.81]"), 6, 11, "run.gravity",
               "expected vec3 (array of 3 numbers), found array of 2 elements");
  expect_error(with_line(kBase, 6, "gravity = [0.0, \"down\", -9.81]"), 6, 17, "run.gravity",
               "element 2 is a string");
  expect_error(with_line(kBase, 6, "gravity = -9.81"), 6, 11, "run.gravity",
               "expected vec3 (array of 3 numbers), found float");
  expect_error(insert_after(kBase, 26, "translate = [0, 0, 0, 1]"), 27, 13, "walls[0].translate",
               "found array of 4 elements");
}

TEST_F(CaseFile, DuplicateNames) {
  expect_error(with_line(kBase, 13, "name = \"particle\""), 13, 8, "materials[1].name",
               "duplicate material name 'particle' (first defined on line 8)");
  expect_error(insert_after(kBase, 21,
                            "[[solids.class]]\nname = \"light\"\ndensity = 1.0\ndiameter = 0.004\n"
                            "material = \"particle\"\ncount = 1\n"
                            "insertion = { region = { min = [0, 0, 0], max = [1, 1, 1] } }"),
               23, 8, "solids.class[1].name",
               "duplicate class name 'light' (first defined on line 16)");
  expect_error(kBase + "[[walls]]\nname = \"tank\"\nmesh = \"tank.stl\"\nmaterial = \"steel\"\n",
               28, 8, "walls[1].name", "duplicate wall name 'tank' (first defined on line 24)");
  expect_error(with_line(kBase, 16, "name = \"light one\""), 16, 8, "solids.class[0].name",
               "letters, digits");
}

TEST_F(CaseFile, BadEnumValue) {
  expect_error(insert_after(kBase, 6, "[contact]\nnormal = \"hertzz\""), 8, 10, "contact.normal",
               "unknown value 'hertzz'; expected one of: hertz, linear; did you mean 'hertz'?");
  expect_error(kBase + "[output]\ncompression = \"gzip\"\n", 28, 15, "output.compression",
               "expected one of: none, lz4, zlib");
  expect_error(insert_after(kBase, 26, "units = \"km\""), 27, 9, "walls[0].units",
               "expected one of: m, mm, cm, in");
}

// ---------------------------------------------------------------------------- semantics

TEST_F(CaseFile, UnitsSetScale) {
  EXPECT_DOUBLE_EQ(load(insert_after(kBase, 26, "units = \"mm\"")).walls.at(0).scale, 0.001);
  EXPECT_DOUBLE_EQ(load(insert_after(kBase, 26, "units = \"cm\"")).walls.at(0).scale, 0.01);
  EXPECT_DOUBLE_EQ(load(insert_after(kBase, 26, "units = \"in\"")).walls.at(0).scale, 0.0254);
  EXPECT_DOUBLE_EQ(load(insert_after(kBase, 26, "units = \"m\"")).walls.at(0).scale, 1.0);
  EXPECT_DOUBLE_EQ(load(insert_after(kBase, 26, "scale = 0.001")).walls.at(0).scale, 0.001);
}

TEST_F(CaseFile, WallPlacement) {
  const Scene s = load(insert_after(
      kBase, 26, "rotate_deg = { axis = [0, 0, 2], angle = 90 }\ntranslate = [1, 2, 3]"));
  const Wall& w = s.walls.at(0);
  EXPECT_EQ(w.rotate_axis, Vec3(0, 0, 1));
  EXPECT_DOUBLE_EQ(w.rotate_angle, kPi / 2);
  EXPECT_EQ(w.translate, Vec3(1, 2, 3));
  expect_error(insert_after(kBase, 26, "rotate_deg = { axis = [0, 0, 0], angle = 90 }"), 27, 23,
               "walls[0].rotate_deg.axis", "must be non-zero");
}

TEST_F(CaseFile, RotationMotion) {
  const Scene s = load(insert_after(
      kBase, 26,
      "motion = { type = \"rotation\", axis = [0, 2, 0], center = [0.1, 0, 0.1], rpm = 30 }"));
  const WallMotion& m = s.walls.at(0).motion;
  EXPECT_EQ(m.kind, WallMotion::Kind::rotation);
  EXPECT_NEAR(m.omega, kPi, 1e-15);  // 30 rpm = pi rad/s
  EXPECT_EQ(m.axis, Vec3(0, 1, 0));
  EXPECT_EQ(m.center, Vec3(0.1, 0, 0.1));
  const Scene s2 = load(insert_after(
      kBase, 26,
      "motion = { type = \"rotation\", axis = [1, 0, 0], omega = -2, ramp_time = 0.5 }"));
  EXPECT_DOUBLE_EQ(s2.walls.at(0).motion.omega, -2.0);
  EXPECT_DOUBLE_EQ(s2.walls.at(0).motion.ramp_time, 0.5);

  expect_error(
      insert_after(kBase, 26,
                   "motion = { type = \"rotation\", axis = [0, 1, 0], omega = 1, rpm = 5 }"),
      27, 66, "walls[0].motion.rpm", "either omega (rad/s) or rpm, not both");
  expect_error(insert_after(kBase, 26, "motion = { type = \"rotation\", axis = [0, 1, 0] }"), 27,
               10, "walls[0].motion.omega", "a rotation needs omega (rad/s) or rpm");
  expect_error(insert_after(kBase, 26, "motion = { type = \"rotation\", rpm = 5 }"), 27, 10,
               "walls[0].motion.axis", "a rotation needs an axis");
  expect_error(
      insert_after(kBase, 26, "motion = { type = \"rotation\", axis = [0, 0, 0], rpm = 5 }"), 27,
      38, "walls[0].motion.axis", "must be non-zero");
  expect_error(insert_after(kBase, 26,
                            "motion = { type = \"rotation\", axis = [0, 1, 0], rpm = 5, "
                            "velocity = [1, 0, 0] }"),
               27, 69, "walls[0].motion.velocity", "is not used by motion type \"rotation\"");
}

TEST_F(CaseFile, TranslationAndFixedMotion) {
  const Scene s = load(
      insert_after(kBase, 26, "[walls.motion]\ntype = \"translation\"\nvelocity = [0, 0, -0.1]"));
  EXPECT_EQ(s.walls.at(0).motion.kind, WallMotion::Kind::translation);
  EXPECT_EQ(s.walls.at(0).motion.velocity, Vec3(0, 0, -0.1));
  expect_error(insert_after(kBase, 26, "[walls.motion]\ntype = \"translation\""), 27, 1,
               "walls[0].motion.velocity", "a translation needs a velocity");
  expect_error(insert_after(kBase, 26, "motion = { rpm = 5 }"), 27, 18, "walls[0].motion.rpm",
               "is not used by motion type \"fixed\"");
}

TEST_F(CaseFile, ParticleMustFitRegion) {
  expect_error(
      with_line(kBase, 21,
                "insertion = { region = { min = [0.0, 0.0, 0.0], max = [0.1, 0.003, 0.1] } }"),
      21, 24, "solids.class[0].insertion.region",
      "the region is 0.003 m wide in y, less than the particle diameter 0.004 m");
}

TEST_F(CaseFile, DiameterOrSize) {
  expect_error(
      insert_after(kBase, 18, "size = { distribution = \"uniform\", min = 0.003, max = 0.005 }"),
      19, 8, "solids.class[0].size", "either 'diameter' or a 'size' distribution, not both");
  expect_error(with_line(kBase, 18, ""), 15, 1, "solids.class[0]",
               "needs either 'diameter' or a 'size' distribution");

  const Scene u =
      load(with_line(kBase, 18, "size = { distribution = \"uniform\", min = 0.003, max = 0.005 }"));
  const SizeDistribution& du = u.classes.at(0).size;
  EXPECT_EQ(du.kind, SizeDistribution::Kind::uniform);
  EXPECT_DOUBLE_EQ(du.min, 0.003);
  EXPECT_DOUBLE_EQ(du.max, 0.005);
  EXPECT_DOUBLE_EQ(du.max_diameter(), 0.005);

  const Scene n = load(
      with_line(kBase, 18, "size = { distribution = \"normal\", mean = 0.004, std = 0.0005 }"));
  const SizeDistribution& dn = n.classes.at(0).size;
  EXPECT_EQ(dn.kind, SizeDistribution::Kind::normal);
  EXPECT_DOUBLE_EQ(dn.min, 0.0025);  // mean -/+ 3 std by default
  EXPECT_DOUBLE_EQ(dn.max, 0.0055);

  expect_error(with_line(kBase, 18, "size = { distribution = \"uniform\", min = 0.003 }"), 18, 8,
               "solids.class[0].size.max", "distribution \"uniform\" needs min and max");
  expect_error(
      with_line(kBase, 18,
                "size = { distribution = \"uniform\", min = 0.003, max = 0.005, mean = 0.004 }"),
      18, 69, "solids.class[0].size.mean", "is not used by distribution \"uniform\"");
  expect_error(
      with_line(kBase, 18, "size = { distribution = \"lognormal\", mean = 0.004, std = 0.002 }"),
      18, 8, "solids.class[0].size.min", "is not positive; give min > 0");
  expect_error(
      with_line(kBase, 18, "size = { distribution = \"gamma\", mean = 0.004, std = 0.002 }"), 18,
      25, "solids.class[0].size.distribution", "expected one of: uniform, normal, lognormal");
}

TEST_F(CaseFile, RateInsertion) {
  const std::string region = "region = { min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.1] }";
  const Scene s = load(with_line(kBase, 21,
                                 "insertion = { " + region +
                                     ", rate = 100, start = 0.1, end = 0.3, "
                                     "velocity = [0, 0, -1] }"));
  const Insertion& in = s.classes.at(0).insertion;
  EXPECT_EQ(in.kind, Insertion::Kind::rate);
  EXPECT_DOUBLE_EQ(in.rate, 100.0);
  EXPECT_DOUBLE_EQ(in.start, 0.1);
  EXPECT_DOUBLE_EQ(in.end, 0.3);
  EXPECT_EQ(in.velocity, Vec3(0, 0, -1));

  expect_error(with_line(kBase, 21, "insertion = { " + region + ", rate = 100 }"), 21, 13,
               "solids.class[0].insertion.end", "rate insertion needs end");
  expect_error(
      with_line(kBase, 21, "insertion = { " + region + ", rate = 100, start = 0.2, end = 0.2 }"),
      21, 105, "solids.class[0].insertion.end", "must be later than start");
  expect_error(with_line(kBase, 21, "insertion = { " + region + ", rate = 0, end = 1 }"), 21, 81,
               "solids.class[0].insertion.rate", "must be > 0");
  expect_error(with_line(kBase, 21, "insertion = { " + region + ", end = 1 }"), 21, 80,
               "solids.class[0].insertion.end", "is only used with rate insertion");
  expect_error(with_line(kBase, 21, "insertion = { " + region + ", kind = \"rate\" }"), 21, 13,
               "solids.class[0].insertion.rate", "rate insertion needs rate");
}

TEST_F(CaseFile, RunSettings) {
  const Scene s =
      load(insert_after(kBase, 5,
                        "time_step = 1e-5\ngravity = [0, -9.81, 0]\nseed = 42\nthreads = 4\n"
                        "domain = { min = [-1, -1, -1], max = [1, 1, 1] }"));
  EXPECT_EQ(s.run.time_step, 1e-5);
  EXPECT_EQ(s.run.gravity, Vec3(0, -9.81, 0));
  EXPECT_FALSE(s.run.up.has_value());
  EXPECT_EQ(up_of(s.run), (UpAxis{1, 1}));  // -gravity: y up
  EXPECT_EQ(s.run.seed, 42u);
  EXPECT_EQ(s.run.threads, 4);
  ASSERT_TRUE(s.run.domain.has_value());
  EXPECT_EQ(s.run.domain->min, Vec3(-1, -1, -1));
  expect_error(insert_after(kBase, 5, "time_step = 1e-5\nrayleigh_fraction = 0.1"), 7, 21,
               "run.rayleigh_fraction", "not used when time_step is given");
  expect_error(insert_after(kBase, 5, "domain = { min = [1, 1, 1], max = [2, 2, 2] }"), 22, 24,
               "solids.class[0].insertion.region", "not inside run.domain");
}

TEST_F(CaseFile, UpAxis) {
  EXPECT_EQ(up_of(load(kBase).run), (UpAxis{2, 1}));  // gravity's default: z up
  const Scene s = load(insert_after(kBase, 5, "gravity = [9.81, 0, 0]\nup = \"-y\""));
  ASSERT_TRUE(s.run.up.has_value());
  EXPECT_EQ(up_of(s.run), (UpAxis{1, -1}));  // as given, whatever gravity says
  EXPECT_EQ(up_of(load(insert_after(kBase, 5, "up = \"x\"")).run), (UpAxis{0, 1}));
  expect_error(insert_after(kBase, 5, "up = \"y-\""), 6, 6, "run.up", "expected one of: x, y, z");
}

TEST_F(CaseFile, ContactSettings) {
  const Scene s = load(insert_after(
      kBase, 6,
      "[contact]\nnormal = \"linear\"\ntangential = \"linear\"\nlinear_stiffness = 1e5\n"
      "tangential_stiffness_ratio = 0.5\nrolling = \"constant_torque\"\nclip_attractive = false"));
  EXPECT_EQ(s.contact.normal, "linear");
  EXPECT_DOUBLE_EQ(s.contact.linear_stiffness, 1e5);
  EXPECT_DOUBLE_EQ(s.contact.tangential_stiffness_ratio, 0.5);
  EXPECT_EQ(s.contact.rolling, "constant_torque");
  EXPECT_FALSE(s.contact.clip_attractive);
  expect_error(insert_after(kBase, 6, "[contact]\nnormal = \"linear\""), 7, 1,
               "contact.linear_stiffness", "needed when normal or tangential is \"linear\"");
  expect_error(insert_after(kBase, 6, "[contact]\nlinear_stiffness = 1e5"), 8, 20,
               "contact.linear_stiffness", "only used when normal or tangential is \"linear\"");
}

TEST_F(CaseFile, PairOverrides) {
  const Scene s = load(insert_after(
      kBase, 14, "[[pairs]]\nmaterials = [\"steel\", \"particle\"]\nrestitution = 0.3"));
  ASSERT_EQ(s.pairs.size(), 1u);
  EXPECT_EQ(s.pairs[0].material_a, "steel");
  EXPECT_EQ(s.pairs[0].material_b, "particle");
  EXPECT_EQ(s.pairs[0].restitution, 0.3);
  EXPECT_FALSE(s.pairs[0].friction.has_value());
  expect_error(insert_after(kBase, 14,
                            "[[pairs]]\nmaterials = [\"steel\", \"particle\"]\nfriction = 0.3\n"
                            "[[pairs]]\nmaterials = [\"particle\", \"steel\"]\nfriction = 0.2"),
               19, 13, "pairs[1].materials",
               "duplicate pair 'particle', 'steel' (first defined on line 16)");
  expect_error(insert_after(kBase, 14, "[[pairs]]\nmaterials = [\"steel\"]\nfriction = 0.3"), 16,
               13, "pairs[0].materials", "expected array of 2 strings, found array of 1 element");
  expect_error(insert_after(kBase, 14, "[[pairs]]\nmaterials = [\"steel\", \"particle\"]"), 15, 1,
               "pairs[0]", "overrides nothing");
}

TEST_F(CaseFile, RemovalZones) {
  const Scene s =
      load(kBase + "[[removal]]\nname = \"outlet\"\nbox = { min = [0, 0, -1], max = [1, 1, 0] }\n");
  ASSERT_EQ(s.removal_zones.size(), 1u);
  EXPECT_EQ(s.removal_zones[0].name, "outlet");
  EXPECT_EQ(s.removal_zones[0].box.max, Vec3(1, 1, 0));
  EXPECT_EQ(s.removal_zones[0].where.line, 27);
}

TEST_F(CaseFile, DefaultsApplied) {
  const Scene s = load("[run]\nend_time = 0.5\n");
  EXPECT_EQ(s.name, "case");  // the file stem
  EXPECT_EQ(s.description, "");
  EXPECT_FALSE(s.run.time_step.has_value());
  EXPECT_DOUBLE_EQ(s.run.rayleigh_fraction, 0.2);
  EXPECT_EQ(s.run.gravity, Vec3(0, 0, -9.81));
  EXPECT_EQ(s.run.seed, 1u);
  EXPECT_EQ(s.run.threads, 0);
  EXPECT_FALSE(s.run.domain.has_value());
  EXPECT_EQ(s.contact.normal, "hertz");
  EXPECT_EQ(s.contact.tangential, "mindlin");
  EXPECT_EQ(s.contact.rolling, "none");
  EXPECT_DOUBLE_EQ(s.contact.tangential_stiffness_ratio, 2.0 / 7.0);
  EXPECT_TRUE(s.contact.clip_attractive);
  EXPECT_TRUE(s.materials.empty() && s.classes.empty() && s.walls.empty() && s.pairs.empty());
  EXPECT_EQ(s.output.directory, "out/case");
  EXPECT_DOUBLE_EQ(s.output.interval, 0.01);
  EXPECT_EQ(s.output.compression, "lz4");
  EXPECT_TRUE(s.output.walls);
  EXPECT_DOUBLE_EQ(s.checkpoint.interval, 0.0);
  EXPECT_EQ(s.checkpoint.keep, 2);

  const Scene b = load(kBase);
  const Material& m = b.materials.at(1);
  EXPECT_DOUBLE_EQ(m.young_modulus, 1.0e7);
  EXPECT_DOUBLE_EQ(m.poisson_ratio, 0.3);
  EXPECT_DOUBLE_EQ(m.restitution, 0.5);
  EXPECT_DOUBLE_EQ(m.friction, 0.5);
  EXPECT_DOUBLE_EQ(m.rolling_friction, 0.0);
  const Insertion& in = b.classes.at(0).insertion;
  EXPECT_EQ(in.kind, Insertion::Kind::at_start);
  EXPECT_EQ(in.velocity, Vec3::Zero());
  EXPECT_EQ(in.max_attempts, 1000);
  const Wall& w = b.walls.at(0);
  EXPECT_DOUBLE_EQ(w.scale, 1.0);
  EXPECT_DOUBLE_EQ(w.rotate_angle, 0.0);
  EXPECT_EQ(w.translate, Vec3::Zero());
  EXPECT_TRUE(w.output);
  EXPECT_EQ(w.motion.kind, WallMotion::Kind::fixed);
  EXPECT_EQ(b.output.directory, "out/t");

  // The defaults are the schema's: the reader takes them from there.
  EXPECT_EQ(std::get<double>(schema::key("run.rayleigh_fraction").default_value),
            s.run.rayleigh_fraction);
  EXPECT_EQ(std::get<std::int64_t>(schema::key("checkpoint.keep").default_value),
            s.checkpoint.keep);
}

TEST_F(CaseFile, OutputDirectoryKeptAsGiven) {
  EXPECT_EQ(load(kBase + "[output]\ndirectory = \"results/a\"\n").output.directory, "results/a");
}

TEST_F(CaseFile, ChecksumIsFnv1a64OfTheBytes) {
  const std::string text = "[run]\nend_time = 0.5\n";
  const Scene a = load(text);
  EXPECT_EQ(a.checksum, "66b8f8b66308add5");  // computed independently
  EXPECT_EQ(load(text).checksum, a.checksum);
  EXPECT_NE(load(text + "# a comment\n").checksum, a.checksum);
  EXPECT_EQ(a.checksum.size(), 16u);
}

TEST_F(CaseFile, ProfileIsLaidOverTheFile) {
  const std::string text = kBase +
                           "\n[profiles.quick.run]\n"
                           "end_time = 0.1\n"
                           "[profiles.quick.output]\n"
                           "interval = 0.05\n";
  const Scene plain = load(text), quick = load_case_from_string(text, case_path(), "quick");
  EXPECT_DOUBLE_EQ(plain.run.end_time, 0.5);
  EXPECT_DOUBLE_EQ(quick.run.end_time, 0.1);
  EXPECT_DOUBLE_EQ(quick.output.interval, 0.05);
  EXPECT_EQ(quick.profile, "quick");
  EXPECT_EQ(quick.classes.size(), 1u);  // the rest is the file's
  EXPECT_NE(quick.checksum, plain.checksum);
  // A key the schema does not know is an error at its line in the profile.
  try {
    load_case_from_string(kBase + "\n[profiles.bad.run]\nend_tme = 0.1\n", case_path(), "bad");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 29) << e.what();
    EXPECT_EQ(e.key(), "run.end_tme") << e.what();
  }
  // An unknown profile names the ones defined.
  try {
    load_case_from_string(text, case_path(), "fine");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "profiles");
    EXPECT_NE(std::string(e.what()).find("no profile 'fine' in this case; it defines: quick"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(CaseFile, SeparationSettings) {
  expect_error(kBase + "[separation]\nheight = 0.05\n", 27, 1, "separation",
               "[separation] needs both [fluid] and solid particle classes");
  expect_error(kBase + "[separation]\ncriterion = 0.4\n", 28, 13, "separation.criterion", "");
}

// ---------------------------------------------------------------------------- schema and docs

TEST(SceneSchema, IsConsistent) {
  std::vector<std::string> seen;
  for (const schema::Key& k : schema::case_schema()) {
    SCOPED_TRACE(k.path);
    EXPECT_EQ(std::count(seen.begin(), seen.end(), k.path), 0) << "duplicate path";
    seen.push_back(k.path);
    EXPECT_FALSE(k.doc.empty());
    if (!k.parent().empty()) {
      std::string parent(k.parent());
      if (parent.size() > 2 && parent.substr(parent.size() - 2) == "[]") {
        parent.resize(parent.size() - 2);
        ASSERT_NE(schema::find_key(parent), nullptr);
        EXPECT_EQ(schema::find_key(parent)->type, schema::Type::table_array);
      } else {
        ASSERT_NE(schema::find_key(parent), nullptr);
        EXPECT_EQ(schema::find_key(parent)->type, schema::Type::table);
      }
    }
    EXPECT_FALSE(k.required && k.has_default());
    const auto& d = k.default_value;
    switch (k.type) {
      case schema::Type::floating:
        if (k.has_default()) {
          ASSERT_TRUE(std::holds_alternative<double>(d));
          EXPECT_TRUE(k.in_range(std::get<double>(d)));
        }
        break;
      case schema::Type::integer:
        if (k.has_default()) {
          ASSERT_TRUE(std::holds_alternative<std::int64_t>(d));
          EXPECT_TRUE(k.in_range(static_cast<double>(std::get<std::int64_t>(d))));
        }
        break;
      case schema::Type::string:
        if (k.has_default()) {
          ASSERT_TRUE(std::holds_alternative<std::string>(d));
          if (!k.choices.empty()) {
            EXPECT_EQ(std::count(k.choices.begin(), k.choices.end(), std::get<std::string>(d)), 1);
          }
        }
        break;
      case schema::Type::boolean:
        if (k.has_default()) {
          EXPECT_TRUE(std::holds_alternative<bool>(d));
        }
        break;
      case schema::Type::vec3:
        if (k.has_default()) {
          EXPECT_TRUE((std::holds_alternative<std::array<double, 3>>(d)));
        }
        break;
      default:
        EXPECT_FALSE(k.has_default());
        break;
    }
  }
  EXPECT_EQ(schema::nearest("end_tme", {"end_time", "time_step"}), "end_time");
  EXPECT_EQ(schema::nearest("fluid", {"case", "run"}), std::nullopt);
  EXPECT_EQ(schema::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(schema::format_number(1.0e7), "1.0e7");
  EXPECT_EQ(schema::format_number(2.5e-5), "2.5e-5");
  EXPECT_EQ(schema::format_number(-9.81), "-9.81");
  EXPECT_EQ(schema::format_number(1.0), "1.0");
  EXPECT_EQ(schema::format_number(1.0, false), "1");
}

TEST(SceneSchema, DocsFileIsGenerated) {
  const fs::path docs = fs::path(WETSEP_SOURCE_DIR) / "docs" / "case_reference.md";
  const std::string generated = case_reference_markdown();
  if (std::getenv("WETSEP_UPDATE_DOCS")) {
    write_file(docs, generated);
    GTEST_SKIP() << "wrote " << docs;
  }
  const std::string committed = fs::exists(docs) ? read_text(docs) : std::string();
  if (committed != generated) {
    const fs::path fresh = fs::current_path() / "case_reference.md";
    write_file(fresh, generated);
    FAIL() << docs << " differs from case_reference_markdown() (the schema in "
           << "lib/wetsep/scene/schema.cpp). The generated text is in " << fresh
           << "; copy it over, or run this test with WETSEP_UPDATE_DOCS=1.";
  }
  // Every key of the schema is documented.
  for (const schema::Key& k : schema::case_schema())
    EXPECT_NE(generated.find("`" + std::string(k.name()) + "`"), std::string::npos) << k.path;
}

}  // namespace
