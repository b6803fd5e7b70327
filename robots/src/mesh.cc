#include "formation/robots/mesh.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "formation/robots/robot_model.h"
#include "internal/files.h"

namespace formation {
namespace {

// Triangles a file may expand to (instanced nodes included), before any
// simplification: bounds the memory a small file can claim.
constexpr std::size_t kMaxExpandedTriangles = 4000000;

// Every file assimp opens (the mesh, an OBJ's .mtl, a glTF's buffers):
// regular, bounded, inside the allowed folders. What it refused is kept
// for the message.
class BoundedIOSystem final : public Assimp::DefaultIOSystem {
 public:
  BoundedIOSystem(std::size_t max_bytes, std::vector<std::string> folders, std::vector<std::string> confine_to)
      : max_bytes_(max_bytes), folders_(std::move(folders)), confine_to_(std::move(confine_to)) {}

  bool Exists(const char* file) const override { return Allowed(file); }
  Assimp::IOStream* Open(const char* file, const char* mode = "rb") override {
    if (std::strpbrk(mode, "wa+")) return nullptr;  // read only
    if (!Allowed(file)) return nullptr;
    return DefaultIOSystem::Open(file, mode);
  }
  const std::string& refused() const { return refused_; }

 private:
  bool Allowed(const char* file) const {
    try {
      internal::CheckRegularFile(file, max_bytes_, "mesh");
    } catch (const RobotError& e) {
      if (refused_.empty()) refused_ = e.what();
      return false;
    }
    if (!folders_.empty() && !internal::InsideFolders(file, folders_)) {
      if (refused_.empty()) refused_ = std::string(file) + ": outside the allowed folders";
      return false;
    }
    if (!confine_to_.empty() && !internal::InsideFolders(file, confine_to_)) {
      if (refused_.empty()) refused_ = std::string(file) + ": outside the folders this run may read";
      return false;
    }
    return true;
  }

  std::size_t max_bytes_;
  std::vector<std::string> folders_;
  std::vector<std::string> confine_to_;
  mutable std::string refused_;
};

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Unit face normals, accumulated (area-weighted) per vertex.
void ComputeNormals(TriangleMesh& m) {
  std::vector<Eigen::Vector3d> n(m.num_vertices(), Eigen::Vector3d::Zero());
  for (std::size_t t = 0; t < m.num_triangles(); ++t) {
    const std::uint32_t a = m.indices[3 * t], b = m.indices[3 * t + 1], c = m.indices[3 * t + 2];
    const Eigen::Vector3d face = (m.vertex(b) - m.vertex(a)).cross(m.vertex(c) - m.vertex(a));
    n[a] += face;
    n[b] += face;
    n[c] += face;
  }
  m.normals.resize(m.positions.size());
  for (std::size_t v = 0; v < n.size(); ++v) {
    const double len = n[v].norm();
    const Eigen::Vector3d u = len > 0.0 && std::isfinite(len) ? Eigen::Vector3d(n[v] / len) : Eigen::Vector3d::UnitZ();
    for (int k = 0; k < 3; ++k) m.normals[3 * v + k] = static_cast<float>(u(k));
  }
}

// Shares vertices equal in every stream given (positions, and normals when
// `with_normals`), dropping the others' duplicates.
void Weld(TriangleMesh& m, bool with_normals) {
  const std::size_t n = m.num_vertices();
  std::vector<meshopt_Stream> streams{{m.positions.data(), 3 * sizeof(float), 3 * sizeof(float)}};
  if (with_normals) streams.push_back({m.normals.data(), 3 * sizeof(float), 3 * sizeof(float)});
  std::vector<unsigned> remap(n);
  const std::size_t unique = meshopt_generateVertexRemapMulti(remap.data(), m.indices.data(), m.indices.size(), n,
                                                              streams.data(), streams.size());
  std::vector<float> positions(3 * unique), normals(3 * unique);
  meshopt_remapVertexBuffer(positions.data(), m.positions.data(), n, 3 * sizeof(float), remap.data());
  meshopt_remapVertexBuffer(normals.data(), m.normals.data(), n, 3 * sizeof(float), remap.data());
  meshopt_remapIndexBuffer(m.indices.data(), m.indices.data(), m.indices.size(), remap.data());
  m.positions = std::move(positions);
  m.normals = std::move(normals);
}

// Simplifies to at most max_triangles: clustering (meshopt_simplifySloppy,
// fast) down to twice that, then edge collapses that keep the surface
// (meshopt_simplify), and clustering again where topology stops them.
// Vertices are kept from the original set.
void Simplify(TriangleMesh& m, std::size_t max_triangles, const std::string& path) {
  Weld(m, /*with_normals=*/false);  // collapses need connected triangles
  const std::size_t target = 3 * max_triangles;
  std::vector<unsigned> out = m.indices;
  std::size_t count = out.size();
  auto sloppy = [&](std::size_t to) {
    std::vector<unsigned> in(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(count));
    count = meshopt_simplifySloppy(out.data(), in.data(), in.size(), m.positions.data(), m.num_vertices(),
                                   3 * sizeof(float), to, /*target_error=*/1.0f, nullptr);
  };
  if (count > 2 * target) sloppy(2 * target);
  if (count > target) {
    std::vector<unsigned> in(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(count));
    count = meshopt_simplify(out.data(), in.data(), in.size(), m.positions.data(), m.num_vertices(),
                             3 * sizeof(float), target, /*target_error=*/1.0f, 0, nullptr);
  }
  if (count > target) sloppy(target);
  out.resize(count);
  if (count == 0 || count > target)
    throw RobotError(path + ": mesh of " + std::to_string(m.num_triangles()) + " triangles cannot be simplified to " +
                     std::to_string(max_triangles) + ": simplify it (e.g. with Blender or meshlab) before use");
  // Keep only the vertices still used.
  std::vector<unsigned> remap(m.num_vertices());
  const std::size_t used = meshopt_optimizeVertexFetchRemap(remap.data(), out.data(), out.size(), m.num_vertices());
  std::vector<float> positions(3 * used);
  meshopt_remapVertexBuffer(positions.data(), m.positions.data(), m.num_vertices(), 3 * sizeof(float), remap.data());
  meshopt_remapIndexBuffer(out.data(), out.data(), out.size(), remap.data());
  m.positions = std::move(positions);
  m.indices.assign(out.begin(), out.end());
  ComputeNormals(m);
}

}  // namespace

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

const std::vector<std::string>& MeshFormats() {
  static const std::vector<std::string> formats = {"stl", "dae", "obj", "ply", "off", "3ds", "gltf", "glb"};
  return formats;
}

std::shared_ptr<const TriangleMesh> LoadMesh(const std::string& path, const Eigen::Vector3d& scale) {
  MeshLoadOptions o;
  o.scale = scale;
  return LoadMesh(path, o);
}

std::shared_ptr<const TriangleMesh> LoadMesh(const std::string& path, const MeshLoadOptions& options) {
  const Eigen::Vector3d& scale = options.scale;
  if (!scale.allFinite() || scale.cwiseAbs().minCoeff() == 0.0)
    throw RobotError(path + ": mesh scale must be finite and non-zero on every axis");
  std::string ext = std::filesystem::path(path).extension().string();
  ext = Lower(ext.empty() ? ext : ext.substr(1));
  const std::vector<std::string>& formats = MeshFormats();
  if (std::find(formats.begin(), formats.end(), ext) == formats.end()) {
    std::string known;
    for (const std::string& f : formats) known += (known.empty() ? "." : ", .") + f;
    throw RobotError(path + ": not a mesh format this loader reads (" + known + ")");
  }
  internal::CheckRegularFile(path, options.max_bytes, "mesh");
  if (!options.allowed_folders.empty() && !internal::InsideFolders(path, options.allowed_folders))
    throw RobotError(path + ": mesh outside the allowed folders");
  if (!options.confine_to.empty() && !internal::InsideFolders(path, options.confine_to))
    throw RobotError(path + ": mesh outside the folders this run may read");

  Assimp::Importer importer;
  auto* io = new BoundedIOSystem(options.max_bytes, options.allowed_folders, options.confine_to);
  importer.SetIOHandler(io);  // the importer owns it
  // Keep the coordinates as authored (URDF meshes are z-up); apply <unit>.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Vertices are shared, the node hierarchy flattened and missing normals
  // made below: faster than assimp's own steps for these on large meshes.
  const unsigned flags = aiProcess_Triangulate | aiProcess_SortByPType;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene || !scene->mRootNode) {
    const std::string why = io->refused().empty() ? importer.GetErrorString() : io->refused();
    throw RobotError(path + ": cannot read mesh: " + why);
  }

  auto mesh = std::make_shared<TriangleMesh>();
  // Depth first through the nodes, each mesh placed by its node's transform.
  struct Pending {
    const aiNode* node;
    aiMatrix4x4 transform;
  };
  std::vector<Pending> stack{{scene->mRootNode, scene->mRootNode->mTransformation}};
  std::size_t triangles = 0;
  if (scene->mRootNode->mNumChildren == 0 && scene->mRootNode->mNumMeshes == scene->mNumMeshes) {
    std::size_t vertices = 0, faces = 0;  // the common case, one node: room for all at once
    for (unsigned k = 0; k < scene->mNumMeshes; ++k) {
      vertices += scene->mMeshes[k]->mNormals ? scene->mMeshes[k]->mNumVertices : 3 * scene->mMeshes[k]->mNumFaces;
      faces += scene->mMeshes[k]->mNumFaces;
    }
    if (faces <= kMaxExpandedTriangles) {
      mesh->positions.reserve(3 * vertices);
      mesh->normals.reserve(3 * vertices);
      mesh->indices.reserve(3 * faces);
    }
  }
  while (!stack.empty()) {
    const Pending item = stack.back();
    stack.pop_back();
    for (unsigned c = 0; c < item.node->mNumChildren; ++c)
      stack.push_back({item.node->mChildren[c], item.transform * item.node->mChildren[c]->mTransformation});
    Eigen::Matrix3d linear;
    Eigen::Vector3d offset;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) linear(r, k) = item.transform[r][k];
      offset(r) = item.transform[r][3];
    }
    const Eigen::Matrix3d to_scaled = scale.asDiagonal() * linear;
    const Eigen::Matrix3d normal_map = to_scaled.inverse().transpose();
    // A mirroring transform turns faces inside out: flip their winding back.
    const bool mirror = to_scaled.determinant() < 0.0;
    for (unsigned k = 0; k < item.node->mNumMeshes; ++k) {
      const unsigned index = item.node->mMeshes[k];
      if (index >= scene->mNumMeshes) continue;
      const aiMesh* am = scene->mMeshes[index];
      if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
      triangles += am->mNumFaces;
      if (triangles > kMaxExpandedTriangles)
        throw RobotError(path + ": mesh has more than " + std::to_string(kMaxExpandedTriangles) +
                         " triangles: simplify it before use");
      auto position = [&](unsigned v) {
        const aiVector3D& p = am->mVertices[v];
        return Eigen::Vector3d(to_scaled * Eigen::Vector3d(p.x, p.y, p.z) + scale.cwiseProduct(offset));
      };
      auto push = [&mesh](const Eigen::Vector3d& q, const Eigen::Vector3d& n) {
        for (int i = 0; i < 3; ++i) mesh->positions.push_back(static_cast<float>(q(i)));
        for (int i = 0; i < 3; ++i) mesh->normals.push_back(static_cast<float>(n(i)));
      };
      auto unit = [](const Eigen::Vector3d& n) {
        const double len = n.norm();
        return len > 0.0 && std::isfinite(len) ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ();
      };
      if (am->mNormals) {
        const auto base = static_cast<std::uint32_t>(mesh->num_vertices());
        for (unsigned v = 0; v < am->mNumVertices; ++v) {
          const aiVector3D& n = am->mNormals[v];
          push(position(v), unit(normal_map * Eigen::Vector3d(n.x, n.y, n.z)));
        }
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
          const aiFace& face = am->mFaces[f];
          if (face.mNumIndices != 3) continue;
          if (std::max({face.mIndices[0], face.mIndices[1], face.mIndices[2]}) >= am->mNumVertices) continue;
          mesh->indices.push_back(base + face.mIndices[0]);
          mesh->indices.push_back(base + face.mIndices[mirror ? 2 : 1]);
          mesh->indices.push_back(base + face.mIndices[mirror ? 1 : 2]);
        }
      } else {
        // No normals in the file: flat faces, each with its own corners.
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
          const aiFace& face = am->mFaces[f];
          if (face.mNumIndices != 3) continue;
          if (std::max({face.mIndices[0], face.mIndices[1], face.mIndices[2]}) >= am->mNumVertices) continue;
          const Eigen::Vector3d a = position(face.mIndices[0]);
          const Eigen::Vector3d b = position(face.mIndices[mirror ? 2 : 1]);
          const Eigen::Vector3d c = position(face.mIndices[mirror ? 1 : 2]);
          const Eigen::Vector3d n = unit((b - a).cross(c - a));
          const auto base = static_cast<std::uint32_t>(mesh->num_vertices());
          push(a, n);
          push(b, n);
          push(c, n);
          for (std::uint32_t k = 0; k < 3; ++k) mesh->indices.push_back(base + k);
        }
      }
    }
  }
  if (mesh->num_triangles() == 0) throw RobotError(path + ": mesh has no triangles");
  for (float x : mesh->positions)
    if (!std::isfinite(x)) throw RobotError(path + ": mesh has a non-finite vertex coordinate");
  mesh->source_triangles = mesh->num_triangles();
  Weld(*mesh, /*with_normals=*/true);
  if (options.max_triangles > 0 && mesh->num_triangles() > options.max_triangles)
    Simplify(*mesh, options.max_triangles, path);
  return mesh;
}

}  // namespace formation
