#include "formation/robots/urdf.h"

#include <gtest/gtest.h>
#include <stdlib.h>  // setenv

#include <filesystem>

#include "formation/robots/shipped.h"
#include "test_urdfs.h"

namespace formation {
namespace {

using testing::TempDir;
namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const RobotError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Sets (or clears, with nullptr) an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_.empty()) {
      unsetenv(name_);
    } else {
      setenv(name_, old_.c_str(), 1);
    }
  }

 private:
  const char* name_;
  std::string old_;
};

TEST(LoadRobotModel, ReadsTheTurtleBot3BurgerWithItsMeshesAndColours) {
  auto m = LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kBurger));
  EXPECT_EQ(m->name(), "turtlebot3_burger");
  EXPECT_EQ(m->links().size(), 7u);
  EXPECT_EQ(m->joints().size(), 6u);
  EXPECT_EQ(m->link(m->root_link()).name, "base_footprint");
  // Masses as the URDF states them: base 0.8257, wheels 2 x 0.0285, caster 0.005, lidar 0.114.
  EXPECT_NEAR(m->total_mass(), 0.82573504 + 2 * 0.02849894 + 0.005 + 0.114, 1e-9);

  const Link& wheel = m->link(m->FindLink("wheel_left_link"));
  EXPECT_GT(wheel.line, 0);
  ASSERT_EQ(wheel.visuals.size(), 1u);
  const Visual& v = wheel.visuals[0];
  EXPECT_EQ(v.geometry.type, GeometryType::kMesh);
  EXPECT_EQ(v.geometry.mesh_uri, "package://turtlebot3_description/meshes/wheels/left_tire.stl");
  EXPECT_TRUE(fs::equivalent(v.geometry.mesh_path, ShippedRobotsDir() + "/turtlebot3/meshes/wheels/left_tire.stl"));
  ASSERT_TRUE(v.geometry.mesh);
  // The tire STL is in millimetres; scale 0.001 makes it the 33 mm wheel of the collision cylinder.
  const Eigen::Vector3d extent = v.geometry.mesh->max_corner() - v.geometry.mesh->min_corner();
  EXPECT_NEAR(extent.x(), 0.066, 1e-3);
  EXPECT_NEAR(extent.z(), 0.066, 1e-3);
  EXPECT_EQ(v.material, "dark");
  EXPECT_TRUE(v.has_color);
  EXPECT_FLOAT_EQ(v.color.r, 0.3f);
  EXPECT_FLOAT_EQ(v.color.a, 1.0f);

  ASSERT_EQ(wheel.collisions.size(), 1u);
  EXPECT_EQ(wheel.collisions[0].geometry.type, GeometryType::kCylinder);
  EXPECT_DOUBLE_EQ(wheel.collisions[0].geometry.radius, 0.033);
  EXPECT_DOUBLE_EQ(wheel.collisions[0].geometry.length, 0.018);

  const Joint& j = m->joint(m->FindJoint("wheel_left_joint"));
  EXPECT_EQ(j.type, JointType::kContinuous);
  EXPECT_EQ(m->link(j.parent_link).name, "base_link");
  EXPECT_DOUBLE_EQ(j.origin.position.y(), 0.08);
  EXPECT_EQ(j.effort, 0.0);  // the TurtleBot3 URDF gives no <limit>
  // Rest pose of the wheel in the root frame: base_joint lifts base_link by 10 mm.
  EXPECT_NEAR(m->rest_poses()[m->FindLink("wheel_left_link")].position.z(), 0.033, 1e-12);
}

TEST(LoadRobotModel, ReadsTheWafflePi) {
  auto m = LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kWafflePi));
  EXPECT_EQ(m->name(), "turtlebot3_waffle_pi");
  EXPECT_EQ(m->links().size(), 11u);
  EXPECT_GE(m->FindLink("caster_back_left_link"), 0);
}

TEST(LoadRobotModel, CanSkipLoadingMeshesButStillResolvesThem) {
  UrdfOptions o;
  o.load_visual_meshes = false;
  auto m = LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kBurger), o);
  const Visual& v = m->link(m->FindLink("base_link")).visuals.at(0);
  EXPECT_FALSE(v.geometry.mesh);
  EXPECT_TRUE(fs::exists(v.geometry.mesh_path));
}

TEST(ParseRobotModel, ReadsInlineTextWithInertialsAndLimits) {
  auto m = ParseRobotModel(testing::DiffDriveUrdf(), "/nonexistent");
  EXPECT_EQ(m->source(), "<string>");
  const Joint& right = m->joint(m->FindJoint("right_joint"));
  EXPECT_DOUBLE_EQ(right.effort, 2.0);
  EXPECT_DOUBLE_EQ(right.velocity, 20.0);
  EXPECT_TRUE(right.axis.isApprox(Eigen::Vector3d(0, -1, 0)));
  ASSERT_TRUE(m->link(m->FindLink("base")).inertial);
  EXPECT_DOUBLE_EQ(m->link(m->FindLink("base")).inertial->inertia(0, 0), 0.01);
}

std::string MeshUrdf(const std::string& uri) {
  return testing::Robot("m", "<link name=\"shell\">" + testing::Inertial(0.1) +
                                 "<visual><geometry><mesh filename=\"" + uri +
                                 "\" scale=\"2 2 2\"/></geometry></visual></link>"
                                 "<joint name=\"shell_joint\" type=\"fixed\"><parent link=\"base\"/>"
                                 "<child link=\"shell\"/></joint>");
}

TEST(ResolveResource, SearchesCallerPackagesRootsEnvironmentAncestorsInThatOrder) {
  TempDir dir;
  ScopedEnv env("FORMATION_PACKAGE_PATH", nullptr);
  const std::string uri = "package://pkg/meshes/sq.stl";
  // The URDF lives in DIR/pkg/urdf: the ancestor rule finds DIR/pkg.
  const std::string urdf_dir = (dir.path() / "pkg" / "urdf").string();
  dir.Write("pkg/meshes/sq.stl", testing::SquareStl());
  UrdfOptions o;
  EXPECT_EQ(ResolveResource(uri, urdf_dir, o), (dir.path() / "pkg/meshes/sq.stl").string());

  // The environment comes before the ancestors; both entry kinds work.
  dir.Write("env_root/pkg/meshes/sq.stl", testing::SquareStl());
  dir.Write("env_named/meshes/sq.stl", testing::SquareStl());
  {
    const std::string value = (dir.path() / "missing").string() + ":" + (dir.path() / "env_root").string();
    ScopedEnv set("FORMATION_PACKAGE_PATH", value.c_str());
    EXPECT_EQ(ResolveResource(uri, urdf_dir, o), (dir.path() / "env_root/pkg/meshes/sq.stl").string());
    UrdfOptions no_env;
    no_env.use_environment = false;
    EXPECT_EQ(ResolveResource(uri, urdf_dir, no_env), (dir.path() / "pkg/meshes/sq.stl").string());
  }
  {
    const std::string value = "pkg=" + (dir.path() / "env_named").string();
    ScopedEnv set("FORMATION_PACKAGE_PATH", value.c_str());
    EXPECT_EQ(ResolveResource(uri, urdf_dir, o), (dir.path() / "env_named/meshes/sq.stl").string());
    // The caller's roots come before the environment, its NAME=DIR pairs before the roots.
    dir.Write("caller_root/pkg/meshes/sq.stl", testing::SquareStl());
    dir.Write("caller_pkg/meshes/sq.stl", testing::SquareStl());
    UrdfOptions c;
    c.package_path.roots = {(dir.path() / "caller_root").string()};
    EXPECT_EQ(ResolveResource(uri, urdf_dir, c), (dir.path() / "caller_root/pkg/meshes/sq.stl").string());
    c.package_path.packages = {{"pkg", (dir.path() / "caller_pkg").string()}};
    EXPECT_EQ(ResolveResource(uri, urdf_dir, c), (dir.path() / "caller_pkg/meshes/sq.stl").string());
  }
}

TEST(ResolveResource, RelativeAndFileUrisResolveAgainstTheUrdfFolder) {
  TempDir dir;
  const std::string sq = dir.Write("meshes/sq.stl", testing::SquareStl());
  UrdfOptions o;
  EXPECT_EQ(ResolveResource("meshes/sq.stl", dir.path().string(), o), sq);
  EXPECT_EQ(ResolveResource("../meshes/sq.stl", (dir.path() / "urdf").string(), o), sq);
  EXPECT_EQ(ResolveResource("file://" + sq, "/elsewhere", o), sq);
  EXPECT_EQ(ResolveResource(sq, "/elsewhere", o), sq);
}

TEST(ResolveResource, ShippedPackagesAreFoundLast) {
  ScopedEnv env("FORMATION_PACKAGE_PATH", nullptr);
  UrdfOptions o;
  const std::string p = ResolveResource("package://turtlebot3_description/meshes/sensors/lds.stl", "/tmp", o);
  EXPECT_TRUE(fs::equivalent(p, ShippedRobotsDir() + "/turtlebot3/meshes/sensors/lds.stl"));
  o.use_shipped_packages = false;
  EXPECT_THROW(ResolveResource("package://turtlebot3_description/meshes/sensors/lds.stl", "/tmp", o), RobotError);
}

TEST(LoadRobotModel, AMissingMeshNamesTheUriAndEveryPlaceTried) {
  TempDir dir;
  ScopedEnv env("FORMATION_PACKAGE_PATH", (dir.path() / "envroot").string().c_str());
  const std::string urdf = dir.Write("robot/urdf/m.urdf", MeshUrdf("package://ghost/meshes/shell.stl"));
  UrdfOptions o;
  o.package_path.roots = {(dir.path() / "root").string()};
  const std::string msg = ErrorOf([&] { LoadRobotModel(urdf, o); });
  EXPECT_TRUE(Contains(msg, urdf + ":")) << msg;       // the file and line
  EXPECT_TRUE(Contains(msg, "link 'shell'")) << msg;  // the link
  EXPECT_TRUE(Contains(msg, "'package://ghost/meshes/shell.stl' not found")) << msg;
  EXPECT_TRUE(Contains(msg, (dir.path() / "root/ghost/meshes/shell.stl").string())) << msg;
  EXPECT_TRUE(Contains(msg, (dir.path() / "envroot/ghost/meshes/shell.stl").string())) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;

  const std::string rel = dir.Write("r2/m.urdf", MeshUrdf("meshes/none.stl"));
  const std::string msg2 = ErrorOf([&] { LoadRobotModel(rel); });
  EXPECT_TRUE(Contains(msg2, (dir.path() / "r2/meshes/none.stl").string())) << msg2;
}

TEST(LoadRobotModel, AppliesTheUrdfMeshScale) {
  TempDir dir;
  dir.Write("meshes/sq.stl", testing::SquareStl(0.5));
  auto m = LoadRobotModel(dir.Write("m.urdf", MeshUrdf("meshes/sq.stl")));
  const Visual& v = m->link(m->FindLink("shell")).visuals.at(0);
  EXPECT_NEAR(v.geometry.mesh->max_corner().x(), 1.0, 1e-6);  // 0.5 m square, scale 2
  EXPECT_TRUE(v.geometry.mesh_scale.isApprox(Eigen::Vector3d(2, 2, 2)));
}

TEST(LoadRobotModel, BadInputIsAOneLineRobotErrorNamingFileAndPlace) {
  TempDir dir;
  // Not XML.
  const std::string broken = dir.Write("broken.urdf", "<robot name=\"x\">\n<link name=\"a\">\n</robot>\n");
  std::string msg = ErrorOf([&] { LoadRobotModel(broken); });
  EXPECT_TRUE(Contains(msg, broken + ":")) << msg;
  EXPECT_TRUE(Contains(msg, "XML error")) << msg;
  // XML, but not a URDF.
  msg = ErrorOf([&] { LoadRobotModel(dir.Write("html.urdf", "<html><body/></html>")); });
  EXPECT_TRUE(Contains(msg, "expected <robot>")) << msg;
  // A URDF urdfdom rejects (a joint to a link that does not exist).
  msg = ErrorOf([&] {
    LoadRobotModel(dir.Write("j.urdf", testing::Robot("j", "<joint name=\"j\" type=\"fixed\"><parent link=\"base\"/>"
                                                           "<child link=\"ghost\"/></joint>")));
  });
  EXPECT_TRUE(Contains(msg, "j.urdf: not a valid URDF")) << msg;
  // Zero and negative masses name the link and its line.
  for (const char* mass : {"0", "-1.5"}) {
    const std::string text = testing::Robot("z", "<link name=\"heavy\">\n<inertial><mass value=\"" + std::string(mass) +
                                                     "\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" "
                                                     "iyz=\"0\"/></inertial></link>"
                                                     "<joint name=\"h\" type=\"fixed\"><parent link=\"base\"/>"
                                                     "<child link=\"heavy\"/></joint>");
    const std::string file = dir.Write("mass.urdf", text);
    msg = ErrorOf([&] { LoadRobotModel(file); });
    EXPECT_TRUE(Contains(msg, file + ":4: link 'heavy': mass " + mass)) << msg;
    EXPECT_TRUE(Contains(msg, "> 0")) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);
  }
  // An impossible inertia.
  msg = ErrorOf([&] {
    ParseRobotModel(testing::Robot("i", "<link name=\"neg\"><inertial><mass value=\"1\"/><inertia ixx=\"-1\" "
                                        "iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>"
                                        "<joint name=\"n\" type=\"fixed\"><parent link=\"base\"/><child link=\"neg\"/>"
                                        "</joint>"),
                    "/tmp");
  });
  EXPECT_TRUE(Contains(msg, "link 'neg': inertia is not positive semi-definite")) << msg;
  // No file at all.
  msg = ErrorOf([&] { LoadRobotModel((dir.path() / "absent.urdf").string()); });
  EXPECT_TRUE(Contains(msg, "absent.urdf: cannot open")) << msg;
}

}  // namespace
}  // namespace formation
