#include "wetsep/geometry/mesh.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <unordered_map>

#include "wetsep/core/error.hpp"

namespace wetsep {

Box TriMesh::bounds() const {
  Box b;
  if (vertices.empty()) return b;
  b.min = b.max = vertices.front();
  for (const auto& v : vertices) {
    b.min = b.min.cwiseMin(v);
    b.max = b.max.cwiseMax(v);
  }
  return b;
}

double TriMesh::area() const {
  double a = 0.0;
  for (const auto& t : triangles)
    a += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  return a;
}

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

bool is_cad_file(const std::string& path) {
  const std::string e = lower_extension(path);
  return e == ".step" || e == ".stp" || e == ".iges" || e == ".igs";
}

double TriMesh::signed_volume() const {
  double v = 0.0;
  for (const auto& t : triangles) v += vertices[t[0]].dot(vertices[t[1]].cross(vertices[t[2]]));
  return v / 6.0;
}

Vec3 TriMesh::normal(int t) const {
  const auto& tri = triangles[t];
  return (vertices[tri[1]] - vertices[tri[0]])
      .cross(vertices[tri[2]] - vertices[tri[0]])
      .normalized();
}

void transform_mesh(TriMesh& mesh, double scale, const Vec3& axis, double angle,
                    const Vec3& translate) {
  const Mat3 r = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  for (auto& v : mesh.vertices) v = translate + r * (scale * v);
}

void weld_vertices(TriMesh& mesh, double tolerance) {
  if (mesh.vertices.empty()) return;
  // Hash cells of twice the tolerance, but never so small that cell indices overflow; a zero
  // tolerance merges exact duplicates only (they share a cell).
  double scale = 1.0;
  for (const auto& v : mesh.vertices) scale = std::max(scale, v.cwiseAbs().maxCoeff());
  const double cell = std::max(2.0 * tolerance, 1e-9 * scale);
  auto key = [&](long long i, long long j, long long k) {
    return static_cast<std::uint64_t>(i) * 73856093ULL ^
           static_cast<std::uint64_t>(j) * 19349663ULL ^
           static_cast<std::uint64_t>(k) * 83492791ULL;
  };
  std::unordered_multimap<std::uint64_t, int> grid;
  std::vector<int> remap(mesh.vertices.size());
  std::vector<Vec3> kept;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3& p = mesh.vertices[v];
    const long long ci = static_cast<long long>(std::floor(p.x() / cell));
    const long long cj = static_cast<long long>(std::floor(p.y() / cell));
    const long long ck = static_cast<long long>(std::floor(p.z() / cell));
    int found = -1;
    for (long long di = -1; di <= 1 && found < 0; ++di)
      for (long long dj = -1; dj <= 1 && found < 0; ++dj)
        for (long long dk = -1; dk <= 1 && found < 0; ++dk) {
          auto range = grid.equal_range(key(ci + di, cj + dj, ck + dk));
          for (auto it = range.first; it != range.second; ++it)
            if ((kept[it->second] - p).norm() <= tolerance) {
              found = it->second;
              break;
            }
        }
    if (found < 0) {
      found = static_cast<int>(kept.size());
      kept.push_back(p);
      grid.emplace(key(ci, cj, ck), found);
    }
    remap[v] = found;
  }
  std::vector<std::array<int, 3>> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const std::array<int, 3> n{remap[t[0]], remap[t[1]], remap[t[2]]};
    if (n[0] == n[1] || n[1] == n[2] || n[0] == n[2]) continue;
    tris.push_back(n);
  }
  mesh.vertices = std::move(kept);
  mesh.triangles = std::move(tris);
}

void write_stl(const TriMesh& mesh, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw Error("cannot write STL file " + path);
  char header[80] = {};
  const std::string title = "wetsep " + mesh.name;
  std::copy_n(title.begin(), std::min<std::size_t>(title.size(), 79), header);
  f.write(header, 80);
  const std::uint32_t n = static_cast<std::uint32_t>(mesh.triangles.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Vec3 nrm = mesh.normal(static_cast<int>(t));
    float buf[12];
    for (int c = 0; c < 3; ++c) buf[c] = static_cast<float>(nrm[c]);
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c)
        buf[3 + 3 * k + c] = static_cast<float>(mesh.vertices[mesh.triangles[t][k]][c]);
    f.write(reinterpret_cast<const char*>(buf), sizeof(buf));
    const std::uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
  if (!f) throw Error("error while writing STL file " + path);
}

}  // namespace wetsep
