// Bad wall meshes on the command line: an empty file, a truncated binary STL, a NaN vertex, a
// non-manifold mesh, an unknown format and a drum in millimetres given without a scale each stop
// `wetsep run` with exit code 2 and a message naming the case, the mesh file and the problem,
// before anything is written. `wetsep mesh-info` reports the checks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "support/command.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;

namespace {

using Tri = std::array<std::array<float, 3>, 3>;

using wetsep::test::temp_dir;

void write_binary_stl(const fs::path& p, const std::vector<Tri>& tris) {
  std::ofstream f(p, std::ios::binary);
  char header[80] = "test";
  f.write(header, 80);
  const auto n = static_cast<std::uint32_t>(tris.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (const Tri& t : tris) {
    const float normal[3] = {0, 0, 0};
    f.write(reinterpret_cast<const char*>(normal), 12);
    for (const auto& v : t) f.write(reinterpret_cast<const char*>(v.data()), 12);
    const std::uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
}

std::vector<Tri> read_binary_stl(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  char header[80];
  f.read(header, 80);
  std::uint32_t n = 0;
  f.read(reinterpret_cast<char*>(&n), 4);
  std::vector<Tri> tris(n);
  for (auto& t : tris) {
    float normal[3];
    f.read(reinterpret_cast<char*>(normal), 12);
    for (auto& v : t) f.read(reinterpret_cast<char*>(v.data()), 12);
    std::uint16_t attr;
    f.read(reinterpret_cast<char*>(&attr), 2);
  }
  return tris;
}

// A closed box [0, 0.1] x [0, 0.04] x [0, 0.15], normals inward (a tank with a lid).
std::vector<Tri> box() {
  const float X = 0.1f, Y = 0.04f, Z = 0.15f;
  auto v = [&](int k) { return std::array<float, 3>{k & 1 ? X : 0, k & 2 ? Y : 0, k & 4 ? Z : 0}; };
  const int q[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                       {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  std::vector<Tri> t;
  for (const auto& f : q) {
    t.push_back({v(f[0]), v(f[1]), v(f[2])});
    t.push_back({v(f[0]), v(f[2]), v(f[3])});
  }
  return t;
}

std::string case_with(const fs::path& mesh, const fs::path& out) {
  std::ostringstream s;
  s << "[run]\nend_time = 0.01\n\n[[materials]]\nname = \"m\"\n\n"
    << "[[solids.class]]\nname = \"a\"\ndensity = 1000.0\ndiameter = 0.004\nmaterial = \"m\"\n"
    << "count = 5\n"
    << "insertion = { region = { min = [0.01, 0.01, 0.05], max = [0.09, 0.03, 0.1] } }\n\n"
    << "[[walls]]\nname = \"container\"\nmesh = \"" << mesh.string() << "\"\nmaterial = \"m\"\n\n"
    << "[output]\ndirectory = \"" << out.string() << "\"\n";
  return s.str();
}

}  // namespace

TEST(CliMeshes, BadMeshesExitTwoNamingTheFileAndTheProblemAndWriteNothing) {
  const fs::path dir = temp_dir("climesh_bad");
  const fs::path out = dir / "out";
  struct Bad {
    std::string file, expect;
  };
  std::vector<Bad> bad;
  // Empty.
  std::ofstream(dir / "empty.stl").close();
  bad.push_back({"empty.stl", "the mesh file is empty"});
  // Truncated: 12 triangles announced, 9 and a half there.
  write_binary_stl(dir / "full.stl", box());
  {
    std::ifstream in(dir / "full.stl", std::ios::binary);
    std::string b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(dir / "truncated.stl", std::ios::binary) << b.substr(0, 84 + 50 * 9 + 25);
  }
  bad.push_back({"truncated.stl", "truncated binary STL"});
  // A NaN vertex.
  auto with_nan = box();
  with_nan[4][1][2] = std::nanf("");
  write_binary_stl(dir / "nan.stl", with_nan);
  bad.push_back({"nan.stl", "non-finite coordinate"});
  // A fin on one of the box's edges: three triangles on an edge.
  auto fin = box();
  fin.push_back({box()[0][0], box()[0][1], std::array<float, 3>{0.05f, -0.05f, -0.05f}});
  write_binary_stl(dir / "nonmanifold.stl", fin);
  bad.push_back({"nonmanifold.stl", "non-manifold edges"});
  // Unknown format.
  std::ofstream(dir / "tank.xyz") << "0 0 0\n1 0 0\n";
  bad.push_back({"tank.xyz", "unknown mesh format '.xyz'"});
  // The drum in millimetres (a CAD export) without `units` or `scale`.
  auto drum = read_binary_stl(fs::path(WETSEP_SOURCE_DIR) / "geometry/drum.stl");
  ASSERT_GT(drum.size(), 100u);
  for (auto& t : drum)
    for (auto& v : t)
      for (auto& c : v) c *= 1000.0f;
  write_binary_stl(dir / "drum_mm.stl", drum);
  bad.push_back({"drum_mm.stl", "is the mesh in millimetres? Set units = \"mm\""});

  for (const Bad& b : bad) {
    const fs::path case_file = dir / (b.file + ".toml");
    std::ofstream(case_file) << case_with(dir / b.file, out);
    const auto r = wetsep::test::run_command("", WETSEP_CLI, "run " + case_file.string());
    std::printf("[mesh] %s -> exit %d: %s", b.file.c_str(), r.code, r.out.c_str());
    EXPECT_EQ(r.code, 2) << b.file;
    EXPECT_NE(r.out.find((dir / b.file).string()), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(case_file.string()), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(b.expect), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out)) << b.file << ": something was written";
  }
  // The same drum with units = "mm" runs its checks through.
  const fs::path ok_case = dir / "drum_mm_ok.toml";
  std::string text = case_with(dir / "drum_mm.stl", out);
  text.replace(text.find("material = \"m\"\n\n[output]"), 14, "material = \"m\"\nunits = \"mm\"");
  std::ofstream(ok_case) << text;
  const auto ok = wetsep::test::run_command("", WETSEP_CLI, "validate " + ok_case.string());
  EXPECT_EQ(ok.code, 0) << ok.out;
  fs::remove_all(dir);
}

TEST(CliMeshes, MeshInfoReportsTheChecks) {
  const fs::path dir = temp_dir("climesh_info");
  const auto step = wetsep::test::run_command(
      "", WETSEP_CLI, "mesh-info " + std::string(WETSEP_SOURCE_DIR) + "/geometry/drum.step");
  std::printf("%s", step.out.c_str());
  EXPECT_EQ(step.code, 0);
  for (const char* s : {"closed         yes", "non-manifold   0 edges", "self-crossing  0",
                        "orientation    consistent", "fit for a wall", "size           0.19"})
    EXPECT_NE(step.out.find(s), std::string::npos) << s;
  auto fin = box();
  fin.push_back({box()[0][0], box()[0][1], std::array<float, 3>{0.05f, -0.05f, -0.05f}});
  write_binary_stl(dir / "fin.stl", fin);
  const auto bad =
      wetsep::test::run_command("", WETSEP_CLI, "mesh-info " + (dir / "fin.stl").string());
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find("not fit for a wall"), std::string::npos) << bad.out;
  std::ofstream(dir / "empty.obj").close();
  EXPECT_EQ(
      wetsep::test::run_command("", WETSEP_CLI, "mesh-info " + (dir / "empty.obj").string()).code,
      2);
  fs::remove_all(dir);
}
