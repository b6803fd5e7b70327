// Display meshes: a URDF's STL loads at its scale, large meshes are
// simplified to the budget keeping their shape, materials of OBJ files give
// colours, and a missing file is an error naming it.
#include "formation/render/mesh_loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "formation/render/render_error.h"
#include "formation/render/robot_visuals.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;

void ExpectUnitNormals(const TriangleMesh& m) {
  ASSERT_EQ(m.normals.size(), m.positions.size());
  for (std::size_t i = 0; i < m.normals.size(); i += 3)
    ASSERT_NEAR(std::hypot(m.normals[i], m.normals[i + 1], m.normals[i + 2]), 1.0, 1e-4) << i;
  for (std::uint32_t k : m.indices) ASSERT_LT(k, m.vertex_count());
}

TEST(LoadMeshFile, LoadsTheBurgerBaseStlAtItsScale) {
  const std::string dir = FindTurtlebot3Dir();
  if (dir.empty()) GTEST_SKIP() << "TurtleBot3 meshes not found (set FORMATION_TURTLEBOT3_DIR)";
  const std::string path = dir + "/meshes/bases/burger_base.stl";
  MeshLoadOptions full;
  full.scale = 0.001;
  full.max_triangles = 0;
  const TriangleMesh whole = LoadMeshFile(path, full);
  EXPECT_EQ(whole.triangle_count(), 34320u);  // binary STL: (1716084 - 84) / 50
  const Bounds3 b = MeshBounds(whole);
  // About 0.14 m across and tall, in metres (the file is in millimetres).
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(b.max(k) - b.min(k), 0.10) << k;
    EXPECT_LT(b.max(k) - b.min(k), 0.20) << k;
  }
  ExpectUnitNormals(whole);

  MeshLoadOptions display = full;
  display.max_triangles = 3000;
  const TriangleMesh small = LoadMeshFile(path, display);
  EXPECT_LE(small.triangle_count(), 3000u * 5 / 4);
  EXPECT_GT(small.triangle_count(), 1000u);
  const Bounds3 s = MeshBounds(small);
  EXPECT_LT((s.min - b.min).norm(), 0.01);  // the shape's extent survives
  EXPECT_LT((s.max - b.max).norm(), 0.01);
  ExpectUnitNormals(small);
  EXPECT_TRUE(small.colours.empty());  // STL: no materials, the part's colour is used
}

TEST(SimplifyMesh, ReducesAFineGridToTheBudget) {
  TriangleMesh grid;  // 100 x 100 cells of a gentle bump, unshared vertices as an STL has
  const int n = 100;
  auto z = [](double x, double y) { return 0.1 * std::exp(-((x - 0.5) * (x - 0.5) + (y - 0.5) * (y - 0.5)) * 8); };
  auto corner = [&](int i, int j) {
    const double x = static_cast<double>(i) / n, y = static_cast<double>(j) / n;
    grid.positions.insert(grid.positions.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z(x, y))});
    grid.normals.insert(grid.normals.end(), {0, 0, 1});
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      corner(i, j), corner(i + 1, j), corner(i + 1, j + 1);
      corner(i, j), corner(i + 1, j + 1), corner(i, j + 1);
    }
  for (std::uint32_t k = 0; k < grid.vertex_count(); ++k) grid.indices.push_back(k);
  ASSERT_EQ(grid.triangle_count(), 20000u);
  const TriangleMesh s = SimplifyMesh(grid, 500);
  EXPECT_LE(s.triangle_count(), 625u);
  EXPECT_GT(s.triangle_count(), 50u);
  const Bounds3 b = MeshBounds(s);
  EXPECT_NEAR(b.min.x(), 0.0, 1e-6);
  EXPECT_NEAR(b.max.y(), 1.0, 1e-6);
  EXPECT_NEAR(b.max.z(), 0.1, 0.01);
  ExpectUnitNormals(s);
  // Welding alone shares the vertices: (n + 1)^2 positions.
  EXPECT_EQ(SimplifyMesh(grid, 0).triangle_count(), 20000u);
  EXPECT_LT(SimplifyMesh(grid, 0).vertex_count(), 6u * 20000u / 3u);
}

TEST(LoadMeshFile, AnObjKeepsItsMaterialColour) {
  const fs::path dir = fs::temp_directory_path() / "formation_render_mesh_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "red.mtl") << "newmtl red\nKd 0.9 0.1 0.1\n";
  std::ofstream(dir / "tri.obj") << "mtllib red.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  MeshLoadOptions o;
  o.scale = 2.0;
  const TriangleMesh m = LoadMeshFile((dir / "tri.obj").string(), o);
  EXPECT_EQ(m.triangle_count(), 4u);
  ASSERT_EQ(m.colours.size(), m.positions.size());
  EXPECT_NEAR(m.colours[0], 0.9f, 1e-6);
  EXPECT_NEAR(m.colours[1], 0.1f, 1e-6);
  EXPECT_NEAR(MeshBounds(m).max.x(), 2.0, 1e-6);
  ExpectUnitNormals(m);
  fs::remove_all(dir);
}

TEST(LoadMeshFile, AMissingOrEmptyFileIsAnErrorNamingIt) {
  try {
    LoadMeshFile("/nonexistent/base.stl");
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/base.stl"), std::string::npos) << e.what();
  }
  const fs::path junk = fs::temp_directory_path() / "formation_render_mesh_junk.stl";
  std::ofstream(junk) << "solid nothing\nendsolid nothing\n";
  EXPECT_THROW(LoadMeshFile(junk.string()), RenderError);
  fs::remove(junk);
  MeshLoadOptions bad;
  bad.scale = 0.0;
  EXPECT_THROW(LoadMeshFile("/bin/sh", bad), RenderError);
}

TEST(PrimitiveMeshes, HaveTheUrdfSizesAndOutwardNormals) {
  for (const TriangleMesh& m : {BoxMesh(0.2, 0.4, 0.6), CylinderMesh(0.1, 0.5), SphereMesh(0.3)}) {
    ExpectUnitNormals(m);
    // Each triangle's winding agrees with its normal (counter-clockwise from outside).
    for (std::size_t t = 0; t < m.triangle_count(); ++t) {
      auto p = [&](int k) {
        const std::uint32_t i = m.indices[3 * t + k];
        return Eigen::Vector3f(m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]);
      };
      const std::uint32_t i0 = m.indices[3 * t];
      const Eigen::Vector3f n(m.normals[3 * i0], m.normals[3 * i0 + 1], m.normals[3 * i0 + 2]);
      ASSERT_GT((p(1) - p(0)).cross(p(2) - p(0)).dot(n), 0.0f) << t;
    }
  }
  const Bounds3 box = MeshBounds(BoxMesh(0.2, 0.4, 0.6));
  EXPECT_NEAR(box.max.x(), 0.1, 1e-6);
  EXPECT_NEAR(box.min.z(), -0.3, 1e-6);
  const Bounds3 cyl = MeshBounds(CylinderMesh(0.1, 0.5));
  EXPECT_NEAR(cyl.max.z(), 0.25, 1e-6);  // axis z, length 0.5
  EXPECT_NEAR(cyl.max.x(), 0.1, 1e-6);
  EXPECT_NEAR(MeshBounds(SphereMesh(0.3)).max.z(), 0.3, 1e-6);
}

TEST(Turtlebot3BurgerVisual, PlacesItsFourPartsAsTheUrdfDoes) {
  const std::string dir = FindTurtlebot3Dir();
  if (dir.empty()) GTEST_SKIP() << "TurtleBot3 meshes not found";
  const std::vector<MeshPart> parts = Turtlebot3BurgerVisual(dir);
  ASSERT_EQ(parts.size(), 4u);
  std::size_t triangles = 0;
  for (const MeshPart& p : parts) triangles += p.mesh->triangle_count();
  EXPECT_LE(triangles, 8000u * 5 / 4);  // the default budget for the whole robot
  EXPECT_TRUE(parts[0].use_body_colour);
  EXPECT_NEAR(parts[1].origin.translation().y(), 0.08, 1e-12);   // left tyre
  EXPECT_NEAR(parts[2].origin.translation().y(), -0.08, 1e-12);  // right tyre
  EXPECT_NEAR(parts[3].origin.translation().z(), 0.182, 1e-12);  // the LDS on top
}

}  // namespace
}  // namespace formation::render
