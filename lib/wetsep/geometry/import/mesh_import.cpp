// The only translation unit that includes assimp.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/import/mesh_files.hpp"

namespace wetsep {

namespace {

std::string extension_list() {
  std::string s;
  for (const auto& e : mesh_file_extensions()) s += (s.empty() ? "" : ", ") + e.substr(1);
  return s;
}

// What assimp would not say clearly: an empty file, and a binary STL shorter than its header's
// triangle count needs (assimp then tries it as ASCII and reports something unrelated).
void precheck(const std::string& path, const std::string& ext) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path, 0, 0, "", "cannot read the mesh file: " + ec.message());
  if (size == 0) throw InputError(path, 0, 0, "", "the mesh file is empty");
  if (ext != ".stl") return;
  std::ifstream f(path, std::ios::binary);
  char head[84] = {};
  f.read(head, 84);
  const std::string start(head,
                          static_cast<std::size_t>(std::min<std::streamsize>(f.gcount(), 84)));
  const bool ascii = start.rfind("solid", 0) == 0 && start.find('\0') == std::string::npos;
  if (ascii) return;
  if (size < 84)
    throw InputError(path, 0, 0, "",
                     "truncated binary STL: " + std::to_string(size) +
                         " bytes, shorter than the 84-byte header");
  std::uint32_t n = 0;
  std::copy_n(head + 80, 4, reinterpret_cast<char*>(&n));
  const std::uintmax_t need = 84 + 50ull * n;
  if (size < need)
    throw InputError(path, 0, 0, "",
                     "truncated binary STL: the header announces " + std::to_string(n) +
                         " triangles (" + std::to_string(need) + " bytes) but the file has " +
                         std::to_string(size) + " bytes");
}

void collect(const std::string& path, const aiScene* scene, const aiNode* node,
             const aiMatrix4x4& parent, std::vector<TriMesh>& out) {
  const aiMatrix4x4 transform = parent * node->mTransformation;
  for (unsigned k = 0; k < node->mNumMeshes; ++k) {
    const aiMesh* m = scene->mMeshes[node->mMeshes[k]];
    TriMesh mesh;
    std::string name = node->mName.length > 0 ? node->mName.C_Str() : "";
    if (m->mName.length > 0 && (name.empty() || node->mNumMeshes > 1)) {
      name = name.empty() ? m->mName.C_Str() : name + "/" + m->mName.C_Str();
    }
    mesh.name = name.empty() ? "mesh" + std::to_string(out.size()) : name;
    mesh.vertices.reserve(m->mNumVertices);
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = transform * m->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw InputError(path, 0, 0, "",
                         "mesh '" + mesh.name + "': vertex " + std::to_string(v) +
                             " has a non-finite coordinate (NaN or infinity)");
      mesh.vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines are not walls
      mesh.triangles.push_back({static_cast<int>(face.mIndices[0]),
                                static_cast<int>(face.mIndices[1]),
                                static_cast<int>(face.mIndices[2])});
    }
    if (!mesh.triangles.empty()) out.push_back(std::move(mesh));
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    collect(path, scene, node->mChildren[c], transform, out);
}

}  // namespace

const std::vector<std::string>& mesh_file_extensions() {
  static const std::vector<std::string> e{".stl", ".obj",  ".ply", ".gltf", ".glb", ".3mf",
                                          ".dae", ".step", ".stp", ".iges", ".igs"};
  return e;
}

std::vector<TriMesh> read_mesh_file(const std::string& path, const MeshReadOptions& options) {
  if (!std::filesystem::exists(path)) throw InputError(path, 0, 0, "", "mesh file not found");
  const std::string ext = lower_extension(path);
  const auto& known = mesh_file_extensions();
  if (std::find(known.begin(), known.end(), ext) == known.end())
    throw InputError(path, 0, 0, "",
                     "unknown mesh format '" + (ext.empty() ? std::string("(no extension)") : ext) +
                         "'; wetsep reads " + extension_list());
  precheck(path, ext);
  if (is_cad_file(path)) return read_cad_file(path, options);
  Assimp::Importer importer;
  // Triangulate polygons, weld identical vertices (edges become shared by index), drop points and
  // lines. No normal generation: the wall contact uses geometry only.
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                  aiProcess_SortByPType | aiProcess_FindDegenerates);
  if (!scene || !scene->mRootNode) {
    throw InputError(path, 0, 0, "", std::string("cannot read mesh: ") + importer.GetErrorString());
  }
  std::vector<TriMesh> meshes;
  collect(path, scene, scene->mRootNode, aiMatrix4x4(), meshes);
  if (meshes.empty()) throw InputError(path, 0, 0, "", "the file holds no triangles");
  // assimp's JoinIdenticalVertices also compares per-face normals (STL), so weld by position:
  // shared edges and vertices must be shared by index.
  for (auto& m : meshes) {
    const Box b = m.bounds();
    weld_vertices(m, 1e-9 * (b.max - b.min).norm());
  }
  return meshes;
}

void write_mesh_file(const std::vector<TriMesh>& parts, const std::string& path) {
  const std::string ext = lower_extension(path);
  std::string format;
  if (ext == ".stl")
    format = "stlb";
  else if (ext == ".obj")
    format = "obj";
  else if (ext == ".ply")
    format = "plyb";
  else if (ext == ".gltf")
    format = "gltf2";
  else if (ext == ".glb")
    format = "glb2";
  else if (ext == ".3mf")
    format = "3mf";
  else if (ext == ".dae")
    format = "collada";
  else
    throw Error("cannot write mesh format '" + ext + "' (" + path + ")");
  if (parts.empty()) throw Error("no mesh to write to " + path);
  const unsigned n = static_cast<unsigned>(parts.size());
  aiScene scene;  // owns (and deletes) everything below
  scene.mRootNode = new aiNode();
  scene.mRootNode->mName = aiString(std::string("root"));
  scene.mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene.mNumMaterials = 1;
  scene.mMeshes = new aiMesh*[n];
  scene.mNumMeshes = n;
  scene.mRootNode->mChildren = new aiNode*[n];
  scene.mRootNode->mNumChildren = n;
  for (unsigned k = 0; k < n; ++k) {
    const TriMesh& mesh = parts[k];
    aiNode* node = new aiNode();
    node->mName = aiString(mesh.name);
    node->mParent = scene.mRootNode;
    node->mMeshes = new unsigned[1]{k};
    node->mNumMeshes = 1;
    scene.mRootNode->mChildren[k] = node;
    aiMesh* m = new aiMesh();
    scene.mMeshes[k] = m;
    m->mName = aiString(mesh.name);
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    m->mMaterialIndex = 0;
    m->mNumVertices = static_cast<unsigned>(mesh.vertices.size());
    m->mVertices = new aiVector3D[m->mNumVertices];
    for (unsigned v = 0; v < m->mNumVertices; ++v)
      m->mVertices[v] = aiVector3D(static_cast<ai_real>(mesh.vertices[v].x()),
                                   static_cast<ai_real>(mesh.vertices[v].y()),
                                   static_cast<ai_real>(mesh.vertices[v].z()));
    m->mNumFaces = static_cast<unsigned>(mesh.triangles.size());
    m->mFaces = new aiFace[m->mNumFaces];
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      m->mFaces[f].mNumIndices = 3;
      m->mFaces[f].mIndices = new unsigned[3];
      for (int c = 0; c < 3; ++c)
        m->mFaces[f].mIndices[c] = static_cast<unsigned>(mesh.triangles[f][c]);
    }
  }
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, format, path) != AI_SUCCESS)
    throw Error("cannot write " + path + ": " + exporter.GetErrorString());
}

}  // namespace wetsep
