#include "formation/render/mesh_loader.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>

#include "formation/render/render_error.h"

namespace formation::render {
namespace {

struct Welded {
  std::vector<float> positions;  // xyz per unique vertex
  std::vector<float> colours;    // rgb per unique vertex, or empty
  std::vector<std::uint32_t> indices;
};

// Merges vertices with equal position (and colour), ignoring normals.
Welded Weld(const TriangleMesh& mesh) {
  const std::size_t n = mesh.vertex_count();
  std::vector<std::uint32_t> indices = mesh.indices;
  if (indices.empty()) {
    indices.resize(n);
    for (std::size_t i = 0; i < n; ++i) indices[i] = static_cast<std::uint32_t>(i);
  }
  const bool coloured = mesh.colours.size() == mesh.positions.size();
  std::vector<meshopt_Stream> streams = {{mesh.positions.data(), sizeof(float) * 3, sizeof(float) * 3}};
  if (coloured) streams.push_back({mesh.colours.data(), sizeof(float) * 3, sizeof(float) * 3});
  std::vector<unsigned int> remap(n);
  const std::size_t unique = meshopt_generateVertexRemapMulti(remap.data(), indices.data(), indices.size(), n,
                                                              streams.data(), streams.size());
  Welded w;
  w.positions.resize(unique * 3);
  meshopt_remapVertexBuffer(w.positions.data(), mesh.positions.data(), n, sizeof(float) * 3, remap.data());
  if (coloured) {
    w.colours.resize(unique * 3);
    meshopt_remapVertexBuffer(w.colours.data(), mesh.colours.data(), n, sizeof(float) * 3, remap.data());
  }
  w.indices.resize(indices.size());
  meshopt_remapIndexBuffer(w.indices.data(), indices.data(), indices.size(), remap.data());
  return w;
}

// Per-corner normals: the area-weighted mean of the faces around the vertex
// that meet the corner's face at less than the crease angle. Then identical
// corners are shared again.
TriangleMesh WithCreaseNormals(const Welded& w, double crease_angle) {
  const std::size_t nv = w.positions.size() / 3, nf = w.indices.size() / 3;
  auto pos = [&w](std::uint32_t i) { return Eigen::Vector3f(w.positions[3 * i], w.positions[3 * i + 1], w.positions[3 * i + 2]); };
  std::vector<Eigen::Vector3f> face_n(nf);
  std::vector<std::vector<std::uint32_t>> around(nv);
  for (std::size_t f = 0; f < nf; ++f) {
    const std::uint32_t* t = &w.indices[3 * f];
    face_n[f] = (pos(t[1]) - pos(t[0])).cross(pos(t[2]) - pos(t[0]));  // |n| = 2 * area
    for (int k = 0; k < 3; ++k) around[t[k]].push_back(static_cast<std::uint32_t>(f));
  }
  const float cos_crease = static_cast<float>(std::cos(crease_angle));
  const bool coloured = !w.colours.empty();
  TriangleMesh corners;
  corners.positions.reserve(nf * 9);
  corners.normals.reserve(nf * 9);
  for (std::size_t f = 0; f < nf; ++f) {
    const float area = face_n[f].norm();
    if (!(area > 0.0f)) continue;  // degenerate: drop
    const Eigen::Vector3f nf_hat = face_n[f] / area;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = w.indices[3 * f + k];
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (std::uint32_t g : around[v]) {
        const float a = face_n[g].norm();
        if (a > 0.0f && face_n[g].dot(nf_hat) >= cos_crease * a) sum += face_n[g];
      }
      const Eigen::Vector3f n = sum.norm() > 0.0f ? Eigen::Vector3f(sum.normalized()) : nf_hat;
      const Eigen::Vector3f p = pos(v);
      corners.positions.insert(corners.positions.end(), {p.x(), p.y(), p.z()});
      corners.normals.insert(corners.normals.end(), {n.x(), n.y(), n.z()});
      if (coloured) corners.colours.insert(corners.colours.end(), {w.colours[3 * v], w.colours[3 * v + 1], w.colours[3 * v + 2]});
    }
  }
  // Share identical corners.
  const std::size_t n = corners.vertex_count();
  std::vector<meshopt_Stream> streams = {{corners.positions.data(), sizeof(float) * 3, sizeof(float) * 3},
                                         {corners.normals.data(), sizeof(float) * 3, sizeof(float) * 3}};
  if (coloured) streams.push_back({corners.colours.data(), sizeof(float) * 3, sizeof(float) * 3});
  std::vector<unsigned int> remap(n);
  const std::size_t unique = meshopt_generateVertexRemapMulti(remap.data(), nullptr, n, n, streams.data(), streams.size());
  TriangleMesh out;
  out.positions.resize(unique * 3);
  out.normals.resize(unique * 3);
  meshopt_remapVertexBuffer(out.positions.data(), corners.positions.data(), n, sizeof(float) * 3, remap.data());
  meshopt_remapVertexBuffer(out.normals.data(), corners.normals.data(), n, sizeof(float) * 3, remap.data());
  if (coloured) {
    out.colours.resize(unique * 3);
    meshopt_remapVertexBuffer(out.colours.data(), corners.colours.data(), n, sizeof(float) * 3, remap.data());
  }
  out.indices.resize(n);
  meshopt_remapIndexBuffer(out.indices.data(), nullptr, n, remap.data());
  meshopt_optimizeVertexCache(out.indices.data(), out.indices.data(), out.indices.size(), unique);
  return out;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

TriangleMesh SimplifyMesh(const TriangleMesh& mesh, std::size_t max_triangles, double crease_angle) {
  Welded w = Weld(mesh);
  const std::size_t target = max_triangles * 3;
  if (max_triangles > 0 && w.indices.size() > target) {
    const std::size_t nv = w.positions.size() / 3;
    std::vector<std::uint32_t> out(w.indices.size());
    std::size_t count = w.indices.size();
    for (float error : {0.01f, 0.05f, 0.2f}) {
      count = meshopt_simplify(out.data(), w.indices.data(), w.indices.size(), w.positions.data(), nv,
                               sizeof(float) * 3, target, error, 0, nullptr);
      if (count <= target + target / 4) break;
    }
    if (count > target + target / 4)  // topology prevents it (many small parts): cluster instead
      count = meshopt_simplifySloppy(out.data(), w.indices.data(), w.indices.size(), w.positions.data(), nv,
                                     sizeof(float) * 3, target, 1.0f, nullptr);
    out.resize(count);
    w.indices = std::move(out);
  }
  return WithCreaseNormals(w, crease_angle);
}

Bounds3 MeshBounds(const TriangleMesh& mesh) {
  Bounds3 b;
  if (mesh.positions.empty()) return b;
  b.min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  b.max = -b.min;
  for (std::size_t i = 0; i + 2 < mesh.positions.size(); i += 3) {
    const Eigen::Vector3d p(mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2]);
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
  }
  return b;
}

namespace {

// Appends a triangle with one normal for its three corners.
void FlatTriangle(TriangleMesh& m, const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                  const Eigen::Vector3f& n) {
  for (const Eigen::Vector3f* p : {&a, &b, &c}) {
    m.positions.insert(m.positions.end(), {p->x(), p->y(), p->z()});
    m.normals.insert(m.normals.end(), {n.x(), n.y(), n.z()});
    m.indices.push_back(static_cast<std::uint32_t>(m.indices.size()));
  }
}

}  // namespace

TriangleMesh BoxMesh(double sx, double sy, double sz) {
  TriangleMesh m;
  const Eigen::Vector3f h(static_cast<float>(sx / 2), static_cast<float>(sy / 2), static_cast<float>(sz / 2));
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.0f, 1.0f}) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n(axis) = sign;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      auto corner = [&](float a, float b) {
        Eigen::Vector3f p;
        p(axis) = sign * h(axis), p(u) = a * h(u), p(v) = b * h(v);
        return p;
      };
      // Counter-clockwise seen from outside.
      const Eigen::Vector3f p00 = corner(-1, -1), p10 = corner(1, -1), p11 = corner(1, 1), p01 = corner(-1, 1);
      if (sign > 0) {
        FlatTriangle(m, p00, p10, p11, n), FlatTriangle(m, p00, p11, p01, n);
      } else {
        FlatTriangle(m, p00, p11, p10, n), FlatTriangle(m, p00, p01, p11, n);
      }
    }
  return m;
}

TriangleMesh CylinderMesh(double radius, double length, int segments) {
  TriangleMesh m;
  const float r = static_cast<float>(radius), h = static_cast<float>(length / 2);
  segments = std::max(segments, 3);
  for (int i = 0; i < segments; ++i) {
    const double a0 = 2 * std::numbers::pi * i / segments, a1 = 2 * std::numbers::pi * (i + 1) / segments;
    const Eigen::Vector3f d0(static_cast<float>(std::cos(a0)), static_cast<float>(std::sin(a0)), 0);
    const Eigen::Vector3f d1(static_cast<float>(std::cos(a1)), static_cast<float>(std::sin(a1)), 0);
    const Eigen::Vector3f up(0, 0, 1);
    FlatTriangle(m, up * h, r * d0 + up * h, r * d1 + up * h, up);
    FlatTriangle(m, -up * h, r * d1 - up * h, r * d0 - up * h, -up);
    // The side, with smooth normals per corner.
    const Eigen::Vector3f q[4] = {r * d0 - up * h, r * d1 - up * h, r * d1 + up * h, r * d0 + up * h};
    const Eigen::Vector3f qn[4] = {d0, d1, d1, d0};
    for (int k : {0, 1, 2, 0, 2, 3}) {
      m.positions.insert(m.positions.end(), {q[k].x(), q[k].y(), q[k].z()});
      m.normals.insert(m.normals.end(), {qn[k].x(), qn[k].y(), qn[k].z()});
      m.indices.push_back(static_cast<std::uint32_t>(m.indices.size()));
    }
  }
  return m;
}

TriangleMesh SphereMesh(double radius, int segments) {
  TriangleMesh m;
  segments = std::max(segments, 4);
  const int rings = segments / 2;
  auto at = [&](int ring, int seg) {
    const double phi = std::numbers::pi * ring / rings, lambda = 2 * std::numbers::pi * seg / segments;
    return Eigen::Vector3f(static_cast<float>(std::sin(phi) * std::cos(lambda)),
                           static_cast<float>(std::sin(phi) * std::sin(lambda)), static_cast<float>(std::cos(phi)));
  };
  const float r = static_cast<float>(radius);
  auto vertex = [&](const Eigen::Vector3f& n) {
    m.positions.insert(m.positions.end(), {r * n.x(), r * n.y(), r * n.z()});
    m.normals.insert(m.normals.end(), {n.x(), n.y(), n.z()});
    m.indices.push_back(static_cast<std::uint32_t>(m.indices.size()));
  };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const Eigen::Vector3f a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (i > 0) vertex(a), vertex(b), vertex(d);
      if (i + 1 < rings) vertex(d), vertex(b), vertex(c);
    }
  return m;
}

TriangleMesh LoadMeshFile(const std::string& path, const MeshLoadOptions& options) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw RenderError(path + ": mesh file not found");
  if (!(options.scale > 0.0) || !std::isfinite(options.scale))
    throw RenderError(path + ": mesh scale must be > 0");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (!scene || !scene->mRootNode)
    throw RenderError(path + ": cannot read the mesh: " + importer.GetErrorString());
  const bool use_materials = Lower(std::filesystem::path(path).extension().string()) != ".stl";
  TriangleMesh raw;
  bool any_colour = false;
  std::vector<float> colours;
  const float s = static_cast<float>(options.scale);
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    aiColor4D diffuse(0.6f, 0.6f, 0.6f, 1.0f);
    if (use_materials && mesh->mMaterialIndex < scene->mNumMaterials &&
        aiGetMaterialColor(scene->mMaterials[mesh->mMaterialIndex], AI_MATKEY_COLOR_DIFFUSE, &diffuse) == AI_SUCCESS)
      any_colour = true;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) {
        const aiVector3D& v = mesh->mVertices[face.mIndices[k]];
        raw.positions.insert(raw.positions.end(), {v.x * s, v.y * s, v.z * s});
        const bool vc = use_materials && mesh->HasVertexColors(0);
        const aiColor4D c = vc ? mesh->mColors[0][face.mIndices[k]] : diffuse;
        any_colour = any_colour || vc;
        colours.insert(colours.end(), {c.r, c.g, c.b});
      }
    }
  }
  if (raw.positions.empty()) throw RenderError(path + ": the mesh has no triangles");
  if (any_colour) raw.colours = std::move(colours);
  return SimplifyMesh(raw, options.max_triangles, options.crease_angle);
}

}  // namespace formation::render
