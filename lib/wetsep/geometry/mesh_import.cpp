// The only translation unit that includes assimp.
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <filesystem>

#include "wetsep/core/error.hpp"
#include "wetsep/geometry/mesh.hpp"

namespace wetsep {

namespace {

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent,
             std::vector<TriMesh>& out) {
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
    collect(scene, node->mChildren[c], transform, out);
}

}  // namespace

std::vector<TriMesh> read_mesh_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError(path, 0, 0, "", "mesh file not found");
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
  collect(scene, scene->mRootNode, aiMatrix4x4(), meshes);
  if (meshes.empty()) throw InputError(path, 0, 0, "", "the file holds no triangles");
  // assimp's JoinIdenticalVertices also compares per-face normals (STL), so weld by position:
  // shared edges and vertices must be shared by index.
  for (auto& m : meshes) {
    const Box b = m.bounds();
    weld_vertices(m, 1e-9 * (b.max - b.min).norm());
  }
  return meshes;
}

}  // namespace wetsep
