// Triangle meshes: loaded from files (STL, Collada, OBJ and whatever else
// assimp reads) or tessellated from URDF primitives. Plain arrays, ready for
// a renderer or a convex-hull builder; no physics engine involved.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace formation {

struct TriangleMesh {
  std::vector<float> positions;       // x, y, z per vertex, m
  std::vector<float> normals;         // x, y, z per vertex, unit (same count as positions)
  std::vector<std::uint32_t> indices;  // three per triangle, counter-clockwise seen from outside

  std::size_t num_vertices() const { return positions.size() / 3; }
  std::size_t num_triangles() const { return indices.size() / 3; }
  Eigen::Vector3d vertex(std::size_t i) const {
    return {positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]};
  }
  // Axis-aligned bounds of the vertices (zero for an empty mesh).
  Eigen::Vector3d min_corner() const;
  Eigen::Vector3d max_corner() const;
};

// Reads every mesh of the file at `path`, flattens its node hierarchy into one
// mesh in the file's frame, and multiplies coordinates by `scale` (the URDF's
// per-axis scale). Collada's <unit> is applied, its up axis is not (the
// coordinates are taken as authored, as URDF tools do). Points and lines are
// dropped. Throws RobotError naming the file when it cannot be read or holds
// no triangles.
std::shared_ptr<const TriangleMesh> LoadMesh(const std::string& path,
                                             const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

}  // namespace formation
