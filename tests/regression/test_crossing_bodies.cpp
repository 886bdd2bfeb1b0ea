// Drums as users bring them, filled with water and run coupled for 0.1 s (about 600 fluid
// steps, 20 spheres fed in, the drum turning): the drum whose 4 lifters are boxes of their own
// crossing its shell, as STL (one surface of five crossing bodies) and as STEP (five solids),
// merged into their union for the fluid; a shell and its two end caps as three walls; a tank
// with a crack of 0.1 mm along one side, welded shut by walls[].weld_tolerance. In each, no fluid
// particle is lost, and the merged drum holds the water the drum with the lifters cut out holds.
// `wetsep mesh-info` says what it found and writes the repair.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/command.hpp"
#include "support/files.hpp"
#include "support/meshes.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/mesh.hpp"

namespace fs = std::filesystem;
using namespace wetsep;

namespace {

const fs::path& dir() {
  static const fs::path d = test::temp_dir("crossing_bodies");
  return d;
}

// The case: water to the axis of the drum (or the tank's fill), 20 heavy spheres of 4 mm fed
// above the water over 0.05 s, 0.1 s in all. `walls`: the [[walls]] tables; `fill`: the
// [[fluid.fill]] table's keys.
std::string case_text(const std::string& walls, const std::string& fill,
                      const std::string& feed =
                          "min = [-0.02, -0.015, 0.03], max = [0.02, "
                          "0.015, 0.05]") {
  return "[case]\nname = \"crossing\"\n\n[run]\nend_time = 0.1\nseed = 3\n\n"
         "[[materials]]\nname = \"particle\"\nyoung_modulus = 1.0e7\npoisson_ratio = 0.3\n"
         "restitution = 0.5\nfriction = 0.5\n\n"
         "[[solids.class]]\nname = \"heavy\"\ndensity = 1200.0\ndiameter = 0.004\n"
         "material = \"particle\"\ncount = 20\n"
         "insertion = { rate = 400.0, start = 0.0, end = 0.05, region = { " +
         feed +
         " } }\n\n"
         "[fluid]\ndensity = 1000.0\nviscosity = 1.0e-3\nspacing = 0.008\n"
         "density_diffusion = \"fourtakas\"\ndiffusion_delta = 0.1\nmax_velocity = 2.0\n"
         "artificial_viscosity = 0.1\n\n[[fluid.fill]]\n" +
         fill + "\n\n[coupling]\ndrag = \"di_felice\"\n\n" + walls +
         "\n[output]\ndirectory = \"out\"\ninterval = 0.05\n";
}

std::string drum_wall(const std::string& mesh, const std::string& extra = "") {
  return "[[walls]]\nname = \"drum\"\nmesh = \"" + mesh +
         "\"\nfluid_side = \"inside\"\nmaterial = \"particle\"\n" + extra +
         "motion = { type = \"rotation\", axis = [0.0, 1.0, 0.0], center = [0.0, 0.0, 0.0], "
         "omega = 1.5, ramp_time = 0.05 }\n";
}

struct CaseRun {
  int code = -1;
  std::string out;
  long long first = -1, last = -1, removed = -1;  // fluid particles at the start and end
};

CaseRun run_case(const std::string& name, const std::string& text) {
  const fs::path c = dir() / (name + ".toml"), out = dir() / name;
  std::ofstream(c) << text;
  CaseRun r;
  const auto res =
      test::run_command("", WETSEP_CLI, "run " + c.string() + " -t 1 -o " + out.string());
  r.code = res.code;
  r.out = res.out;
  std::istringstream in(test::read_text(out / "fluid.csv"));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() < 4) continue;
    if (r.first < 0) r.first = std::atoll(f[2].c_str());
    r.last = std::atoll(f[2].c_str());
    r.removed = std::atoll(f[3].c_str());
  }
  return r;
}

void expect_no_loss(const CaseRun& r, const std::string& what) {
  EXPECT_EQ(r.code, 0) << what << ":\n" << r.out;
  EXPECT_GT(r.first, 200) << what;
  EXPECT_EQ(r.last, r.first) << what << ": fluid particles lost";
  EXPECT_EQ(r.removed, 0) << what;
  std::printf("%s: %lld fluid particles at the start, %lld at 0.1 s, %lld removed\n", what.c_str(),
              r.first, r.last, r.removed);
}

void write_drum_assembly() {
  DrumSpec d;  // the drum of cases/drum_separation.toml
  d.separate_lifters = true;
  const TriMesh m = make_drum(d, (dir() / "drum_lifters.step").string());
  write_stl(m, (dir() / "drum_lifters.stl").string());
}

}  // namespace

TEST(CrossingBodies, ADrumWhoseLiftersAreBodiesOfTheirOwnHoldsItsWater) {
  write_drum_assembly();
  const std::string fill = "wall = \"drum\"\nlevel = 0.0";
  const CaseRun cut = run_case(
      "cut", case_text(drum_wall(std::string(WETSEP_SOURCE_DIR) + "/geometry/drum.stl"), fill));
  expect_no_loss(cut, "the drum with its lifters cut out (geometry/drum.stl)");
  for (const char* mesh : {"drum_lifters.stl", "drum_lifters.step"}) {
    const CaseRun r = run_case(std::string("assembly_") + (mesh + 13),
                               case_text(drum_wall((dir() / mesh).string()), fill));
    expect_no_loss(r, std::string("the drum with separate lifters (") + mesh + ")");
    EXPECT_NE(r.out.find("merged into their union"), std::string::npos) << r.out;
    // The same water: the lattice points the lifters take are those the cut drum lacks.
    const double off = std::abs(static_cast<double>(r.first - cut.first)) / cut.first;
    std::printf("  against the cut drum: %lld against %lld fluid particles (%.2f %%)\n", r.first,
                cut.first, 100.0 * off);
    // (The fill keeps the lattice points on the water's side of the nearest wall; the two
    // surfaces differ only by their tessellations, 0.1-0.2 mm against the 8 mm lattice, so at
    // most the points that lie that close to a lifter's face may differ: under 1 %.)
    EXPECT_LT(off, 0.01) << mesh;
  }
}

TEST(CrossingBodies, AShellAndItsTwoEndCapsAsWallsOfTheirOwnHoldTheWater) {
  // The drum without lifters, cut into its cylindrical shell and its two end caps (the faces
  // of normal +-y), each a wall with its normals towards the water.
  DrumSpec d;
  d.lifters = 0;
  TriMesh all = make_drum(d, "");
  flip_normals(all);  // (into the water)
  TriMesh part[3];    // shell, front cap (y < 0), back cap
  for (std::size_t t = 0; t < all.triangles.size(); ++t) {
    const Vec3 n = all.normal(static_cast<int>(t));
    const int k = std::abs(n.y()) < 0.5 ? 0 : (n.y() > 0.0 ? 1 : 2);
    part[k].triangles.push_back(all.triangles[t]);
  }
  std::string walls;
  const char* names[3] = {"shell", "cap_front", "cap_back"};
  for (int k = 0; k < 3; ++k) {
    ASSERT_FALSE(part[k].triangles.empty()) << names[k];
    part[k].vertices = all.vertices;
    check_and_repair(part[k], false);  // (drops the unused vertices)
    const fs::path f = dir() / (std::string(names[k]) + ".stl");
    write_stl(part[k], f.string());
    walls += "[[walls]]\nname = \"" + std::string(names[k]) + "\"\nmesh = \"" + f.string() +
             "\"\nmaterial = \"particle\"\n"
             "motion = { type = \"rotation\", axis = [0.0, 1.0, 0.0], center = [0.0, 0.0, "
             "0.0], omega = 1.5, ramp_time = 0.05 }\n\n";
  }
  const CaseRun r = run_case(
      "caps", case_text(walls, "box = { min = [-0.1, -0.025, -0.1], max = [0.1, 0.025, 0.0] }"));
  expect_no_loss(r, "a shell and two end caps as three walls");
}

TEST(CrossingBodies, ACrackOfATenthOfAMillimetreIsWeldedShut) {
  // A closed tank 0.1 x 0.04 x 0.08 m whose side x = 0.1 m was exported 0.1 mm off: its four
  // vertices of their own, so a crack along its four edges (border edges, the mesh open).
  TriMesh m = test::box_mesh({0.0, 0.0, 0.0}, {0.1, 0.04, 0.08});
  const int base = static_cast<int>(m.vertices.size());
  std::vector<int> moved(m.vertices.size(), -1);
  for (auto& t : m.triangles) {
    bool side = true;
    for (int v : t) side = side && m.vertices[v].x() > 0.05;
    if (!side) continue;
    for (int& v : t) {
      if (moved[v] < 0) {
        moved[v] = static_cast<int>(m.vertices.size());
        m.vertices.push_back(m.vertices[v] + Vec3(1e-4, 0.0, 0.0));
      }
      v = moved[v];
    }
  }
  ASSERT_EQ(static_cast<int>(m.vertices.size()), base + 4);
  const fs::path f = dir() / "cracked_tank.stl";
  write_stl(m, f.string());
  const std::string fill = "box = { min = [0.0, 0.0, 0.0], max = [0.1, 0.04, 0.05] }";
  const std::string feed = "min = [0.03, 0.01, 0.06], max = [0.07, 0.03, 0.078]";
  const auto tank = [&](const std::string& extra) {
    return "[[walls]]\nname = \"tank\"\nmesh = \"" + f.string() +
           "\"\nfluid_side = \"inside\"\nmaterial = \"particle\"\n" + extra;
  };
  const CaseRun open = run_case("crack_open", case_text(tank(""), fill, feed));
  EXPECT_EQ(open.code, 2) << open.out;
  EXPECT_NE(open.out.find("border edges"), std::string::npos) << open.out;
  EXPECT_NE(open.out.find("cracked_tank.stl"), std::string::npos) << open.out;
  const CaseRun welded =
      run_case("crack_welded", case_text(tank("weld_tolerance = 2.0e-4\n"), fill, feed));
  expect_no_loss(welded, "the cracked tank welded within 0.2 mm");
}

TEST(CrossingBodies, MeshInfoSaysWhatItFoundAndWritesTheRepair) {
  write_drum_assembly();
  const fs::path stl = dir() / "drum_lifters.stl", repaired = dir() / "drum_repaired.stl";
  const auto info = test::run_command(
      "", WETSEP_CLI,
      "mesh-info " + stl.string() + " --fluid-side inside --repair " + repaired.string());
  std::printf("%s", info.out.c_str());
  EXPECT_EQ(info.code, 0) << info.out;
  for (const char* s : {"5 (0 open), 5 of them crossing another", "merged into their union",
                        "0 self-crossing pairs", "fit for a wall", "wrote "})
    EXPECT_NE(info.out.find(s), std::string::npos) << s;
  TriMesh back = read_mesh_file_merged(repaired.string());
  const MeshCheck c = check_and_repair(back, true);
  EXPECT_TRUE(c.closed());
  EXPECT_EQ(c.self_intersections, 0);
  EXPECT_EQ(c.components, 1);
  // The STEP assembly's five solids are five parts; as one wall, the same repair.
  const auto step = test::run_command(
      "", WETSEP_CLI,
      "mesh-info " + (dir() / "drum_lifters.step").string() + " --fluid-side inside");
  EXPECT_EQ(step.code, 0) << step.out;
  EXPECT_NE(step.out.find("5 parts"), std::string::npos) << step.out;
  EXPECT_NE(step.out.find("merged into their union"), std::string::npos) << step.out;
}
