#include "formation/robots/mesh.h"

#include <gtest/gtest.h>

#include "formation/robots/robot_model.h"
#include "test_urdfs.h"

namespace formation {
namespace {

using testing::TempDir;

TEST(LoadMesh, ReadsAsciiStlAndAppliesTheScalePerAxis) {
  TempDir dir;
  const std::string path = dir.Write("sq.stl", testing::SquareStl(1.0));
  auto mesh = LoadMesh(path, Eigen::Vector3d(0.5, 2.0, 1.0));
  EXPECT_EQ(mesh->num_triangles(), 2u);
  EXPECT_EQ(mesh->num_vertices(), 4u);  // shared corners joined
  EXPECT_TRUE(mesh->min_corner().isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_NEAR(mesh->max_corner().x(), 0.5, 1e-6);
  EXPECT_NEAR(mesh->max_corner().y(), 2.0, 1e-6);
  ASSERT_EQ(mesh->normals.size(), mesh->positions.size());
  EXPECT_NEAR(mesh->normals[2], 1.0, 1e-6);  // +z, as the facets say
}

TEST(LoadMesh, ReadsObj) {
  TempDir dir;
  auto mesh = LoadMesh(dir.Write("cube.obj", testing::CubeObj()), Eigen::Vector3d::Constant(0.1));
  EXPECT_EQ(mesh->num_triangles(), 12u);
  EXPECT_NEAR((mesh->max_corner() - mesh->min_corner()).norm(), 0.1 * std::sqrt(3.0), 1e-6);
}

TEST(LoadMesh, ReadsColladaInItsUnits) {
  TempDir dir;
  auto mesh = LoadMesh(dir.Write("tri.dae", testing::TriangleDae()));
  EXPECT_EQ(mesh->num_triangles(), 1u);
  // 2 units of 1 cm: 0.02 m.
  EXPECT_NEAR(mesh->max_corner().x(), 0.02, 1e-6);
  EXPECT_NEAR(mesh->max_corner().y(), 0.02, 1e-6);
  EXPECT_NEAR(mesh->max_corner().z(), 0.0, 1e-9);  // z-up kept as authored
}

TEST(LoadMesh, AMirroringScaleKeepsFacesOutward) {
  TempDir dir;
  const std::string path = dir.Write("sq.stl", testing::SquareStl(1.0));
  auto plain = LoadMesh(path);
  auto mirrored = LoadMesh(path, Eigen::Vector3d(-1, 1, 1));
  // The first triangle's winding (normal by cross product) still agrees with the vertex normals.
  auto face_normal_z = [](const TriangleMesh& m) {
    const Eigen::Vector3d a = m.vertex(m.indices[0]), b = m.vertex(m.indices[1]), c = m.vertex(m.indices[2]);
    return (b - a).cross(c - a).z();
  };
  EXPECT_GT(face_normal_z(*plain), 0.0);
  EXPECT_GT(face_normal_z(*mirrored), 0.0);
  EXPECT_GT(mirrored->normals[2], 0.0);
}

TEST(LoadMesh, MissingOrUnreadableFilesAreRobotErrorsNamingThem) {
  TempDir dir;
  try {
    LoadMesh((dir.path() / "nope.stl").string());
    FAIL() << "no error";
  } catch (const RobotError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.stl"), std::string::npos) << e.what();
  }
  const std::string junk = dir.Write("junk.stl", "this is not a mesh at all\n");
  try {
    LoadMesh(junk);
    FAIL() << "no error";
  } catch (const RobotError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.stl"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadMesh(dir.Write("sq.stl", testing::SquareStl()), Eigen::Vector3d(1, 0, 1)), RobotError);
}

}  // namespace
}  // namespace formation
