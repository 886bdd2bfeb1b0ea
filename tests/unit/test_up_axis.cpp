// The up axis (core/up.hpp) and the functions that measure heights and levels along it: up from
// gravity and from a name, the case frame, heights exact to the bit, a fill turned onto y up
// (lattice, level and hydrostatic density), and the float-sink measures (free surface,
// products, partition curve) of a turned arrangement equal to the unturned ones.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "wetsep/analysis/separation.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/core/up.hpp"
#include "wetsep/scene/scene.hpp"
#include "wetsep/sph/fill.hpp"

using namespace wetsep;

namespace {

// The turn z -> y, y -> -z (x stays): a z-up case turned so that gravity is -y.
Vec3 turn(const Vec3& p) {
  return Vec3(p.x(), p.z(), -p.y());
}
Box turn(const Box& b) {
  return {Vec3(b.min.x(), b.min.z(), -b.max.y()), Vec3(b.max.x(), b.max.z(), -b.min.y())};
}

}  // namespace

TEST(UpAxis, FromGravityAndFromAName) {
  EXPECT_EQ(up_from_gravity(Vec3(0, 0, -9.81)), (UpAxis{2, 1}));
  EXPECT_EQ(up_from_gravity(Vec3(0, -9.81, 0)), (UpAxis{1, 1}));
  EXPECT_EQ(up_from_gravity(Vec3(9.81, 0, 0)), (UpAxis{0, -1}));
  EXPECT_EQ(up_from_gravity(Vec3(0, 0, 9.81)), (UpAxis{2, -1}));
  // A tilted gravity (a slope): the axis of its largest component; none: +z.
  EXPECT_EQ(up_from_gravity(Vec3(0.196, 0, -9.808)), (UpAxis{2, 1}));
  EXPECT_EQ(up_from_gravity(Vec3(0, -9.0, -1.0)), (UpAxis{1, 1}));
  EXPECT_EQ(up_from_gravity(Vec3::Zero()), (UpAxis{2, 1}));
  EXPECT_EQ(up_from_name("y"), (UpAxis{1, 1}));
  EXPECT_EQ(up_from_name("+y"), (UpAxis{1, 1}));
  EXPECT_EQ(up_from_name("-x"), (UpAxis{0, -1}));
  EXPECT_EQ(up_from_name("-y").name(), "-y");
  EXPECT_THROW(up_from_name("up"), Error);
  EXPECT_THROW(up_from_name("+w"), Error);
  // A case's run.up wins over gravity.
  RunSettings run;
  run.gravity = Vec3(2e-4, 0, 0);
  EXPECT_EQ(up_of(run), (UpAxis{0, -1}));
  run.up = up_from_name("z");
  EXPECT_EQ(up_of(run), (UpAxis{2, 1}));
}

TEST(UpAxis, TheFrameIsRightHandedAndHeightsAreExact) {
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {1, -1}) {
      const UpAxis up{axis, sign};
      const Vec3 e1 = up.from_frame(Vec3(1, 0, 0)), e2 = up.from_frame(Vec3(0, 1, 0));
      EXPECT_EQ(e1.cross(e2), up.direction()) << up.name();
      const Vec3 p(0.1234567890123, -0.987654321, 3.3e-7);
      EXPECT_EQ(up.from_frame(up.to_frame(p)), p);
      EXPECT_EQ(up.to_frame(p).z(), up.height(p));
      EXPECT_EQ(up.height(p), up.direction().dot(p));
    }
  // z up: the frame is the world and a height is z bit for bit; y up: (x, -z, y).
  const Vec3 p(0.1 / 3.0, 0.2 / 7.0, 0.3 / 11.0);
  EXPECT_EQ(UpAxis{}.to_frame(p), p);
  EXPECT_EQ(UpAxis{}.height(p), p.z());
  const UpAxis y{1, 1};
  EXPECT_EQ(y.to_frame(p), Vec3(p.x(), -p.z(), p.y()));
  EXPECT_EQ(y.to_frame(turn(p)), p);  // the turned point's frame coordinates: the original's
  EXPECT_EQ(y.height(turn(p)), p.z());
  const Box b{Vec3(0, 0.01, 0.02), Vec3(0.1, 0.04, 0.15)};
  const Box f = y.to_frame(turn(b));
  EXPECT_EQ(f.min, b.min);
  EXPECT_EQ(f.max, b.max);
}

TEST(UpAxis, AFillTurnedOntoYUpIsTheTurnedFill) {
  sph::Tait eos;
  eos.c0 = 14.0;
  const Box box{Vec3(0, 0, 0), Vec3(0.1, 0.04, 0.15)};
  const double dx = 0.005, level = 0.1, g = 9.81;
  const sph::FluidFill a = sph::fill_box(box, level, dx, eos, g);
  const sph::FluidFill b = sph::fill_box(turn(box), level, dx, eos, g, UpAxis{1, 1});
  ASSERT_EQ(a.x.size(), 20u * 8u * 20u);
  ASSERT_EQ(b.x.size(), a.x.size());
  for (std::size_t i = 0; i < a.x.size(); ++i) {
    ASSERT_EQ(b.x[i], turn(a.x[i])) << i;  // same order, exactly the turned positions
    ASSERT_LT(b.x[i].y(), level);          // below the level along y
    ASSERT_EQ(b.density[i], a.density[i]);
    ASSERT_EQ(b.mass[i], a.mass[i]);
  }
  // The density grows downwards along -y: the deepest layer is the densest.
  EXPECT_NEAR(eos.pressure(b.density.front()), 1000.0 * g * (level - b.x.front().y()), 1e-6);
  // A region filled along up to its level, with the level along y.
  const sph::LatticeFill za =
      sph::fill_regions({FluidFillRegion{FluidFillRegion::Kind::box, box, "", level, {}}},
                        "case.toml", {}, {}, dx, box, {false, false, false});
  const sph::LatticeFill ya =
      sph::fill_regions({FluidFillRegion{FluidFillRegion::Kind::box, turn(box), "", level, {}}},
                        "case.toml", {}, {}, dx, turn(box), {false, false, false}, UpAxis{1, 1});
  EXPECT_EQ(ya.floor, za.floor);
  EXPECT_EQ(ya.top, za.top);
  EXPECT_EQ(ya.origin, turn(za.origin));
  ASSERT_EQ(ya.regions.size(), 1u);
  EXPECT_EQ(ya.regions[0].level, level);
  ASSERT_EQ(ya.regions[0].x.size(), za.regions[0].x.size());
  for (std::size_t i = 0; i < ya.regions[0].x.size(); ++i)
    ASSERT_EQ(ya.regions[0].x[i], turn(za.regions[0].x[i]));
  // Too shallow along up: the error names the up axis.
  try {
    sph::fill_regions({FluidFillRegion{FluidFillRegion::Kind::box, turn(box), "", 0.012, {}}},
                      "case.toml", {}, {}, dx, turn(box), {false, false, false}, UpAxis{1, 1});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("across along y"), std::string::npos) << e.what();
  }
}

TEST(UpAxis, SeparationMeasuresAlongYUpEqualThoseAlongZUp) {
  // Two classes in a column of water 0.1 m deep: the light ones near the top, the heavy ones
  // spread below; with y up the same arrangement turned.
  std::vector<Vec3> xz, xy, water_z, water_y;
  std::vector<int> cls;
  for (int i = 0; i < 40; ++i) {
    const Vec3 p(0.002 * i, 0.001 * (i % 7), i < 20 ? 0.095 - 0.0003 * i : 0.004 * (i - 19));
    xz.push_back(p);
    xy.push_back(turn(p));
    cls.push_back(i < 20 ? 0 : 1);
  }
  const double dx = 0.005;
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 20; ++i) {
        const Vec3 p = dx * Vec3(i + 0.5, j + 0.5, k + 0.5);
        water_z.push_back(p);
        water_y.push_back(turn(p));
      }
  using namespace analysis;
  const SeparationSetup sz =
      make_separation_setup({"light", "heavy"}, {800, 1200}, 1000.0, 0.0, 0.1, 0.05, 0.004);
  const SeparationSetup sy = make_separation_setup({"light", "heavy"}, {800, 1200}, 1000.0, 0.0,
                                                   0.1, 0.05, 0.004, 0.95, UpAxis{1, 1});
  EXPECT_EQ(sy.up, (UpAxis{1, 1}));
  EXPECT_EQ(sy.height, sz.height);
  const std::vector<double> hz = heights(water_z, sz.up), hy = heights(water_y, sy.up);
  EXPECT_EQ(hy, hz);
  for (std::size_t i = 0; i < hz.size(); ++i) ASSERT_EQ(hz[i], water_z[i].z());
  const double level_z = free_surface_level(hz, 0.0, dx, 0.05);
  const double level_y = free_surface_level(hy, 0.0, dx, 0.05);
  EXPECT_NEAR(level_z, 0.1, 1e-12);
  EXPECT_EQ(level_y, level_z);
  const SeparationState a = evaluate_separation(sz, xz, cls, level_z);
  const SeparationState b = evaluate_separation(sy, xy, cls, level_y);
  ASSERT_EQ(a.cls.size(), 2u);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(b.cls[c].count, a.cls[c].count);
    EXPECT_EQ(b.cls[c].mean_z, a.cls[c].mean_z);
    EXPECT_EQ(b.cls[c].std_z, a.cls[c].std_z);
    EXPECT_EQ(b.cls[c].top, a.cls[c].top);
    EXPECT_EQ(b.cls[c].bottom, a.cls[c].bottom);
    EXPECT_EQ(b.cls[c].floating, a.cls[c].floating);
    EXPECT_EQ(b.cls[c].above, a.cls[c].above);
  }
  EXPECT_EQ(a.cls[0].above, 20);  // all light ones above 0.05 m
  EXPECT_GT(a.cls[0].floating, 0);
  EXPECT_EQ(b.float_purity, a.float_purity);
  EXPECT_EQ(b.sink_recovery, a.sink_recovery);
  EXPECT_EQ(b.separated, a.separated);
  const PartitionCurve pa = partition_curve(sz, a), pb = partition_curve(sy, b);
  ASSERT_EQ(pb.points.size(), pa.points.size());
  for (std::size_t k = 0; k < pa.points.size(); ++k)
    EXPECT_EQ(pb.points[k].sink_fraction, pa.points[k].sink_fraction);
  // Measured along z instead, the turned arrangement is something else: heights are -y's.
  const SeparationState wrong = evaluate_separation(sz, xy, cls, level_z);
  EXPECT_NE(wrong.cls[0].above, a.cls[0].above);
}
