// Triangle meshes: loaded from files (STL, Collada, OBJ and the other
// formats below, through assimp) or tessellated from URDF primitives. Plain
// arrays, ready for a renderer or a convex-hull builder; no physics engine
// involved. Mesh files are untrusted input: only regular files of bounded
// size are read, and every file assimp opens (a Collada's or OBJ's
// companions included) must lie in the allowed folders.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace formation {

inline constexpr std::size_t kMaxMeshBytes = 128u << 20;  // 128 MiB per mesh file
// Triangles a collision mesh keeps (the URDF loader's default): more are
// simplified with meshoptimizer. A physics engine uses a convex hull of far
// fewer points, so this only bounds the work.
inline constexpr std::size_t kCollisionTriangleBudget = 100000;

struct TriangleMesh {
  std::vector<float> positions;       // x, y, z per vertex, m
  std::vector<float> normals;         // x, y, z per vertex, unit (same count as positions)
  std::vector<std::uint32_t> indices;  // three per triangle, counter-clockwise seen from outside
  std::size_t source_triangles = 0;   // triangles in the file (more than num_triangles() when simplified)

  std::size_t num_vertices() const { return positions.size() / 3; }
  std::size_t num_triangles() const { return indices.size() / 3; }
  Eigen::Vector3d vertex(std::size_t i) const {
    return {positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]};
  }
  // Axis-aligned bounds of the vertices (zero for an empty mesh).
  Eigen::Vector3d min_corner() const;
  Eigen::Vector3d max_corner() const;
};

struct MeshLoadOptions {
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // the URDF's per-axis scale, finite and non-zero
  std::size_t max_triangles = 0;                    // > 0: simplify meshes with more triangles to this many
  std::size_t max_bytes = kMaxMeshBytes;            // every file read
  // Folders every file read must lie in (symbolic links resolved); empty: anywhere.
  std::vector<std::string> allowed_folders;
  // And folders every file read must also lie in (UrdfOptions::confine_to); empty: no such limit.
  std::vector<std::string> confine_to = {};
};

// File extensions LoadMesh reads (lower case, compared case-insensitively).
const std::vector<std::string>& MeshFormats();

// Reads every mesh of the file at `path`, flattens its node hierarchy into one
// mesh in the file's frame, and multiplies coordinates by the scale.
// Collada's <unit> is applied, its up axis is not (the coordinates are taken
// as authored, as URDF tools do). Points and lines are dropped; vertices
// with the same position and normal are shared. Throws RobotError naming the
// file: not a regular file, larger than max_bytes, an unknown format, outside
// the allowed folders, unreadable, or holding no triangles.
std::shared_ptr<const TriangleMesh> LoadMesh(const std::string& path, const MeshLoadOptions& options);
std::shared_ptr<const TriangleMesh> LoadMesh(const std::string& path,
                                             const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

}  // namespace formation
