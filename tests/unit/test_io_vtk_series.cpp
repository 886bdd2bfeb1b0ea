// VTK output layer: .vtp round trips for every compression, the .pvd collection (full-precision
// times, atomic rewrite), restart truncation and error reporting.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "support/files.hpp"
#include "wetsep/core/error.hpp"
#include "wetsep/io/vtk_series.hpp"

namespace fs = std::filesystem;
using wetsep::Error;
using namespace wetsep::io;

namespace {

class VtkSeriesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir_ = fs::temp_directory_path() / ("wetsep_io_" + name + "_" + std::to_string(::getpid()) +
                                        "_" + std::to_string(counter_++));
    fs::remove_all(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string dir() const { return dir_.string(); }

  static int counter_;
  fs::path dir_;
};
int VtkSeriesTest::counter_ = 0;

using wetsep::test::read_text;

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

std::vector<fs::path> tmp_files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().extension() == ".tmp") out.push_back(e.path());
  }
  return out;
}

// A cloud of n particles with awkward values (non-representable decimals, tiny, huge, -0).
PolyData make_cloud(int n) {
  PolyData d;
  for (int i = 0; i < n; ++i) {
    d.points.push_back(i / 3.0);
    d.points.push_back(-1e-310 * (i + 1));  // subnormal
    d.points.push_back(std::sqrt(2.0) * 1e200 * (i % 2 ? 1 : -1));
  }
  PointArray radius{"radius", 1, {}};
  PointArray velocity{"velocity", 3, {}};
  IntArray id{"id", 1, {}};
  IntArray pair{"pair", 2, {}};
  for (int i = 0; i < n; ++i) {
    radius.values.push_back(0.001 + 1e-17 * i);
    velocity.values.push_back(std::nextafter(1.0, 2.0) * i);
    velocity.values.push_back(i == 0 ? -0.0 : -0.1 * i);
    velocity.values.push_back(std::numeric_limits<double>::denorm_min() * i);
    id.values.push_back(1000000 * i - 7);
    pair.values.push_back(std::numeric_limits<int>::max() - i);
    pair.values.push_back(std::numeric_limits<int>::min() + i);
  }
  d.point_arrays = {radius, velocity};
  d.int_arrays = {id, pair};
  d.field_strings = {{"class_names", {"sand", "gravel", "name with spaces", ""}},
                     {"units", {"SI"}}};
  return d;
}

const PointArray* find_array(const ReadBack& r, const std::string& name) {
  for (const auto& a : r.arrays) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

void expect_round_trip(const PolyData& in, const ReadBack& out) {
  const size_t n = in.points.size() / 3;
  ASSERT_EQ(out.points.size(), in.points.size());
  for (size_t i = 0; i < in.points.size(); ++i) {
    EXPECT_TRUE(same_bits(out.points[i], in.points[i]))
        << "point value " << i << ": " << out.points[i] << " vs " << in.points[i];
  }
  EXPECT_EQ(out.arrays.size(), in.point_arrays.size() + in.int_arrays.size());
  for (const auto& a : in.point_arrays) {
    const PointArray* r = find_array(out, a.name);
    ASSERT_NE(r, nullptr) << a.name;
    EXPECT_EQ(r->components, a.components) << a.name;
    ASSERT_EQ(r->values.size(), n * a.components) << a.name;
    for (size_t i = 0; i < a.values.size(); ++i) {
      EXPECT_TRUE(same_bits(r->values[i], a.values[i]))
          << a.name << "[" << i << "]: " << r->values[i] << " vs " << a.values[i];
    }
  }
  for (const auto& a : in.int_arrays) {
    const PointArray* r = find_array(out, a.name);
    ASSERT_NE(r, nullptr) << a.name;
    EXPECT_EQ(r->components, a.components) << a.name;
    ASSERT_EQ(r->values.size(), n * a.components) << a.name;
    for (size_t i = 0; i < a.values.size(); ++i) {
      EXPECT_EQ(r->values[i], static_cast<double>(a.values[i])) << a.name << "[" << i << "]";
    }
  }
  EXPECT_EQ(out.field_strings, in.field_strings);
}

}  // namespace

// ---------------------------------------------------------------------------------------------

TEST(VtkCompression, FromString) {
  EXPECT_EQ(compression_from_string("none"), Compression::none);
  EXPECT_EQ(compression_from_string("lz4"), Compression::lz4);
  EXPECT_EQ(compression_from_string("zlib"), Compression::zlib);
  try {
    compression_from_string("LZ4x");
    FAIL() << "expected wetsep::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("LZ4x"), std::string::npos) << msg;
    EXPECT_NE(msg.find("none"), std::string::npos) << msg;
    EXPECT_NE(msg.find("lz4"), std::string::npos) << msg;
    EXPECT_NE(msg.find("zlib"), std::string::npos) << msg;
  }
}

class VtkRoundTrip : public VtkSeriesTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(VtkRoundTrip, PointsArraysAndFieldStringsAreBitExact) {
  VtkSeries series(dir(), "case", compression_from_string(GetParam()));
  const PolyData in = make_cloud(257);
  series.write_part(3, 0.25, "solids", in);
  const fs::path file = dir_ / "solids" / "solids_000003.vtp";
  ASSERT_TRUE(fs::exists(file));
  ASSERT_EQ(series.entries().size(), 1u);
  EXPECT_EQ(series.entries()[0].file, "solids/solids_000003.vtp");
  EXPECT_EQ(series.entries()[0].part, "solids");
  EXPECT_EQ(series.entries()[0].time, 0.25);

  const ReadBack out = read_vtp(file.string());
  expect_round_trip(in, out);
  EXPECT_EQ(out.num_cells, 257);  // one vertex per point
  EXPECT_TRUE(tmp_files(dir_).empty());

  // Appended raw data, Float64 points and the requested compressor.
  const std::string text = read_text(file);
  EXPECT_NE(text.find("<AppendedData encoding=\"raw\""), std::string::npos);
  EXPECT_NE(text.find("type=\"Float64\""), std::string::npos);
  EXPECT_NE(text.find("type=\"Int32\""), std::string::npos);
  if (GetParam() == "none") {
    EXPECT_EQ(text.find("compressor="), std::string::npos);
  } else if (GetParam() == "lz4") {
    EXPECT_NE(text.find("compressor=\"vtkLZ4DataCompressor\""), std::string::npos);
  } else {
    EXPECT_NE(text.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  }
}

TEST_P(VtkRoundTrip, EmptyCloud) {
  VtkSeries series(dir(), "case", compression_from_string(GetParam()));
  PolyData in;
  in.point_arrays = {{"radius", 1, {}}};
  in.int_arrays = {{"id", 1, {}}};
  series.write_part(0, 0.0, "solids", in);
  const ReadBack out = read_vtp((dir_ / "solids" / "solids_000000.vtp").string());
  EXPECT_TRUE(out.points.empty());
  EXPECT_EQ(out.num_cells, 0);
}

INSTANTIATE_TEST_SUITE_P(Compressions, VtkRoundTrip, ::testing::Values("none", "lz4", "zlib"));

TEST_F(VtkSeriesTest, TriangleSurfaceRoundTrip) {
  VtkSeries series(dir(), "case", Compression::lz4);
  PolyData box;
  box.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  box.triangles = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                   1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
  box.point_arrays = {{"normal_z", 1, {-1, -1, -1, -1, 1, 1, 1, 1}}};
  series.write_part(12, 1.5, "walls", box);
  const ReadBack out = read_vtp((dir_ / "walls" / "walls_000012.vtp").string());
  EXPECT_EQ(out.num_cells, 12);
  EXPECT_EQ(out.points, box.points);
  ASSERT_EQ(out.arrays.size(), 1u);
  EXPECT_EQ(out.arrays[0].values, box.point_arrays[0].values);
  const std::string text = read_text(dir_ / "walls" / "walls_000012.vtp");
  EXPECT_NE(text.find("NumberOfPolys=\"12\""), std::string::npos);
  EXPECT_NE(text.find("NumberOfVerts=\"0\""), std::string::npos);
}

TEST_F(VtkSeriesTest, PvdListsEveryPartAndTimeWithFullPrecision) {
  VtkSeries series(dir(), "hopper", Compression::none);
  std::vector<double> times;
  for (int f = 0; f < 5; ++f) {
    const double t = f / 3.0 + 1e-9 / 7.0;
    times.push_back(t);
    // "walls" first: part indices follow first appearance, not the alphabet.
    series.write_part(f, t, "walls", make_cloud(3));
    series.write_part(f, t, "solids", make_cloud(4));
  }
  series.write_part(5, 2.0, "fluid", make_cloud(2));
  series.commit();

  const std::string text = read_text(series.pvd_path());
  EXPECT_EQ(series.pvd_path(), (dir_ / "hopper.pvd").string());
  EXPECT_NE(text.find("type=\"Collection\""), std::string::npos);
  for (int f = 0; f < 5; ++f) {
    char t[64];
    std::snprintf(t, sizeof t, "%.17g", times[f]);
    char frame[16];
    std::snprintf(frame, sizeof frame, "%06d", f);
    EXPECT_NE(
        text.find(std::string("timestep=\"") + t +
                  "\" group=\"\" part=\"0\" name=\"walls\" file=\"walls/walls_" + frame + ".vtp\""),
        std::string::npos)
        << text;
    EXPECT_NE(text.find(std::string("timestep=\"") + t +
                        "\" group=\"\" part=\"1\" name=\"solids\" file=\"solids/solids_" + frame +
                        ".vtp\""),
              std::string::npos)
        << text;
  }
  EXPECT_NE(
      text.find(
          "timestep=\"2\" group=\"\" part=\"2\" name=\"fluid\" file=\"fluid/fluid_000005.vtp\""),
      std::string::npos)
      << text;

  const auto entries = read_pvd(series.pvd_path());
  ASSERT_EQ(entries.size(), 11u);
  for (size_t i = 0; i + 1 < entries.size(); ++i) {
    EXPECT_LE(entries[i].time, entries[i + 1].time);  // sorted by time
  }
  for (int f = 0; f < 5; ++f) {
    EXPECT_EQ(entries[2 * f].time, times[f]);  // bit-exact via %.17g
    EXPECT_EQ(entries[2 * f].part, "walls");
    EXPECT_EQ(entries[2 * f + 1].time, times[f]);
    EXPECT_EQ(entries[2 * f + 1].part, "solids");
    EXPECT_TRUE(fs::exists(dir_ / entries[2 * f].file));
  }
  EXPECT_EQ(entries[10].part, "fluid");
  EXPECT_EQ(entries[10].file, "fluid/fluid_000005.vtp");
}

TEST_F(VtkSeriesTest, RewritingAFrameReplacesItsEntry) {
  VtkSeries series(dir(), "case", Compression::none);
  series.write_part(1, 0.1, "solids", make_cloud(3));
  series.write_part(1, 0.2, "solids", make_cloud(5));
  ASSERT_EQ(series.entries().size(), 1u);
  EXPECT_EQ(series.entries()[0].time, 0.2);
  EXPECT_EQ(read_vtp((dir_ / "solids/solids_000001.vtp").string()).points.size(), 15u);
  series.commit();
  EXPECT_EQ(read_pvd(series.pvd_path()).size(), 1u);
}

TEST_F(VtkSeriesTest, RestartDropsLaterEntriesAndTheirFiles) {
  std::vector<double> times;
  {
    VtkSeries first(dir(), "case", Compression::lz4);
    for (int f = 0; f < 6; ++f) {
      const double t = 0.1 * f;  // 0.30000000000000004 etc.
      times.push_back(t);
      first.write_part(f, t, "solids", make_cloud(3));
      first.write_part(f, t, "walls", make_cloud(2));
      first.commit();
    }
  }
  const std::string pvd = (dir_ / "case.pvd").string();
  const auto before = read_pvd(pvd);
  ASSERT_EQ(before.size(), 12u);

  // Restart from the checkpoint at frame 3; keep_until a hair below its time (relative 1e-14)
  // must still keep it.
  const double keep_until = times[3] * (1 - 1e-14);
  VtkSeries restarted(dir(), "case", Compression::lz4, before, keep_until);
  ASSERT_EQ(restarted.entries().size(), 8u);
  for (const auto& e : restarted.entries()) EXPECT_LE(e.time, times[3]);

  // The collection on disk is consistent immediately.
  const auto after = read_pvd(pvd);
  ASSERT_EQ(after.size(), 8u);
  for (int f = 0; f < 6; ++f) {
    char frame[16];
    std::snprintf(frame, sizeof frame, "%06d", f);
    for (const std::string part : {"solids", "walls"}) {
      const fs::path p = dir_ / part / (part + "_" + frame + ".vtp");
      EXPECT_EQ(fs::exists(p), f <= 3) << p;
    }
  }
  for (const auto& e : after) EXPECT_TRUE(fs::exists(dir_ / e.file)) << e.file;

  // Part indices survive the restart: solids stays 0, walls stays 1.
  restarted.write_part(4, times[4], "walls", make_cloud(2));
  restarted.write_part(4, times[4], "solids", make_cloud(3));
  restarted.commit();
  const std::string text = read_text(pvd);
  EXPECT_NE(text.find("part=\"0\" name=\"solids\" file=\"solids/solids_000004.vtp\""),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("part=\"1\" name=\"walls\" file=\"walls/walls_000004.vtp\""),
            std::string::npos)
      << text;
  EXPECT_EQ(read_pvd(pvd).size(), 10u);
}

TEST_F(VtkSeriesTest, RestartDoesNotDeleteFilesOutsideTheDirectory) {
  fs::create_directories(dir_);
  const fs::path outside = dir_.string() + "_outside.vtp";
  { std::ofstream(outside) << "keep me"; }
  std::vector<SeriesEntry> entries = {{0.0, "solids", "solids/solids_000000.vtp"},
                                      {5.0, "x", "../" + outside.filename().string()},
                                      {6.0, "y", outside.string()}};
  VtkSeries series(dir(), "case", Compression::none, entries, 1.0);
  EXPECT_EQ(series.entries().size(), 1u);
  EXPECT_TRUE(fs::exists(outside));
  fs::remove(outside);
}

TEST_F(VtkSeriesTest, PvdIsNeverLeftHalfWritten) {
  VtkSeries series(dir(), "case", Compression::zlib);
  // A fresh series already has a valid (empty) collection.
  ASSERT_TRUE(fs::exists(series.pvd_path()));
  EXPECT_TRUE(read_pvd(series.pvd_path()).empty());
  // A temporary file left by a killed run is simply overwritten.
  { std::ofstream(series.pvd_path() + ".tmp") << "<VTKFile type=\"Coll"; }
  for (int f = 0; f < 20; ++f) {
    series.write_part(f, 0.01 * f, "solids", make_cloud(10));
    // write_part does not touch the collection: it still parses and lists the earlier frames.
    EXPECT_EQ(read_pvd(series.pvd_path()).size(), static_cast<size_t>(f));
    series.commit();
    EXPECT_TRUE(tmp_files(dir_).empty()) << "after commit " << f;
    const auto entries = read_pvd(series.pvd_path());
    ASSERT_EQ(entries.size(), static_cast<size_t>(f + 1));
    const std::string text = read_text(series.pvd_path());
    EXPECT_NE(text.rfind("</VTKFile>\n"), std::string::npos);
  }
}

TEST_F(VtkSeriesTest, Lz4AndZlibAreSmallerThanNoneForCompressibleData) {
  PolyData d;
  const int n = 5000;
  PointArray a{"constant", 3, std::vector<double>(3 * n, 0.5)};
  IntArray ids{"class", 1, std::vector<int>(n, 2)};
  for (int i = 0; i < n; ++i) {
    d.points.insert(d.points.end(), {0.001 * (i % 10), 0.0, 1.0});
  }
  d.point_arrays = {a};
  d.int_arrays = {ids};
  std::uintmax_t size[3];
  const char* names[3] = {"none", "lz4", "zlib"};
  for (int c = 0; c < 3; ++c) {
    const fs::path sub = dir_ / names[c];
    VtkSeries s(sub.string(), "case", compression_from_string(names[c]));
    s.write_part(0, 0.0, "solids", d);
    const fs::path f = sub / "solids" / "solids_000000.vtp";
    size[c] = fs::file_size(f);
    expect_round_trip(d, read_vtp(f.string()));
  }
  EXPECT_LT(size[1] * 2, size[0]) << "lz4 " << size[1] << " none " << size[0];
  EXPECT_LT(size[2] * 2, size[0]) << "zlib " << size[2] << " none " << size[0];
}

TEST_F(VtkSeriesTest, ReadErrorsNameTheFile) {
  fs::create_directories(dir_);
  auto expect_error = [](auto&& fn, const std::string& path) {
    ::testing::internal::CaptureStderr();
    try {
      fn();
      ::testing::internal::GetCapturedStderr();
      ADD_FAILURE() << "expected wetsep::Error for " << path;
    } catch (const Error& e) {
      const std::string err = ::testing::internal::GetCapturedStderr();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_EQ(err, "") << "VTK printed instead of throwing only";
    }
  };
  const std::string missing = (dir_ / "missing.vtp").string();
  expect_error([&] { read_vtp(missing); }, missing);
  const std::string missing_pvd = (dir_ / "missing.pvd").string();
  expect_error([&] { read_pvd(missing_pvd); }, missing_pvd);
  expect_error([&] { read_vtp(dir_.string()); }, dir_.string());

  const std::string garbage = (dir_ / "garbage.vtp").string();
  { std::ofstream(garbage) << "this is not xml at all\n"; }
  expect_error([&] { read_vtp(garbage); }, garbage);

  // A truncated .vtp (what a reader would see without the temporary-file rename).
  VtkSeries series((dir_ / "out").string(), "case", Compression::lz4);
  series.write_part(0, 0.0, "solids", make_cloud(100));
  const fs::path good = dir_ / "out" / "solids" / "solids_000000.vtp";
  const std::string bytes = read_text(good);
  const size_t data_start = bytes.find("<AppendedData");
  ASSERT_NE(data_start, std::string::npos);
  for (size_t cut : {data_start / 2, data_start + 200, (data_start + bytes.size()) / 2}) {
    const std::string truncated = (dir_ / ("truncated_" + std::to_string(cut) + ".vtp")).string();
    { std::ofstream(truncated, std::ios::binary) << bytes.substr(0, cut); }
    expect_error([&] { read_vtp(truncated); }, truncated);
  }

  const std::string half_pvd = (dir_ / "half.pvd").string();
  {
    std::ofstream(half_pvd) << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" "
                               "version=\"0.1\">\n  <Collection>\n    <DataSet timestep=\"0";
  }
  expect_error([&] { read_pvd(half_pvd); }, half_pvd);
  const std::string wrong_type = (dir_ / "wrong.pvd").string();
  { std::ofstream(wrong_type) << "<VTKFile type=\"PolyData\"><PolyData/></VTKFile>\n"; }
  expect_error([&] { read_pvd(wrong_type); }, wrong_type);
  const std::string bad_time = (dir_ / "bad_time.pvd").string();
  {
    std::ofstream(bad_time)
        << "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"1.0x\" "
           "part=\"0\" file=\"a/a_000000.vtp\"/></Collection></VTKFile>\n";
  }
  expect_error([&] { read_pvd(bad_time); }, bad_time);
}

TEST_F(VtkSeriesTest, WriteErrorsNameTheFile) {
  VtkSeries series(dir(), "case", Compression::none);
  PolyData bad = make_cloud(4);
  bad.point_arrays[0].values.pop_back();
  try {
    series.write_part(7, 0.0, "solids", bad);
    FAIL() << "expected wetsep::Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("solids_000007.vtp"), std::string::npos) << msg;
    EXPECT_NE(msg.find("radius"), std::string::npos) << msg;
  }
  PolyData bad_tri = make_cloud(3);
  bad_tri.triangles = {0, 1, 3};
  EXPECT_THROW(series.write_part(0, 0.0, "walls", bad_tri), Error);
  EXPECT_THROW(series.write_part(0, 0.0, "../escape", make_cloud(1)), Error);
  EXPECT_THROW(series.write_part(-1, 0.0, "solids", make_cloud(1)), Error);
  EXPECT_TRUE(series.entries().empty());

  // VTK itself fails (its temporary file cannot be opened): an Error, nothing on stderr.
  fs::create_directories(dir_ / "solids" / "solids_000002.vtp.tmp");
  ::testing::internal::CaptureStderr();
  try {
    series.write_part(2, 0.0, "solids", make_cloud(2));
    ::testing::internal::GetCapturedStderr();
    ADD_FAILURE() << "expected wetsep::Error";
  } catch (const Error& e) {
    EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
    EXPECT_NE(std::string(e.what()).find("solids_000002.vtp"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "solids" / "solids_000002.vtp"));
  EXPECT_TRUE(fs::is_directory(dir_ / "solids" / "solids_000002.vtp.tmp"));  // not ours to delete
  EXPECT_TRUE(series.entries().empty());

  // The output directory cannot be created under a regular file.
  const fs::path file = dir_ / "plain_file";
  { std::ofstream(file) << "x"; }
  try {
    VtkSeries s((file / "sub").string(), "case", Compression::none);
    FAIL() << "expected wetsep::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find((file / "sub").string()), std::string::npos) << e.what();
  }
}
