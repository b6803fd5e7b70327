// Display meshes from files (STL, DAE, OBJ, ... through assimp), welded,
// simplified with meshoptimizer when large, with crease-aware normals.
#pragma once

#include <cstddef>
#include <string>

#include "formation/render/scene.h"

namespace formation::render {

struct MeshLoadOptions {
  double scale = 1.0;                 // e.g. 0.001 for a URDF mesh in millimetres
  std::size_t max_triangles = 4000;   // simplify above this; 0: never
  double crease_angle = 0.6;          // rad; sharper edges keep separate normals
};

// Throws RenderError naming the file when it is missing or has no triangles.
TriangleMesh LoadMeshFile(const std::string& path, const MeshLoadOptions& options = {});

// Reduces `mesh` to about `max_triangles` (positions welded first; normals
// recomputed with the crease angle). Vertex colours are kept.
TriangleMesh SimplifyMesh(const TriangleMesh& mesh, std::size_t max_triangles, double crease_angle = 0.6);

// URDF primitives as meshes, centred on their origin (URDF conventions: a
// cylinder's axis is z; sizes are full extents).
TriangleMesh BoxMesh(double size_x, double size_y, double size_z);
TriangleMesh CylinderMesh(double radius, double length, int segments = 32);
TriangleMesh SphereMesh(double radius, int segments = 24);

// Axis-aligned bounds of the positions (min and max corners).
struct Bounds3 {
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
};
Bounds3 MeshBounds(const TriangleMesh& mesh);

}  // namespace formation::render
