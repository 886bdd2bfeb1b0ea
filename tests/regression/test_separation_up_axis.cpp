// S1 at the CI resolution (cases/s1_separation.toml, `--profile coarse`) turned so that gravity
// is -y: the tank mesh, the insertion regions, the fill box and gravity turned by z -> y,
// y -> -z (x stays), which the single-precision mesh and every coordinate take exactly. With up
// = -gravity the turned run starts from exactly the turned particles (the fill and the random
// insertion are laid out in the case frame) and must give stats.csv's heights of the unturned
// run to round-off.
//
// Not bit for bit: the turned run sums the same terms in another order (norms x^2 + y^2 + z^2,
// the cell grid's walk over neighbours and wall particles, the mesh tree's queries), so the two
// runs part in the last bits from the first steps, and once the spheres reach the water and one
// another (from about 0.03 s) contacts and SPH pairs amplify that as any chaotic system does.
// Measured with one thread (largest |difference| over all particles and height columns; the
// test prints this table):
//   time (s)  stats.csv heights (m)  solid positions (m)  fluid positions (m)
//   0         0                      0                    0
//   0.0099    0                      1.4e-17              4.2e-17
//   0.0201    0                      8.3e-17              4.2e-17
//   0.0300    0                      4.5e-15              8.3e-17
//   0.0401    0                      3.6e-14              1.3e-16
//   0.0501    0                      1.2e-12              2.4e-15
//   0.0599    7e-12                  3.3e-09              5.3e-12
//   0.0699    2.1e-09                3.2e-06              9.4e-09
//   0.0800    5.2e-06                6.8e-05              1.2e-06
//   0.1001    2.9e-05                2.8e-04              2.0e-05
//   0.2001    2.7e-04                2.0e-03              4.2e-04
//   0.5       2.5e-03 (largest)      1.3e-02              9.8e-03
// The difference grows about twofold a millisecond from 0.04 s until it reaches the size of
// the spheres' own wandering (millimetres; by 0.1 s a few spheres sit on the other side of the
// floating band). So the test runs to 0.05 s, before that growth, and holds stats.csv's heights
// to kHeightTolerance (measured 0: identical to every printed digit), the counts (count, top,
// bottom, floating, above, separated) exactly, and every particle position to
// kPositionTolerance (measured 1.2e-12 m). WETSEP_UP_AXIS_END_TIME sets another end time (to
// measure the growth; past about 0.06 s the test fails, as the table says).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "wetsep/core/log.hpp"
#include "wetsep/io/vtk_series.hpp"
#include "wetsep/scene/case_file.hpp"
#include "wetsep/solver/simulation.hpp"

using namespace wetsep;
namespace fs = std::filesystem;

namespace {

// stats.csv prints 10 significant digits: a height of 0.1 m to 1e-11 m. Allowed: a few units of
// that last digit (measured: 0 at 0.05 s). Positions (the frames' doubles): measured 1.2e-12 m
// at 0.05 s and growing fast by then (see above): 1e-9 m leaves room for another compiler's
// rounding, and a real difference (a level, a region or a height along the wrong axis) is
// millimetres from the start.
constexpr double kHeightTolerance = 5e-11, kPositionTolerance = 1e-9;

// z -> y, y -> -z.
Vec3 turn(const Vec3& p) {
  return Vec3(p.x(), p.z(), -p.y());
}
Box turn(const Box& b) {
  return {Vec3(b.min.x(), b.min.z(), -b.max.y()), Vec3(b.max.x(), b.max.z(), -b.min.y())};
}

// A binary STL with every vertex and normal turned (exact in single precision).
void write_turned_stl(const std::string& from, const std::string& to) {
  std::ifstream in(from, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GE(bytes.size(), 84u) << from;
  std::uint32_t n = 0;
  std::memcpy(&n, bytes.data() + 80, 4);
  ASSERT_EQ(bytes.size(), 84u + 50u * n) << from << " is not a binary STL";
  for (std::uint32_t t = 0; t < n; ++t)
    for (int v = 0; v < 4; ++v) {  // the normal and the three vertices
      char* p = bytes.data() + 84 + 50 * t + 12 * v;
      float xyz[3];
      std::memcpy(xyz, p, 12);
      const float turned[3] = {xyz[0], xyz[2], -xyz[1]};
      std::memcpy(p, turned, 12);
    }
  std::ofstream out(to, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

using Table = wetsep::test::CsvTable;
using wetsep::test::read_csv;

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

using Positions = std::map<long long, Vec3>;  // by particle id
struct RunResult {
  Table stats;
  std::map<std::string, std::vector<Positions>> frames;  // "solids", "fluid": one per frame
  std::vector<double> frame_times;                       // of the solids' frames
  std::string up;
};

Positions read_positions(const fs::path& file) {
  const io::ReadBack r = io::read_vtp(file.string());
  const io::PointArray* id = nullptr;
  for (const auto& a : r.arrays)
    if (a.name == "id") id = &a;
  Positions out;
  if (!id) {
    ADD_FAILURE() << file << " has no id array";
    return out;
  }
  for (std::size_t i = 0; i < id->values.size(); ++i)
    out[static_cast<long long>(id->values[i])] =
        Vec3(r.points[3 * i], r.points[3 * i + 1], r.points[3 * i + 2]);
  return out;
}

RunResult run(Scene s, const fs::path& dir) {
  Logger log([](LogLevel, const std::string&) {});
  Simulation sim(std::move(s), log);
  RunOptions opt;
  opt.threads = 1;
  opt.output_directory = dir.string();
  EXPECT_EQ(sim.run(opt), RunStatus::finished);
  RunResult r;
  r.stats = read_csv(dir / "stats.csv");
  for (const io::SeriesEntry& e : io::read_pvd((dir / (sim.scene().name + ".pvd")).string())) {
    if (e.part != "solids" && e.part != "fluid") continue;
    r.frames[e.part].push_back(read_positions(dir / e.file));
    if (e.part == "solids") r.frame_times.push_back(e.time);
  }
  const std::string json = test::read_text(dir / "run.json");
  const std::size_t at = json.find("\"up\": \"");
  if (at != std::string::npos) r.up = json.substr(at + 7, 2);
  return r;
}

}  // namespace

TEST(SeparationUpAxis, S1TurnedSoThatGravityIsMinusYGivesTheSameHeights) {
  double end_time = 0.05;
  if (const char* e = std::getenv("WETSEP_UP_AXIS_END_TIME")) end_time = std::atof(e);
  const fs::path dir = test::temp_dir("separation_up_axis");
  Scene z = load_case(std::string(WETSEP_SOURCE_DIR) + "/cases/s1_separation.toml", "coarse");
  z.run.end_time = end_time;
  z.run.threads = 1;
  z.checkpoint.interval = 10.0 * end_time;  // none written

  Scene y = z;
  y.run.gravity = turn(z.run.gravity);
  ASSERT_EQ(y.run.gravity, Vec3(0.0, -9.81, 0.0));
  if (y.run.domain) y.run.domain = turn(*y.run.domain);
  for (auto& c : y.classes) {
    c.insertion.region = turn(c.insertion.region);
    c.insertion.velocity = turn(c.insertion.velocity);
  }
  for (auto& f : y.fluid->fills) f.box = turn(f.box);
  for (auto& r : y.removal_zones) r.box = turn(r.box);
  ASSERT_EQ(y.walls.size(), 1u);
  ASSERT_EQ(y.walls[0].motion.kind, WallMotion::Kind::fixed);
  const std::string stl = (dir / "tank_y_up.stl").string();
  write_turned_stl(z.walls[0].mesh_path, stl);
  y.walls[0].mesh_path = y.walls[0].mesh = stl;
  y.walls[0].translate = turn(z.walls[0].translate);

  const RunResult a = run(z, dir / "z_up");
  const RunResult b = run(y, dir / "y_up");
  EXPECT_EQ(a.up, "+z");
  EXPECT_EQ(b.up, "+y");

  // The particles of every frame: the turned positions of the unturned run's.
  auto largest = [](const Positions& za, const Positions& yb) {
    double m = 0.0;
    EXPECT_EQ(yb.size(), za.size());
    for (const auto& [id, x] : za) {
      const auto it = yb.find(id);
      if (it == yb.end()) {
        ADD_FAILURE() << "particle " << id << " missing in the turned run";
        continue;
      }
      m = std::max(m, (it->second - turn(x)).cwiseAbs().maxCoeff());
    }
    return m;
  };
  ASSERT_EQ(b.frames.at("solids").size(), a.frames.at("solids").size());
  ASSERT_EQ(b.frames.at("fluid").size(), a.frames.at("fluid").size());
  ASSERT_EQ(a.frames.at("fluid").size(), a.frames.at("solids").size());

  // stats.csv: the same columns and rows; heights to round-off, counts exactly.
  ASSERT_EQ(b.stats.head, a.stats.head);
  ASSERT_EQ(b.stats.rows.size(), a.stats.rows.size());
  ASSERT_EQ(a.stats.rows.size(), a.frame_times.size());
  ASSERT_GE(a.stats.rows.size(), 5u);
  double worst = 0.0, worst_solids = 0.0, worst_fluid = 0.0;
  int heights = 0;
  std::printf("time (s)   stats.csv heights (m)   solid positions (m)   fluid positions (m)\n");
  for (std::size_t r = 0; r < a.stats.rows.size(); ++r) {
    const auto& ra = a.stats.rows[r];
    const auto& rb = b.stats.rows[r];
    ASSERT_EQ(rb.size(), ra.size());
    double row = 0.0;
    for (std::size_t k = 0; k < a.stats.head.size(); ++k) {
      const std::string& col = a.stats.head[k];
      const bool height = ends_with(col, "_mean_z") || ends_with(col, "_min_z") ||
                          ends_with(col, "_max_z") || ends_with(col, "_std_z") ||
                          col == "water_level" || col == "separation_height";
      const bool count = ends_with(col, "_count") || ends_with(col, "_top") ||
                         ends_with(col, "_bottom") || ends_with(col, "_floating") ||
                         ends_with(col, "_above") || ends_with(col, "_removed") ||
                         col == "separated";
      if (count) {
        EXPECT_EQ(rb[k], ra[k]) << col << " at t = " << ra[0];
      }
      if (!height) continue;
      if (r == 0) ++heights;
      row = std::max(row, std::abs(std::stod(rb[k]) - std::stod(ra[k])));
    }
    const double ds = largest(a.frames.at("solids")[r], b.frames.at("solids")[r]);
    const double df = largest(a.frames.at("fluid")[r], b.frames.at("fluid")[r]);
    std::printf("%-10.4g %-23.3g %-21.3g %.3g\n", a.frame_times[r], row, ds, df);
    worst = std::max(worst, row);
    worst_solids = std::max(worst_solids, ds);
    worst_fluid = std::max(worst_fluid, df);
  }
  EXPECT_GE(heights, 9);  // the classes' mean, min, max, spread, the level, the separating height
  std::printf(
      "S1 coarse to %g s, gravity -z against -y: largest difference of a stats.csv height %.3g m "
      "(tolerance %.3g m), of a particle position %.3g m (solids) and %.3g m (fluid) "
      "(tolerance %.3g m)\n",
      end_time, worst, kHeightTolerance, worst_solids, worst_fluid, kPositionTolerance);
  EXPECT_LE(worst, kHeightTolerance);
  EXPECT_LE(worst_solids, kPositionTolerance);
  EXPECT_LE(worst_fluid, kPositionTolerance);
  fs::remove_all(dir);
}
