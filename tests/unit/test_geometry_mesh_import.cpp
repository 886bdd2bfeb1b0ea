// Mesh import through assimp: the same closed surfaces written in several formats (binary and
// ASCII STL, OBJ, PLY, glTF 2 with an embedded buffer) read back with the same topology, bounds,
// area and enclosed volume; node transforms and part names; transform_mesh, weld_vertices and the
// errors for missing and unreadable files.
#include <gtest/gtest.h>
#include <unistd.h>
#include "support/meshes.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"
#include "wetsep/geometry/mesh.hpp"

namespace fs = std::filesystem;
using wetsep::Box;
using wetsep::InputError;
using wetsep::kPi;
using wetsep::TriMesh;
using wetsep::Vec3;

namespace {

// ---------------------------------------------------------------------------------------------
// Shapes

using wetsep::test::box_mesh;

// Closed drum (cylinder with capped ends) about the z axis, `n` segments: 2n + 2 vertices,
// 4n triangles, normals outward.
TriMesh drum_mesh(int n, double r, double h, const Vec3& c) {
  TriMesh m;
  m.name = "drum";
  m.vertices.push_back(c);                      // 0: bottom centre
  m.vertices.push_back(c + Vec3(0.0, 0.0, h));  // 1: top centre
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    m.vertices.push_back(c + Vec3(r * std::cos(a), r * std::sin(a), 0.0));
  }
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    m.vertices.push_back(c + Vec3(r * std::cos(a), r * std::sin(a), h));
  }
  auto b = [n](int i) { return 2 + (i % n); };
  auto t = [n](int i) { return 2 + n + (i % n); };
  for (int i = 0; i < n; ++i) {
    m.triangles.push_back({0, b(i + 1), b(i)});
    m.triangles.push_back({1, t(i), t(i + 1)});
    m.triangles.push_back({b(i), b(i + 1), t(i + 1)});
    m.triangles.push_back({b(i), t(i + 1), t(i)});
  }
  return m;
}

// Enclosed volume by the divergence theorem (positive for outward normals).
double volume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  return v;
}

// Every edge of a closed, consistently oriented, welded surface is used exactly once in each
// direction.
bool closed_and_oriented(const TriMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    if (count != 1) return false;
    auto it = directed.find({edge.second, edge.first});
    if (it == directed.end() || it->second != 1) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Writers (the binary STL writer is the library's own)

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.9g", static_cast<double>(static_cast<float>(v)));
  return buf;
}

std::string fmt(const Vec3& v) {
  return fmt(v.x()) + " " + fmt(v.y()) + " " + fmt(v.z());
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  ASSERT_TRUE(f.good()) << path;
}

std::string ascii_stl(const TriMesh& m) {
  std::ostringstream s;
  s << "solid " << m.name << "\n";
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    s << "  facet normal " << fmt(m.normal(static_cast<int>(t))) << "\n    outer loop\n";
    for (int k = 0; k < 3; ++k) s << "      vertex " << fmt(m.vertices[m.triangles[t][k]]) << "\n";
    s << "    endloop\n  endfacet\n";
  }
  s << "endsolid " << m.name << "\n";
  return s.str();
}

// OBJ with one 'o' object per part (vertex indices are global and 1-based).
std::string obj(const std::vector<TriMesh>& parts) {
  std::ostringstream s;
  s << "# wetsep test\n";
  int offset = 1;
  for (const auto& m : parts) {
    s << "o " << m.name << "\n";
    for (const auto& v : m.vertices) s << "v " << fmt(v) << "\n";
    for (const auto& t : m.triangles)
      s << "f " << t[0] + offset << " " << t[1] + offset << " " << t[2] + offset << "\n";
    offset += static_cast<int>(m.vertices.size());
  }
  return s.str();
}

// The unit-free box [lo, hi] as six OBJ quads (the importer must triangulate them).
std::string obj_box_quads(const Vec3& lo, const Vec3& hi) {
  const TriMesh b = box_mesh(lo, hi);
  std::ostringstream s;
  s << "o box\n";
  for (const auto& v : b.vertices) s << "v " << fmt(v) << "\n";
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q)
    s << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << " " << f[3] + 1 << "\n";
  return s.str();
}

std::string ply_ascii(const TriMesh& m) {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\ncomment wetsep test\n";
  s << "element vertex " << m.vertices.size() << "\n";
  s << "property float x\nproperty float y\nproperty float z\n";
  s << "element face " << m.triangles.size() << "\n";
  s << "property list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices) s << fmt(v) << "\n";
  for (const auto& t : m.triangles) s << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  return s.str();
}

std::string base64(const std::vector<unsigned char>& data) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < data.size(); i += 3) {
    const unsigned v = (data[i] << 16) | (data[i + 1] << 8) | data[i + 2];
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += table[v & 63];
  }
  if (i + 1 == data.size()) {
    const unsigned v = data[i] << 16;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == data.size()) {
    const unsigned v = (data[i] << 16) | (data[i + 1] << 8);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

template <class T>
void append_bytes(std::vector<unsigned char>& buf, T value) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  buf.insert(buf.end(), b, b + sizeof(T));
}

struct GltfNode {
  std::string name;
  int mesh = -1;                    // index into the meshes given to gltf()
  std::vector<int> children;        // node indices
  std::vector<double> translation;  // empty or 3 values
  std::vector<double> rotation;     // empty or quaternion x, y, z, w
  std::vector<double> scale;        // empty or 3 values
};

std::string json_array(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + fmt(v[i]);
  return s + "]";
}

// glTF 2 with one buffer embedded as a base64 data URI; positions float32, indices uint16 (5123)
// or uint32 (5125). `roots` are the scene's root nodes.
std::string gltf(const std::vector<TriMesh>& meshes, const std::vector<GltfNode>& nodes,
                 const std::vector<int>& roots, int index_type) {
  std::vector<unsigned char> buf;
  std::ostringstream views, accessors, mesh_json;
  int view = 0;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const TriMesh& mesh = meshes[m];
    const std::size_t pos_offset = buf.size();
    Vec3 lo = mesh.vertices.front(), hi = mesh.vertices.front();
    for (const auto& v : mesh.vertices) {
      for (int c = 0; c < 3; ++c) append_bytes(buf, static_cast<float>(v[c]));
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    const std::size_t pos_len = buf.size() - pos_offset;
    const std::size_t idx_offset = buf.size();
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) {
        if (index_type == 5123)
          append_bytes(buf, static_cast<std::uint16_t>(t[k]));
        else
          append_bytes(buf, static_cast<std::uint32_t>(t[k]));
      }
    const std::size_t idx_len = buf.size() - idx_offset;
    while (buf.size() % 4) buf.push_back(0);
    if (m) {
      views << ",";
      accessors << ",";
      mesh_json << ",";
    }
    views << "{\"buffer\":0,\"byteOffset\":" << pos_offset << ",\"byteLength\":" << pos_len
          << ",\"target\":34962},{\"buffer\":0,\"byteOffset\":" << idx_offset
          << ",\"byteLength\":" << idx_len << ",\"target\":34963}";
    accessors << "{\"bufferView\":" << view
              << ",\"componentType\":5126,\"count\":" << mesh.vertices.size()
              << ",\"type\":\"VEC3\",\"min\":" << json_array({lo.x(), lo.y(), lo.z()})
              << ",\"max\":" << json_array({hi.x(), hi.y(), hi.z()})
              << "},{\"bufferView\":" << view + 1 << ",\"componentType\":" << index_type
              << ",\"count\":" << 3 * mesh.triangles.size() << ",\"type\":\"SCALAR\"}";
    mesh_json << "{\"name\":\"" << mesh.name
              << "\",\"primitives\":[{\"attributes\":{\"POSITION\":" << view
              << "},\"indices\":" << view + 1 << ",\"mode\":4}]}";
    view += 2;
  }
  std::ostringstream node_json;
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    const GltfNode& node = nodes[n];
    if (n) node_json << ",";
    node_json << "{\"name\":\"" << node.name << "\"";
    if (node.mesh >= 0) node_json << ",\"mesh\":" << node.mesh;
    if (!node.children.empty()) {
      node_json << ",\"children\":[";
      for (std::size_t c = 0; c < node.children.size(); ++c)
        node_json << (c ? "," : "") << node.children[c];
      node_json << "]";
    }
    if (!node.translation.empty()) node_json << ",\"translation\":" << json_array(node.translation);
    if (!node.rotation.empty()) node_json << ",\"rotation\":" << json_array(node.rotation);
    if (!node.scale.empty()) node_json << ",\"scale\":" << json_array(node.scale);
    node_json << "}";
  }
  std::ostringstream root_json;
  for (std::size_t r = 0; r < roots.size(); ++r) root_json << (r ? "," : "") << roots[r];
  std::ostringstream s;
  s << "{\"asset\":{\"version\":\"2.0\",\"generator\":\"wetsep test\"},\"scene\":0,"
    << "\"scenes\":[{\"nodes\":[" << root_json.str() << "]}],\"nodes\":[" << node_json.str()
    << "],\"meshes\":[" << mesh_json.str() << "],\"buffers\":[{\"byteLength\":" << buf.size()
    << ",\"uri\":\"data:application/octet-stream;base64," << base64(buf) << "\"}],\"bufferViews\":["
    << views.str() << "],\"accessors\":[" << accessors.str() << "]}\n";
  return s.str();
}

std::string gltf_single(const TriMesh& m, int index_type) {
  GltfNode node;
  node.name = m.name;
  node.mesh = 0;
  return gltf({m}, {node}, {0}, index_type);
}

// ---------------------------------------------------------------------------------------------

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = fs::temp_directory_path() / ("wetsep_mesh_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& file) const { return (dir_ / file).string(); }

  fs::path dir_;
};

// Every format, for one mesh; returns the path written.
enum class Format { stl_binary, stl_ascii, obj, ply, gltf_u16, gltf_u32 };

const char* format_name(Format f) {
  switch (f) {
    case Format::stl_binary:
      return "stl_binary";
    case Format::stl_ascii:
      return "stl_ascii";
    case Format::obj:
      return "obj";
    case Format::ply:
      return "ply";
    case Format::gltf_u16:
      return "gltf_u16";
    case Format::gltf_u32:
      return "gltf_u32";
  }
  return "?";
}

std::string write_format(Format f, const TriMesh& m, const fs::path& dir) {
  const std::string stem = (dir / (m.name + "_" + format_name(f))).string();
  switch (f) {
    case Format::stl_binary:
      wetsep::write_stl(m, stem + ".stl");
      return stem + ".stl";
    case Format::stl_ascii:
      write_text(stem + ".stl", ascii_stl(m));
      return stem + ".stl";
    case Format::obj:
      write_text(stem + ".obj", obj({m}));
      return stem + ".obj";
    case Format::ply:
      write_text(stem + ".ply", ply_ascii(m));
      return stem + ".ply";
    case Format::gltf_u16:
      write_text(stem + ".gltf", gltf_single(m, 5123));
      return stem + ".gltf";
    case Format::gltf_u32:
      write_text(stem + ".gltf", gltf_single(m, 5125));
      return stem + ".gltf";
  }
  return "";
}

const Format kFormats[] = {Format::stl_binary, Format::stl_ascii, Format::obj,
                           Format::ply,        Format::gltf_u16,  Format::gltf_u32};

void expect_vec_near(const Vec3& a, const Vec3& b, double tol, const std::string& what) {
  EXPECT_LE((a - b).norm(), tol) << what << ": (" << a.transpose() << ") vs (" << b.transpose()
                                 << ")";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Round trips

class MeshImportFormats : public TempDir {};

TEST_F(MeshImportFormats, BoxReadsBackIdenticallyInEveryFormat) {
  // Coordinates exactly representable in float: every format must give the same numbers.
  const Vec3 lo(-1.0, -0.5, 0.25), hi(2.0, 1.5, 1.25);
  const TriMesh box = box_mesh(lo, hi);
  for (Format f : kFormats) {
    SCOPED_TRACE(format_name(f));
    const std::string file = write_format(f, box, dir_);
    const TriMesh m = wetsep::read_mesh_file_merged(file);
    EXPECT_EQ(m.triangles.size(), 12u);
    EXPECT_EQ(m.vertices.size(), 8u);
    const Box b = m.bounds();
    expect_vec_near(b.min, lo, 0.0, "bounds.min");
    expect_vec_near(b.max, hi, 0.0, "bounds.max");
    EXPECT_NEAR(m.area(), 2.0 * (3.0 * 2.0 + 3.0 * 1.0 + 2.0 * 1.0), 1e-12);
    EXPECT_NEAR(volume(m), 6.0, 1e-12);  // positive: the winding (outward normals) is kept
    EXPECT_TRUE(closed_and_oriented(m));
    for (const auto& t : m.triangles)
      for (int k = 0; k < 3; ++k) {
        EXPECT_GE(t[k], 0);
        EXPECT_LT(t[k], static_cast<int>(m.vertices.size()));
      }

    const auto parts = wetsep::read_mesh_file(file);
    ASSERT_EQ(parts.size(), 1u);
    EXPECT_EQ(parts[0].triangles.size(), 12u);
    if (f != Format::stl_binary && f != Format::stl_ascii) {
      // Indexed formats keep their sharing (STL: see ReadMeshFileWeldsStlCorners below).
      EXPECT_EQ(parts[0].vertices.size(), 8u);
      EXPECT_TRUE(closed_and_oriented(parts[0]));
    }
    EXPECT_FALSE(parts[0].name.empty());
    EXPECT_NEAR(volume(parts[0]), 6.0, 1e-12);
    EXPECT_NEAR(parts[0].area(), 22.0, 1e-12);
  }
}

// TriMesh promises that vertices shared by triangles are welded on import. read_mesh_file relies
// on aiProcess_JoinIdenticalVertices, which also compares the per-vertex normals assimp's STL
// reader copies from the facet normals: each box corner then stays three vertices (24 in all) and
// the parts are not closed by index. Only read_mesh_file_merged (which welds by position) gives 8.
// Disabled until read_mesh_file welds by position too; run with --gtest_also_run_disabled_tests.
TEST_F(MeshImportFormats, ReadMeshFileWeldsStlCorners) {
  const TriMesh box = box_mesh(Vec3(-1.0, -0.5, 0.25), Vec3(2.0, 1.5, 1.25));
  for (Format f : {Format::stl_binary, Format::stl_ascii}) {
    SCOPED_TRACE(format_name(f));
    const auto parts = wetsep::read_mesh_file(write_format(f, box, dir_));
    ASSERT_EQ(parts.size(), 1u);
    EXPECT_EQ(parts[0].triangles.size(), 12u);
    EXPECT_EQ(parts[0].vertices.size(), 8u);
    EXPECT_TRUE(closed_and_oriented(parts[0]));
  }
}

TEST_F(MeshImportFormats, ObjQuadsAreTriangulated) {
  const Vec3 lo(-1.0, -0.5, 0.25), hi(2.0, 1.5, 1.25);
  write_text(path("quads.obj"), obj_box_quads(lo, hi));
  const TriMesh m = wetsep::read_mesh_file_merged(path("quads.obj"));
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(m.vertices.size(), 8u);
  EXPECT_NEAR(m.area(), 22.0, 1e-12);
  EXPECT_NEAR(volume(m), 6.0, 1e-12);
  EXPECT_TRUE(closed_and_oriented(m));
}

TEST_F(MeshImportFormats, DrumAgreesAcrossFormatsWithinFloatPrecision) {
  const int n = 48;
  const double r = 0.15, h = 0.04;
  const Vec3 c(0.1, -0.2, 0.3);
  const TriMesh drum = drum_mesh(n, r, h, c);
  const double v_exact = 0.5 * n * r * r * std::sin(2.0 * kPi / n) * h;
  const double a_exact = n * r * r * std::sin(2.0 * kPi / n) + n * 2.0 * r * std::sin(kPi / n) * h;
  ASSERT_NEAR(volume(drum), v_exact, 1e-14);
  ASSERT_NEAR(drum.area(), a_exact, 1e-14);

  const TriMesh ref = wetsep::read_mesh_file_merged(write_format(Format::stl_binary, drum, dir_));
  for (Format f : kFormats) {
    SCOPED_TRACE(format_name(f));
    const TriMesh m = wetsep::read_mesh_file_merged(write_format(f, drum, dir_));
    EXPECT_EQ(m.triangles.size(), static_cast<std::size_t>(4 * n));
    EXPECT_EQ(m.vertices.size(), static_cast<std::size_t>(2 * n + 2));
    EXPECT_TRUE(closed_and_oriented(m));
    const Box b = m.bounds(), rb = ref.bounds();
    expect_vec_near(b.min, rb.min, 1e-7, "bounds.min");
    expect_vec_near(b.max, rb.max, 1e-7, "bounds.max");
    expect_vec_near(b.min, c - Vec3(r, r, 0.0), 1e-6, "bounds.min (exact)");
    expect_vec_near(b.max, c + Vec3(r, r * std::sin(2.0 * kPi * (n / 4) / n), h), 1e-6,
                    "bounds.max (exact)");
    EXPECT_NEAR(m.area(), ref.area(), 1e-6 * a_exact);
    EXPECT_NEAR(volume(m), volume(ref), 1e-6 * v_exact + 1e-7 * c.norm() * a_exact);
    EXPECT_NEAR(m.area(), a_exact, 1e-6 * a_exact);
    EXPECT_NEAR(volume(m), v_exact, 1e-5 * v_exact);
  }
}

// ---------------------------------------------------------------------------------------------
// Parts and node transforms

TEST_F(MeshImportFormats, ObjWithTwoObjectsGivesTwoNamedParts) {
  TriMesh a = box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  a.name = "left";
  TriMesh b = box_mesh(Vec3(3, 0, 0), Vec3(4, 2, 1));
  b.name = "right";
  write_text(path("two.obj"), obj({a, b}));
  const auto parts = wetsep::read_mesh_file(path("two.obj"));
  ASSERT_EQ(parts.size(), 2u);
  std::map<std::string, TriMesh> by_name;
  for (const auto& p : parts) by_name[p.name] = p;
  ASSERT_EQ(by_name.count("left"), 1u);
  ASSERT_EQ(by_name.count("right"), 1u);
  const TriMesh& l = by_name["left"];
  const TriMesh& r = by_name["right"];
  EXPECT_EQ(l.triangles.size(), 12u);
  EXPECT_EQ(r.triangles.size(), 12u);
  EXPECT_EQ(l.vertices.size(), 8u);
  EXPECT_EQ(r.vertices.size(), 8u);
  expect_vec_near(l.bounds().min, Vec3(0, 0, 0), 0.0, "left.min");
  expect_vec_near(l.bounds().max, Vec3(1, 1, 1), 0.0, "left.max");
  expect_vec_near(r.bounds().min, Vec3(3, 0, 0), 0.0, "right.min");
  expect_vec_near(r.bounds().max, Vec3(4, 2, 1), 0.0, "right.max");
  EXPECT_NEAR(volume(l), 1.0, 1e-12);
  EXPECT_NEAR(volume(r), 2.0, 1e-12);

  const TriMesh all = wetsep::read_mesh_file_merged(path("two.obj"));
  EXPECT_EQ(all.name, "two");  // several parts: named after the file
  EXPECT_EQ(all.triangles.size(), 24u);
  EXPECT_EQ(all.vertices.size(), 16u);
  EXPECT_NEAR(volume(all), 3.0, 1e-12);
  expect_vec_near(all.bounds().min, Vec3(0, 0, 0), 0.0, "all.min");
  expect_vec_near(all.bounds().max, Vec3(4, 2, 1), 0.0, "all.max");
}

TEST_F(MeshImportFormats, MergedWeldsVerticesSharedAcrossParts) {
  // Two unit cubes sharing the face x = 1: 16 vertices in the file, 12 distinct positions.
  TriMesh a = box_mesh(Vec3(0, 0, 0), Vec3(1, 1, 1));
  a.name = "a";
  TriMesh b = box_mesh(Vec3(1, 0, 0), Vec3(2, 1, 1));
  b.name = "b";
  write_text(path("pair.obj"), obj({a, b}));
  const TriMesh all = wetsep::read_mesh_file_merged(path("pair.obj"));
  EXPECT_EQ(all.triangles.size(), 24u);
  EXPECT_EQ(all.vertices.size(), 12u);
  EXPECT_NEAR(volume(all), 2.0, 1e-12);
}

TEST_F(MeshImportFormats, GltfTwoNodesGiveTwoPartsWithNodeTranslation) {
  const TriMesh box = box_mesh(Vec3(-0.5, -0.5, -0.5), Vec3(0.5, 0.5, 0.5));
  GltfNode fixed, moved;
  fixed.name = "fixed";
  fixed.mesh = 0;
  moved.name = "moved";
  moved.mesh = 0;
  moved.translation = {10.0, -2.0, 0.5};
  for (int index_type : {5123, 5125}) {
    SCOPED_TRACE(index_type);
    write_text(path("two.gltf"), gltf({box}, {fixed, moved}, {0, 1}, index_type));
    const auto parts = wetsep::read_mesh_file(path("two.gltf"));
    ASSERT_EQ(parts.size(), 2u);
    std::map<std::string, TriMesh> by_name;
    for (const auto& p : parts) by_name[p.name] = p;
    ASSERT_EQ(by_name.count("fixed"), 1u) << parts[0].name << ", " << parts[1].name;
    ASSERT_EQ(by_name.count("moved"), 1u) << parts[0].name << ", " << parts[1].name;
    expect_vec_near(by_name["fixed"].bounds().min, Vec3(-0.5, -0.5, -0.5), 1e-12, "fixed.min");
    expect_vec_near(by_name["fixed"].bounds().max, Vec3(0.5, 0.5, 0.5), 1e-12, "fixed.max");
    expect_vec_near(by_name["moved"].bounds().min, Vec3(9.5, -2.5, 0.0), 1e-12, "moved.min");
    expect_vec_near(by_name["moved"].bounds().max, Vec3(10.5, -1.5, 1.0), 1e-12, "moved.max");
    for (const auto& p : parts) {
      EXPECT_EQ(p.triangles.size(), 12u);
      EXPECT_NEAR(volume(p), 1.0, 1e-12);
    }
    const TriMesh all = wetsep::read_mesh_file_merged(path("two.gltf"));
    EXPECT_EQ(all.triangles.size(), 24u);
    EXPECT_EQ(all.vertices.size(), 16u);
    EXPECT_NEAR(volume(all), 2.0, 1e-12);
  }
}

TEST_F(MeshImportFormats, GltfNestedNodeTransformsCompose) {
  // parent: translation (5, 0, 0); child: rotation 90 degrees about z and scale 2. A vertex x of
  // the child's mesh lands at T_parent * (R_child * (S_child * x)).
  const TriMesh box = box_mesh(Vec3(0, 0, 0), Vec3(1, 2, 3));
  GltfNode parent, child;
  parent.name = "parent";
  parent.children = {1};
  parent.translation = {5.0, 0.0, 0.0};
  child.name = "child";
  child.mesh = 0;
  const double s = std::sqrt(0.5);
  child.rotation = {0.0, 0.0, s, s};
  child.scale = {2.0, 2.0, 2.0};
  write_text(path("nested.gltf"), gltf({box}, {parent, child}, {0}, 5123));
  const auto parts = wetsep::read_mesh_file(path("nested.gltf"));
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].name, "child");
  // Rotating (x, y, z) by 90 degrees about z gives (-y, x, z): the box [0,2]x[0,4]x[0,6] becomes
  // [-4,0]x[0,2]x[0,6], then shifted by 5 in x.
  expect_vec_near(parts[0].bounds().min, Vec3(1.0, 0.0, 0.0), 1e-6, "min");
  expect_vec_near(parts[0].bounds().max, Vec3(5.0, 2.0, 6.0), 1e-6, "max");
  EXPECT_NEAR(volume(parts[0]), 48.0, 1e-5);  // a proper rotation keeps the orientation
}

// ---------------------------------------------------------------------------------------------
// transform_mesh and weld_vertices

TEST(TransformMesh, ScaleThenRotateThenTranslate) {
  TriMesh m = box_mesh(Vec3(0, 0, 0), Vec3(1000, 2000, 3000));  // millimetres
  const std::vector<Vec3> before = m.vertices;
  const Vec3 shift(0.5, -1.0, 2.0);
  wetsep::transform_mesh(m, 0.001, Vec3(0, 0, 4.0) /* need not be unit */, kPi / 2, shift);
  ASSERT_EQ(m.vertices.size(), before.size());
  for (std::size_t i = 0; i < before.size(); ++i) {
    const Vec3 scaled = 0.001 * before[i];
    const Vec3 expected = shift + Vec3(-scaled.y(), scaled.x(), scaled.z());
    expect_vec_near(m.vertices[i], expected, 1e-12, "vertex " + std::to_string(i));
  }
  // Not translate-then-rotate, not rotate-about-the-scaled-centre: the box [0,1]x[0,2]x[0,3]
  // rotated about z lies in [-2,0]x[0,1]x[0,3], then shifted.
  expect_vec_near(m.bounds().min, shift + Vec3(-2.0, 0.0, 0.0), 1e-12, "min");
  expect_vec_near(m.bounds().max, shift + Vec3(0.0, 1.0, 3.0), 1e-12, "max");
  EXPECT_NEAR(volume(m), 6.0, 1e-12);
  EXPECT_EQ(m.triangles.size(), 12u);
}

TEST(TransformMesh, RotationAboutAnArbitraryAxisIsRightHanded) {
  TriMesh m;
  m.vertices = {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  m.triangles = {{0, 1, 2}};
  // 120 degrees about (1,1,1) cycles the axes x -> y -> z -> x.
  wetsep::transform_mesh(m, 1.0, Vec3(1, 1, 1), 2.0 * kPi / 3.0, Vec3::Zero());
  expect_vec_near(m.vertices[0], Vec3(0, 1, 0), 1e-12, "x");
  expect_vec_near(m.vertices[1], Vec3(0, 0, 1), 1e-12, "y");
  expect_vec_near(m.vertices[2], Vec3(1, 0, 0), 1e-12, "z");
}

TEST(WeldVertices, MergesNearDuplicatesAndDropsDegenerateTriangles) {
  // A unit square as two triangles with unshared (slightly perturbed) corner copies, plus a
  // sliver whose corners collapse onto one vertex when welded.
  const double eps = 1e-7;
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0),       Vec3(1, 0, 0),       Vec3(1, 1, 0),       // 0 1 2
                Vec3(eps, -eps, 0),  Vec3(1, 1, eps),     Vec3(0, 1, 0),       // 3 4 5
                Vec3(1 + eps, 1, 0), Vec3(1, 1 - eps, 0), Vec3(0.5, 0.5, 0)};  // 6 7 8
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {2, 6, 7}, {0, 3, 8}};
  wetsep::weld_vertices(m, 1e-6);
  // 3 ~ 0; 4, 6, 7 ~ 2. Triangle {2, 6, 7} collapses to a point and {0, 3, 8} to an edge.
  EXPECT_EQ(m.vertices.size(), 5u);
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_NEAR(m.area(), 1.0, 1e-6);
  // The survivors now share the diagonal by index.
  std::set<int> first(m.triangles[0].begin(), m.triangles[0].end());
  std::set<int> second(m.triangles[1].begin(), m.triangles[1].end());
  std::vector<int> shared;
  for (int v : first)
    if (second.count(v)) shared.push_back(v);
  EXPECT_EQ(shared.size(), 2u);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(t[k], 0);
      EXPECT_LT(t[k], static_cast<int>(m.vertices.size()));
    }
}

TEST(WeldVertices, KeepsVerticesFartherThanTheTolerance) {
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(2e-6, 0, 0)};
  m.triangles = {{0, 1, 2}, {3, 1, 2}};
  wetsep::weld_vertices(m, 1e-6);
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 2u);
  // Near-duplicates across the boundary of the welding grid's cells are still merged.
  TriMesh n;
  const double tol = 1e-3;
  n.vertices = {
      Vec3(2 * tol - 1e-9, 0, 0), Vec3(2 * tol + 1e-9, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0),
      Vec3(-1e-9, -1e-9, -1e-9),  Vec3(1e-9, 1e-9, 1e-9)};
  n.triangles = {{0, 2, 3}, {1, 2, 3}, {4, 2, 3}, {5, 2, 3}};
  wetsep::weld_vertices(n, tol);
  EXPECT_EQ(n.vertices.size(), 4u);
}

TEST(WeldVertices, ZeroToleranceMergesExactDuplicatesOnly) {
  TriMesh m;
  m.vertices = {Vec3(0.25, 0.5, 0.75), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.25, 0.5, 0.75),
                Vec3(0.25, 0.5, 0.75 + 1e-15)};
  m.triangles = {{0, 1, 2}, {3, 1, 2}, {4, 1, 2}};
  wetsep::weld_vertices(m, 0.0);
  EXPECT_EQ(m.vertices.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 3u);
}

// ---------------------------------------------------------------------------------------------
// Errors

class MeshImportErrors : public TempDir {};

TEST_F(MeshImportErrors, MissingFileThrowsInputErrorNamingTheFile) {
  const std::string file = path("no_such_mesh.stl");
  for (int merged = 0; merged < 2; ++merged) {
    try {
      if (merged)
        (void)wetsep::read_mesh_file_merged(file);
      else
        (void)wetsep::read_mesh_file(file);
      ADD_FAILURE() << "no exception";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file);
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  }
}

TEST_F(MeshImportErrors, GarbageFilesThrowInputErrorNamingTheFile) {
  std::string binary_junk;
  for (int i = 0; i < 57; ++i) binary_junk += static_cast<char>((i * 37 + 11) & 0xff);
  const std::vector<std::pair<std::string, std::string>> files = {
      {"junk.stl", binary_junk},
      {"short.stl", "not a mesh"},
      {"junk.ply", "this is not a ply file\n\x01\x02\x03"},
      {"junk.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [ {"},
      {"junk.xyzmesh", "garbage garbage garbage\n"},
      {"empty.obj", ""},
      {"lines_only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n"},
      {"points_only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\np 1 2 3\n"},
      {"too_few_facets.stl",
       std::string(80, 'x') + std::string("\x10\x00\x00\x00", 4) + std::string(50, '\0')},
  };
  for (const auto& [name, content] : files) {
    SCOPED_TRACE(name);
    write_text(path(name), content);
    try {
      const auto parts = wetsep::read_mesh_file(path(name));
      ADD_FAILURE() << "no exception, " << parts.size() << " parts";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), path(name));
      EXPECT_NE(std::string(e.what()).find(path(name)), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not an InputError: " << e.what();
    }
  }
}

TEST_F(MeshImportErrors, WriteStlToAnUnwritablePathThrows) {
  const TriMesh box = box_mesh(Vec3::Zero(), Vec3::Ones());
  EXPECT_THROW(wetsep::write_stl(box, path("no_such_dir/box.stl")), wetsep::Error);
}
