// CAD and mesh import of the drum with lifters: the same drum as STL, OBJ, glTF (text and
// binary), PLY, 3MF, DAE, STEP (millimetres) and IGES gives the same wall (bounding box, area and
// volume within the tessellation tolerance, volume against the exact one); files with several
// parts; the errors for bad files; the mesh checks and their repairs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "support/meshes.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/geometry/import/mesh_check.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/mesh.hpp"

namespace fs = std::filesystem;
using wetsep::InputError;
using wetsep::kPi;
using wetsep::TriMesh;
using wetsep::Vec3;

namespace {

const std::string kGeometry = std::string(WETSEP_SOURCE_DIR) + "/geometry/";

using wetsep::test::temp_dir;

// The exact volume of the drum of geometry/make_drum.sh: a cylinder of radius r and depth L
// less n bars of height h and width w reaching out through the wall.
double exact_drum_volume(double r, double L, int n, double h, double w) {
  // Area of one bar's cross-section inside the circle: int_{-w/2}^{w/2} sqrt(r^2-x^2)-(r-h) dx.
  const auto F = [r](double x) {
    return 0.5 * (x * std::sqrt(r * r - x * x) + r * r * std::asin(x / r));
  };
  const double bar = F(0.5 * w) - F(-0.5 * w) - w * (r - h);
  return L * (kPi * r * r - n * bar);
}

struct Measure {
  wetsep::Box box;
  double area, volume;
};
Measure measure(TriMesh m) {
  const wetsep::MeshCheck c = wetsep::check_and_repair(m, true);
  EXPECT_TRUE(c.closed()) << m.name;
  EXPECT_TRUE(c.orientable) << m.name;
  EXPECT_EQ(c.self_intersections, 0) << m.name;
  EXPECT_EQ(c.non_manifold_edges, 0) << m.name;
  return {c.bounds, c.area, c.volume};
}

}  // namespace

TEST(CadImport, DrumIsTheSameWallInEveryFormat) {
  const double tol = 1e-4;  // the tessellation tolerance of geometry/make_drum.sh
  const fs::path dir = temp_dir("cad_roundtrip");
  wetsep::MeshReadOptions opt;
  opt.tolerance = tol;
  const TriMesh stl = wetsep::read_mesh_file_merged(kGeometry + "drum.stl");
  std::vector<std::pair<std::string, TriMesh>> walls;
  walls.emplace_back("stl", stl);
  for (const char* ext : {"obj", "gltf", "glb", "ply", "3mf", "dae"}) {
    const std::string path = (dir / (std::string("drum.") + ext)).string();
    wetsep::write_mesh_file(stl, path);
    walls.emplace_back(ext, wetsep::read_mesh_file_merged(path));
  }
  walls.emplace_back("step", wetsep::read_mesh_file_merged(kGeometry + "drum.step", opt));
  // IGES: written by the same generator (OpenCASCADE), read back through OpenCASCADE.
  wetsep::DrumSpec spec;
  spec.tolerance = tol;
  const std::string iges = (dir / "drum.igs").string();
  wetsep::make_drum(spec, "", iges);
  walls.emplace_back("iges", wetsep::read_mesh_file_merged(iges, opt));

  const double exact = exact_drum_volume(0.1, 0.05, 4, 0.012, 0.006);
  const Measure ref = measure(stl);
  for (const auto& [fmt, mesh] : walls) {
    const Measure m = measure(mesh);
    const double box_err = std::max((m.box.min - ref.box.min).cwiseAbs().maxCoeff(),
                                    (m.box.max - ref.box.max).cwiseAbs().maxCoeff());
    const double area_err = std::abs(m.area / ref.area - 1.0);
    const double vol_err = std::abs(m.volume / exact - 1.0);
    std::printf(
        "[cad] %-4s %5zu triangles: box %.2e m off the STL's, area %.3e rel, volume "
        "%.6e m^3 (exact %.6e, %.3e rel)\n",
        fmt.c_str(), mesh.triangles.size(), box_err, area_err, m.volume, exact, vol_err);
    EXPECT_LT(box_err, 2.0 * tol) << fmt;
    EXPECT_LT(area_err, 5e-3) << fmt;
    // An inscribed polygon of chord deviation tol loses about (2/3) tol / r of the volume.
    EXPECT_LT(vol_err, 3.0 * tol / 0.1) << fmt;
    EXPECT_GT(m.volume, 0.0) << fmt << ": normals point out of the water's domain";
  }
  fs::remove_all(dir);
}

TEST(CadImport, StepLengthUnitIsHonoured) {
  // geometry/drum.step is written in millimetres; the reader gives metres.
  std::ifstream f(kGeometry + "drum.step");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  ASSERT_NE(text.find("SI_UNIT(.MILLI.,.METRE.)"), std::string::npos);
  const TriMesh m = wetsep::read_mesh_file_merged(kGeometry + "drum.step");
  const wetsep::Box b = m.bounds();
  std::printf("[cad] drum.step (mm) read as %.5f x %.5f x %.5f m\n", b.size().x(), b.size().y(),
              b.size().z());
  EXPECT_NEAR(b.size().x(), 0.2, 1e-3);
  EXPECT_NEAR(b.size().y(), 0.05, 1e-9);
  // A finer tolerance gives more triangles closer to the circle.
  wetsep::MeshReadOptions fine;
  fine.tolerance = 2e-5;
  const TriMesh f2 = wetsep::read_mesh_file_merged(kGeometry + "drum.step", fine);
  EXPECT_GT(f2.triangles.size(), m.triangles.size());
  EXPECT_NEAR(f2.bounds().size().x(), 0.2, 1e-4);
}

TEST(CadImport, SeveralPartsBecomeNamedWalls) {
  const fs::path dir = temp_dir("cad_parts");
  TriMesh a = wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  a.name = "shell";
  TriMesh b = wetsep::test::box_mesh(Vec3(2, 0, 0), Vec3(3, 0.5, 0.5));
  b.name = "lifter";
  for (const char* ext : {"glb", "obj", "dae"}) {
    const std::string path = (dir / (std::string("two.") + ext)).string();
    wetsep::write_mesh_file({a, b}, path);
    const auto parts = wetsep::read_mesh_file(path);
    ASSERT_EQ(parts.size(), 2u) << ext;
    bool shell = false, lifter = false;
    for (const auto& p : parts) {
      shell = shell || p.name.find("shell") != std::string::npos;
      lifter = lifter || p.name.find("lifter") != std::string::npos;
    }
    EXPECT_TRUE(shell && lifter) << ext << ": " << parts[0].name << ", " << parts[1].name;
    const TriMesh only = wetsep::read_mesh_file_merged(path, {}, parts[1].name);
    EXPECT_EQ(only.triangles.size(), 12u);
    try {
      (void)wetsep::read_mesh_file_merged(path, {}, "no_such_part");
      ADD_FAILURE() << "unknown part accepted";
    } catch (const InputError& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find(path), std::string::npos) << w;
      EXPECT_NE(w.find("no part named 'no_such_part'"), std::string::npos) << w;
      EXPECT_NE(w.find(parts[0].name), std::string::npos) << w;
    }
  }
  fs::remove_all(dir);
}

TEST(CadImport, BadFilesNameTheFileAndTheProblem) {
  const fs::path dir = temp_dir("cad_bad");
  auto expect_error = [](const std::string& path, const std::string& what) {
    try {
      (void)wetsep::read_mesh_file(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const InputError& e) {
      const std::string w = e.what();
      std::printf("[cad] %s\n", w.c_str());
      EXPECT_NE(w.find(path), std::string::npos) << w;
      EXPECT_NE(w.find(what), std::string::npos) << w;
    }
  };
  const std::string empty = (dir / "empty.stl").string();
  std::ofstream(empty).close();
  expect_error(empty, "empty");
  // A binary STL cut short: the header announces more triangles than the file holds.
  const std::string full = (dir / "full.stl").string();
  wetsep::write_stl(wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1)), full);
  const std::string cut = (dir / "cut.stl").string();
  {
    std::ifstream in(full, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() - 70);
  }
  expect_error(cut, "truncated binary STL");
  // A NaN vertex.
  TriMesh with_nan = wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  with_nan.vertices[5].y() = std::nan("");
  const std::string nan = (dir / "nan.stl").string();
  wetsep::write_stl(with_nan, nan);
  expect_error(nan, "non-finite coordinate");
  const std::string unknown = (dir / "drum.xyz").string();
  std::ofstream(unknown) << "1 2 3\n";
  expect_error(unknown, "unknown mesh format '.xyz'");
  const std::string step = (dir / "broken.step").string();
  std::ofstream(step) << "ISO-10303-21;\nHEADER;\nthis is not STEP\n";
  expect_error(step, "STEP");
  fs::remove_all(dir);
}

TEST(MeshCheck, FindsAndRepairsWhatIsUnambiguous) {
  using wetsep::check_and_repair;
  // A closed cube: consistent, positive volume, no errors.
  TriMesh cube = wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  auto c = check_and_repair(cube);
  EXPECT_TRUE(c.closed());
  EXPECT_NEAR(c.volume, 1.0, 1e-12);
  EXPECT_TRUE(c.errors(true).empty());
  // One triangle flipped: turned back, the volume is right again.
  TriMesh flipped = wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
  c = check_and_repair(flipped);
  EXPECT_EQ(c.reoriented, 1);
  EXPECT_NEAR(c.volume, 1.0, 1e-12);
  EXPECT_FALSE(c.warnings(true).empty());
  // A duplicate and a degenerate triangle are removed with warnings.
  TriMesh dup = wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  dup.triangles.push_back(dup.triangles[0]);
  dup.vertices.push_back(Vec3(0.5, 0, 0));  // on the edge 0-1: a zero-area triangle
  dup.triangles.push_back({0, 1, static_cast<int>(dup.vertices.size()) - 1});
  c = check_and_repair(dup);
  EXPECT_EQ(c.duplicates_removed, 1);
  EXPECT_EQ(c.degenerate_removed, 1);
  EXPECT_EQ(c.triangles, 12u);
  // A fin on an edge: three triangles share it, an error.
  TriMesh fin = wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  fin.vertices.push_back(Vec3(0.5, -1.0, -1.0));
  fin.triangles.push_back({0, 1, static_cast<int>(fin.vertices.size()) - 1});
  c = check_and_repair(fin);
  EXPECT_GT(c.non_manifold_edges, 0);
  EXPECT_FALSE(c.errors(false).empty());
  // Two overlapping cubes in one mesh cross each other: an error for the fluid, a warning for DEM.
  TriMesh two = wetsep::test::box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const TriMesh other = wetsep::test::box_mesh(Vec3(0.5, 0.5, 0.5), Vec3(1.5, 1.5, 1.5));
  for (const auto& t : other.triangles) two.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});
  two.vertices.insert(two.vertices.end(), other.vertices.begin(), other.vertices.end());
  c = check_and_repair(two);
  std::printf("[mesh] overlapping cubes: %lld crossing pairs, %d components\n",
              c.self_intersections, c.components);
  EXPECT_GT(c.self_intersections, 0);
  EXPECT_EQ(c.components, 2);
  EXPECT_FALSE(c.errors(true).empty());
  EXPECT_TRUE(c.errors(false).empty());
  // An open plate: border edges, usable.
  TriMesh plate = wetsep::test::plate(1.0, 0.0, 4);
  c = check_and_repair(plate);
  EXPECT_FALSE(c.closed());
  EXPECT_EQ(c.border_edges, 16);
  EXPECT_TRUE(c.errors(true).empty());
  // The shipped drum: closed, consistent, no crossing.
  TriMesh drum = wetsep::read_mesh_file_merged(kGeometry + "drum.stl");
  c = check_and_repair(drum);
  EXPECT_TRUE(c.closed());
  EXPECT_EQ(c.self_intersections, 0);
  EXPECT_EQ(c.reoriented, 0);
}
