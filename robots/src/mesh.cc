#include "formation/robots/mesh.h"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <filesystem>

#include "formation/robots/robot_model.h"

namespace formation {

Eigen::Vector3d TriangleMesh::min_corner() const {
  if (positions.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d m = vertex(0);
  for (std::size_t i = 1; i < num_vertices(); ++i) m = m.cwiseMin(vertex(i));
  return m;
}

Eigen::Vector3d TriangleMesh::max_corner() const {
  if (positions.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d m = vertex(0);
  for (std::size_t i = 1; i < num_vertices(); ++i) m = m.cwiseMax(vertex(i));
  return m;
}

std::shared_ptr<const TriangleMesh> LoadMesh(const std::string& path, const Eigen::Vector3d& scale) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw RobotError(path + ": mesh file not found");
  if (!scale.allFinite() || scale.cwiseAbs().minCoeff() == 0.0)
    throw RobotError(path + ": mesh scale must be finite and non-zero on every axis");

  Assimp::Importer importer;
  // Keep the coordinates as authored (URDF meshes are z-up); apply <unit>.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                         aiProcess_GenNormals | aiProcess_PreTransformVertices;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode) throw RobotError(path + ": cannot read mesh: " + importer.GetErrorString());

  auto mesh = std::make_shared<TriangleMesh>();
  // A negative determinant mirrors the mesh: flip the winding to keep faces outward.
  const bool mirror = scale.x() * scale.y() * scale.z() < 0.0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const auto base = static_cast<std::uint32_t>(mesh->num_vertices());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      mesh->positions.push_back(static_cast<float>(p.x * scale.x()));
      mesh->positions.push_back(static_cast<float>(p.y * scale.y()));
      mesh->positions.push_back(static_cast<float>(p.z * scale.z()));
      Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
      if (am->mNormals) {
        // Normals transform with the inverse transpose of the scale.
        n = Eigen::Vector3d(am->mNormals[v].x / scale.x(), am->mNormals[v].y / scale.y(),
                            am->mNormals[v].z / scale.z());
        const double len = n.norm();
        n = len > 0.0 && std::isfinite(len) ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ();
      }
      mesh->normals.push_back(static_cast<float>(n.x()));
      mesh->normals.push_back(static_cast<float>(n.y()));
      mesh->normals.push_back(static_cast<float>(n.z()));
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      mesh->indices.push_back(base + face.mIndices[0]);
      mesh->indices.push_back(base + face.mIndices[mirror ? 2 : 1]);
      mesh->indices.push_back(base + face.mIndices[mirror ? 1 : 2]);
    }
  }
  if (mesh->num_triangles() == 0) throw RobotError(path + ": mesh has no triangles");
  return mesh;
}

}  // namespace formation
