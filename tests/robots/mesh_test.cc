#include "formation/robots/mesh.h"

#include <gtest/gtest.h>
#include <sys/stat.h>  // mkfifo

#include <filesystem>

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

std::string MeshError(const std::string& path, const MeshLoadOptions& o = {}) {
  try {
    LoadMesh(path, o);
  } catch (const RobotError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(LoadMesh, OnlyRegularFilesOfBoundedSizeAreRead) {
  TempDir dir;
  const std::string fifo = (dir.path() / "pipe.stl").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_TRUE(Contains(MeshError(fifo), fifo + ": is a FIFO, not a mesh file")) << MeshError(fifo);
  std::filesystem::create_directory(dir.path() / "folder.stl");
  EXPECT_TRUE(Contains(MeshError((dir.path() / "folder.stl").string()), "is a folder, not a mesh file"));
  const std::string sq = dir.Write("sq.stl", testing::SquareStl());
  MeshLoadOptions small;
  small.max_bytes = 100;
  EXPECT_TRUE(Contains(MeshError(sq, small), "is larger than the limit of 100 bytes")) << MeshError(sq, small);
  EXPECT_TRUE(Contains(MeshError(dir.Write("x.blend", "BLENDER")), "not a mesh format this loader reads (.stl, .dae"));
}

TEST(LoadMesh, CompanionFilesAreHeldToTheSameRules) {
  // An OBJ naming a material library that is a FIFO, then one outside the
  // allowed folders: neither is opened (a FIFO would block the loader); the
  // geometry still loads.
  TempDir dir;
  ASSERT_EQ(mkfifo((dir.path() / "pipe.mtl").c_str(), 0600), 0);
  const std::string obj = dir.Write("m/cube.obj", "mtllib ../pipe.mtl\n" + testing::CubeObj());
  auto mesh = LoadMesh(obj);
  EXPECT_EQ(mesh->num_triangles(), 12u);
  const std::string secret = dir.Write("secret/x.mtl", "newmtl a\nKd 1 0 0\n");
  const std::string obj2 = dir.Write("m/cube2.obj", "mtllib " + secret + "\n" + testing::CubeObj());
  MeshLoadOptions confined;
  confined.allowed_folders = {(dir.path() / "m").string()};
  EXPECT_EQ(LoadMesh(obj2, confined)->num_triangles(), 12u);
  EXPECT_TRUE(Contains(MeshError(obj2, MeshLoadOptions{.allowed_folders = {(dir.path() / "secret").string()}}),
                       "mesh outside the allowed folders"));
}

TEST(LoadMesh, AMeshAboveTheTriangleBudgetIsSimplifiedToIt) {
  TempDir dir;
  const std::string path = (dir.path() / "sphere.stl").string();
  testing::WriteSphereStl(path, 300, 0.1);  // 180,000 triangles
  MeshLoadOptions o;
  o.max_triangles = 5000;
  auto mesh = LoadMesh(path, o);
  EXPECT_EQ(mesh->source_triangles, 180000u);
  EXPECT_LE(mesh->num_triangles(), 5000u);
  EXPECT_GT(mesh->num_triangles(), 2500u);
  // The simplified sphere keeps its size: every vertex is one of the original (on the sphere).
  for (std::size_t v = 0; v < mesh->num_vertices(); ++v) EXPECT_NEAR(mesh->vertex(v).norm(), 0.1, 1e-6);
  EXPECT_NEAR(mesh->max_corner().x(), 0.1, 0.01);
  EXPECT_NEAR(mesh->min_corner().z(), -0.1, 0.01);
  ASSERT_EQ(mesh->normals.size(), mesh->positions.size());
  // Outward normals after simplification.
  EXPECT_GT(mesh->vertex(0).dot(Eigen::Vector3d(mesh->normals[0], mesh->normals[1], mesh->normals[2])), 0.0);
  // Without a budget, every triangle (and the shared vertices of a closed sphere).
  auto full = LoadMesh(path);
  EXPECT_EQ(full->num_triangles(), 180000u);
  EXPECT_EQ(full->source_triangles, 180000u);
}

}  // namespace
}  // namespace formation
