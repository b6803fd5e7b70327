#include "formation/robots/urdf.h"

#include <gtest/gtest.h>
#include <stdlib.h>  // setenv

#include <sys/stat.h>  // mkfifo

#include <chrono>
#include <filesystem>
#include <fstream>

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
  EXPECT_EQ(ResolveResource("file://" + sq, dir.path().string(), o), sq);
  EXPECT_EQ(ResolveResource(sq, dir.path().string(), o), sq);
  EXPECT_THROW(ResolveResource("file://" + sq, "/elsewhere", o), RobotError);  // outside the URDF's folders
}

TEST(ResolveResource, ShippedPackagesAreFoundLast) {
  ScopedEnv env("FORMATION_PACKAGE_PATH", nullptr);
  UrdfOptions o;
  const std::string p = ResolveResource("package://turtlebot3_description/meshes/sensors/lds.stl", "/tmp", o);
  EXPECT_TRUE(fs::equivalent(p, ShippedRobotsDir() + "/turtlebot3/meshes/sensors/lds.stl"));
  o.use_shipped_packages = false;
  EXPECT_THROW(ResolveResource("package://turtlebot3_description/meshes/sensors/lds.stl", "/tmp", o), RobotError);
}

std::string CollisionMeshUrdf(const std::string& uri) {
  return testing::Robot("m", "<link name=\"shell\">" + testing::Inertial(0.1) +
                                 "<collision><geometry><mesh filename=\"" + uri +
                                 "\"/></geometry></collision></link>"
                                 "<joint name=\"shell_joint\" type=\"fixed\"><parent link=\"base\"/>"
                                 "<child link=\"shell\"/></joint>");
}

TEST(LoadRobotModel, AMissingCollisionMeshNamesTheUriAndEveryPlaceTried) {
  TempDir dir;
  ScopedEnv env("FORMATION_PACKAGE_PATH", (dir.path() / "envroot").string().c_str());
  dir.Write("root/ghost/urdf/.keep", "");
  dir.Write("envroot/ghost/.keep", "");
  const std::string urdf = dir.Write("robot/urdf/m.urdf", CollisionMeshUrdf("package://ghost/meshes/shell.stl"));
  UrdfOptions o;
  o.package_path.roots = {(dir.path() / "root").string()};
  const std::string msg = ErrorOf([&] { LoadRobotModel(urdf, o); });
  EXPECT_TRUE(Contains(msg, urdf + ":")) << msg;       // the file and line
  EXPECT_TRUE(Contains(msg, "link 'shell'")) << msg;  // the link
  EXPECT_TRUE(Contains(msg, "'package://ghost/meshes/shell.stl' not found")) << msg;
  EXPECT_TRUE(Contains(msg, (dir.path() / "root/ghost/meshes/shell.stl").string())) << msg;
  EXPECT_TRUE(Contains(msg, (dir.path() / "envroot/ghost/meshes/shell.stl").string())) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;

  const std::string rel = dir.Write("r2/m.urdf", CollisionMeshUrdf("meshes/none.stl"));
  const std::string msg2 = ErrorOf([&] { LoadRobotModel(rel); });
  EXPECT_TRUE(Contains(msg2, (dir.path() / "r2/meshes/none.stl").string())) << msg2;
}

TEST(LoadRobotModel, AMissingVisualMeshIsAWarningNotAnError) {
  TempDir dir;
  const std::string urdf = dir.Write("m.urdf", MeshUrdf("meshes/none.stl"));
  for (bool load : {false, true}) {
    UrdfOptions o;
    o.load_visual_meshes = load;
    std::shared_ptr<const RobotModel> m;
    ASSERT_NO_THROW(m = LoadRobotModel(urdf, o)) << load;
    const Visual& v = m->link(m->FindLink("shell")).visuals.at(0);
    EXPECT_TRUE(v.geometry.mesh_path.empty());
    EXPECT_FALSE(v.geometry.mesh);
    ASSERT_EQ(m->warnings().size(), 1u);
    const std::string& w = m->warnings()[0];
    EXPECT_TRUE(Contains(w, urdf + ":4: link 'shell': visual: mesh 'meshes/none.stl' not found")) << w;
    EXPECT_TRUE(Contains(w, "drawn without it")) << w;
  }
}

TEST(LoadRobotModel, AnUnknownPackageSaysWhichAndHowToGiveIt) {
  TempDir dir;
  ScopedEnv env("FORMATION_PACKAGE_PATH", nullptr);
  ScopedEnv ros("ROS_PACKAGE_PATH", nullptr);
  ScopedEnv ament("AMENT_PREFIX_PATH", nullptr);
  const std::string urdf = dir.Write("r/m.urdf", CollisionMeshUrdf("package://ghost_description/meshes/shell.stl"));
  const std::string msg = ErrorOf([&] { LoadRobotModel(urdf); });
  EXPECT_TRUE(Contains(msg, urdf + ":4: link 'shell': collision: mesh 'package://ghost_description/")) << msg;
  EXPECT_TRUE(Contains(msg, "package 'ghost_description' not found")) << msg;
  EXPECT_TRUE(Contains(msg, "package_path: [ghost_description=DIR]")) << msg;
  EXPECT_TRUE(Contains(msg, "FORMATION_PACKAGE_PATH=ghost_description=DIR")) << msg;
  EXPECT_FALSE(Contains(msg, "malformed")) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  // A malformed URI says so.
  const std::string bad = dir.Write("r/b.urdf", CollisionMeshUrdf("package://nopath"));
  EXPECT_TRUE(Contains(ErrorOf([&] { LoadRobotModel(bad); }), "not a package URI of the form package://NAME/PATH"));
}

TEST(ResolveResource, FindsPackagesByTheirPackageXmlBelowARoot) {
  TempDir dir;
  ScopedEnv env("FORMATION_PACKAGE_PATH", nullptr);
  // A catkin/colcon workspace: the folder is not named after the package.
  dir.Write("ws/src/robot_repo/desc/package.xml", "<package format=\"3\">\n  <name> my_robot_description </name>\n</package>\n");
  const std::string mesh = dir.Write("ws/src/robot_repo/desc/meshes/sq.stl", testing::SquareStl());
  UrdfOptions o;
  o.package_path.roots = {(dir.path() / "ws").string()};
  EXPECT_EQ(ResolveResource("package://my_robot_description/meshes/sq.stl", "/nonexistent", o), mesh);
  // The URDF's own package by its package.xml, whatever its folder's name.
  EXPECT_EQ(ResolveResource("package://my_robot_description/meshes/sq.stl",
                            (dir.path() / "ws/src/robot_repo/desc/urdf").string(), UrdfOptions{}),
            mesh);
  // ROS's own variables: ROS_PACKAGE_PATH roots and AMENT_PREFIX_PATH/share/NAME.
  {
    ScopedEnv ros("ROS_PACKAGE_PATH", (dir.path() / "ws").string().c_str());
    EXPECT_EQ(ResolveResource("package://my_robot_description/meshes/sq.stl", "/nonexistent", UrdfOptions{}), mesh);
  }
  const std::string installed = dir.Write("install/share/other_description/meshes/sq.stl", testing::SquareStl());
  ScopedEnv ament("AMENT_PREFIX_PATH", (dir.path() / "install").string().c_str());
  EXPECT_EQ(ResolveResource("package://other_description/meshes/sq.stl", "/nonexistent", UrdfOptions{}), installed);
  UrdfOptions no_env;
  no_env.use_environment = false;
  EXPECT_THROW(ResolveResource("package://other_description/meshes/sq.stl", "/nonexistent", no_env), RobotError);
}

TEST(ResolveResource, PathsOutsideTheAllowedFoldersAreErrorsNamingThem) {
  TempDir dir;
  ScopedEnv env("FORMATION_PACKAGE_PATH", nullptr);
  dir.Write("pkg/package.xml", "<package><name>pkg</name></package>");
  dir.Write("pkg/meshes/sq.stl", testing::SquareStl());
  const std::string outside = dir.Write("elsewhere/secret.stl", testing::SquareStl());
  const std::string urdf_dir = (dir.path() / "pkg" / "urdf").string();
  UrdfOptions o;
  o.use_shipped_packages = false;
  for (const std::string& uri : {std::string("/etc/passwd"), std::string("file:///etc/shadow"),
                                std::string("../../../../../../../../etc/passwd"), "file://" + outside,
                                std::string("package://pkg/../../elsewhere/secret.stl")}) {
    const std::string msg = ErrorOf([&] { ResolveResource(uri, urdf_dir, o); });
    EXPECT_TRUE(Contains(msg, "outside the folders a URDF may read from")) << uri << ": " << msg;
    EXPECT_TRUE(Contains(msg, "allowed_folders")) << msg;
  }
  // The allowed folders are named: the URDF's folder and its package.
  const std::string msg = ErrorOf([&] { ResolveResource("/etc/passwd", urdf_dir, o); });
  EXPECT_TRUE(Contains(msg, "(" + (dir.path() / "pkg/urdf").string() + ", " + (dir.path() / "pkg").string() + ")"))
      << msg;
  // Inside the package: fine; an allowed folder opens the other one.
  EXPECT_EQ(ResolveResource("../meshes/sq.stl", urdf_dir, o), (dir.path() / "pkg/meshes/sq.stl").string());
  o.allowed_folders = {(dir.path() / "elsewhere").string()};
  EXPECT_EQ(ResolveResource("file://" + outside, urdf_dir, o), outside);
}

TEST(ResolveResource, ALinkOutOfTheAllowedFoldersIsFollowedAndRefused) {
  TempDir dir;
  const std::string secret = dir.Write("secret/data.stl", testing::SquareStl());
  std::filesystem::create_directories(dir.path() / "pkg/meshes");
  std::filesystem::create_symlink(secret, dir.path() / "pkg/meshes/link.stl");
  UrdfOptions o;
  o.use_shipped_packages = false;
  EXPECT_TRUE(Contains(ErrorOf([&] { ResolveResource("meshes/link.stl", (dir.path() / "pkg").string(), o); }),
                       "outside the folders"));
}

TEST(LoadRobotModel, VisualMeshesOutsideTheAllowedFoldersAreErrorsEvenUnloaded) {
  TempDir dir;
  UrdfOptions o;
  o.load_visual_meshes = false;  // a physics run: visuals are not read, but must still be confined
  for (const char* uri : {"/etc/passwd", "file:///etc/shadow", "../../../../../../../../../etc/passwd"}) {
    const std::string urdf = dir.Write("robot/m.urdf", MeshUrdf(uri));
    const std::string msg = ErrorOf([&] { LoadRobotModel(urdf, o); });
    EXPECT_TRUE(Contains(msg, urdf + ":4: link 'shell': visual: mesh '")) << msg;
    EXPECT_TRUE(Contains(msg, "outside the folders a URDF may read from (" + (dir.path() / "robot").string()))
        << msg;
  }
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
  EXPECT_TRUE(Contains(msg, "j.urdf:4: joint 'j': not a valid URDF: urdfdom: ")) << msg;
  EXPECT_TRUE(Contains(msg, "[ghost]")) << msg;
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

// A link of the diff-drive robot's family whose text is `inner`, fixed to the base.
std::string WithLink(const std::string& name, const std::string& inner) {
  return testing::Robot("t", "\n<link name=\"" + name + "\">\n" + inner + "\n</link>\n<joint name=\"" + name +
                                 "_joint\" type=\"fixed\"><parent link=\"base\"/><child link=\"" + name +
                                 "\"/></joint>");
}

TEST(LoadRobotModel, DeepNestingIsAClearErrorBeforeAnyXmlParser) {
  // 37,000 nested elements overflowed tinyxml's recursion (SIGSEGV).
  TempDir dir;
  std::string text = "<robot name=\"deep\">\n<link name=\"a\">\n";
  for (int i = 0; i < 37000; ++i) text += "<x>";
  for (int i = 0; i < 37000; ++i) text += "</x>";
  text += "\n</link>\n</robot>\n";
  const std::string file = dir.Write("deep.urdf", text);
  const auto start = std::chrono::steady_clock::now();
  const std::string msg = ErrorOf([&] { LoadRobotModel(file); });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  EXPECT_TRUE(Contains(msg, file + ":3: elements nested more than 64 deep")) << msg;
  // At the limit it parses (a URDF with an extension block nested that deep is still one).
  std::string ok = "<robot name=\"ok\">\n<link name=\"a\"/>\n<gazebo>";
  for (int i = 0; i < kMaxXmlDepth - 2; ++i) ok += "<x>";
  for (int i = 0; i < kMaxXmlDepth - 2; ++i) ok += "</x>";
  ok += "</gazebo>\n</robot>\n";
  EXPECT_NO_THROW(ParseRobotModel(ok, "/tmp"));
}

TEST(LoadRobotModel, OnlyRegularFilesBelowTheSizeLimitAreRead) {
  TempDir dir;
  // Larger than the limit: refused from its size, not read (a sparse file).
  const std::string big = (dir.path() / "big.urdf").string();
  std::filesystem::resize_file(dir.Write("big.urdf", "<robot name=\"x\">"), kMaxUrdfBytes + 1);
  std::string msg = ErrorOf([&] { LoadRobotModel(big); });
  EXPECT_TRUE(Contains(msg, big + ": URDF file of 16 MiB is larger than the limit of 16 MiB")) << msg;
  // A FIFO (would block a reader), a device (endless), a folder: one line each, at once.
  const std::string fifo = (dir.path() / "pipe.urdf").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  msg = ErrorOf([&] { LoadRobotModel(fifo); });
  EXPECT_TRUE(Contains(msg, fifo + ": is a FIFO, not a URDF file")) << msg;
  msg = ErrorOf([&] { LoadRobotModel("/dev/zero"); });
  EXPECT_TRUE(Contains(msg, "/dev/zero: is a character device, not a URDF file")) << msg;
  msg = ErrorOf([&] { LoadRobotModel(dir.path().string()); });
  EXPECT_TRUE(Contains(msg, "is a folder, not a URDF file")) << msg;
  // Text that large is refused too.
  EXPECT_TRUE(Contains(ErrorOf([&] { ParseRobotModel(std::string(kMaxUrdfBytes + 1, ' '), "/tmp"); }),
                       "larger than the limit"));
}

TEST(LoadRobotModel, XmlErrorsPointAtTheLineThatBreaksTheFile) {
  TempDir dir;
  // An element left open: the error names where it was opened.
  const std::string open = dir.Write("open.urdf", "<robot name=\"x\">\n<link name=\"a\">\n\n</robot>\n");
  std::string msg = ErrorOf([&] { LoadRobotModel(open); });
  EXPECT_TRUE(Contains(msg, open + ":4: XML error: </robot> where <link> opened at line 2 is still open")) << msg;
  const std::string end = dir.Write("end.urdf", "<robot name=\"x\">\n<link name=\"a\"/>\n<link name=\"b\">\n");
  msg = ErrorOf([&] { LoadRobotModel(end); });
  EXPECT_TRUE(Contains(msg, end + ":3: XML error: <link> is never closed")) << msg;
  const std::string quote = dir.Write("quote.urdf", "<robot name=\"x\">\n<link name=\"a\"/>\n<link name=\"b/>\n</robot>\n");
  msg = ErrorOf([&] { LoadRobotModel(quote); });
  EXPECT_TRUE(Contains(msg, quote + ":3: XML error")) << msg;
  const std::string comment = dir.Write("comment.urdf", "<robot name=\"x\">\n<link name=\"a\"/>\n<!-- open\n</robot>\n");
  msg = ErrorOf([&] { LoadRobotModel(comment); });
  EXPECT_TRUE(Contains(msg, comment + ":3: XML error: the comment opened here is never closed")) << msg;
  // Comments, CDATA and declarations hold no elements.
  EXPECT_NO_THROW(ParseRobotModel("<?xml version=\"1.0\"?>\n<!DOCTYPE robot>\n<robot name=\"x\"><!-- <link> -->"
                                  "<link name=\"a\"><![CDATA[ </robot> ]]></link></robot>",
                                  "/tmp"));
}

TEST(LoadRobotModel, XacroIsRecognisedAndTheMessageSaysToExpandIt) {
  TempDir dir;
  const std::string xacro = dir.Write("robot.urdf.xacro", "<robot name=\"x\"/>");
  std::string msg = ErrorOf([&] { LoadRobotModel(xacro); });
  EXPECT_TRUE(Contains(msg, xacro + ": this is a xacro file: expand it first with `xacro " + xacro)) << msg;
  const std::string macro = dir.Write("m.urdf",
                                      "<robot name=\"x\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">\n"
                                      "<xacro:property name=\"r\" value=\"0.1\"/>\n<link name=\"a\"/>\n</robot>\n");
  msg = ErrorOf([&] { LoadRobotModel(macro); });
  EXPECT_TRUE(Contains(msg, macro + ":2: <xacro:property> is a xacro element: this is a xacro file")) << msg;
  const std::string expr = dir.Write("e.urdf",
                                     "<robot name=\"x\">\n<link name=\"a\">\n<visual><origin rpy=\"0 0\n ${pi/2}\"/>"
                                     "<geometry><box size=\"1 1 1\"/></geometry></visual></link>\n</robot>\n");
  msg = ErrorOf([&] { LoadRobotModel(expr); });
  EXPECT_TRUE(Contains(msg, expr + ":4: a xacro expression ('${...')")) << msg;
  EXPECT_TRUE(Contains(msg, "expand it first with `xacro")) << msg;
}

TEST(LoadRobotModel, UrdfdomsOwnMessagesAreKeptWithTheLink) {
  // urdfdom drops a collision it cannot parse and carries on: the wheel then
  // had no geometry and the drive detection blamed the wheel's position.
  const std::string text = WithLink("wheel", "<collision><geometry><cylinder radius=\"0.1\"/></geometry></collision>");
  const std::string msg = ErrorOf([&] { ParseRobotModel(text, "/tmp", {}, "w.urdf"); });
  EXPECT_TRUE(Contains(msg, "w.urdf:5: link 'wheel': not a valid URDF: urdfdom: Cylinder shape must have both length "
                            "and radius attributes"))
      << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos);
}

TEST(LoadRobotModel, NumbersUrdfdomCannotReadAreErrorsNotDroppedElements) {
  // mass "nan" made urdfdom drop the <inertial>: the link loaded massless.
  for (const char* mass : {"nan", "inf", "1e999"}) {
    const std::string text = WithLink("heavy", std::string("<inertial><mass value=\"") + mass +
                                                   "\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" "
                                                   "ixz=\"0\" iyz=\"0\"/></inertial>");
    const std::string msg = ErrorOf([&] { ParseRobotModel(text, "/tmp", {}, "n.urdf"); });
    EXPECT_TRUE(Contains(msg, "n.urdf:5: link 'heavy': not a valid URDF: urdfdom: Inertial: mass [" +
                                  std::string(mass) + "] is not a float"))
        << msg;
  }
  const std::string ixx = WithLink("i", "<inertial><mass value=\"1\"/><inertia ixx=\"nan\" iyy=\"1\" izz=\"1\" "
                                        "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>");
  EXPECT_TRUE(Contains(ErrorOf([&] { ParseRobotModel(ixx, "/tmp"); }), "ixx is not a valid double"));
  const std::string scale = WithLink("s", "<visual><geometry><mesh filename=\"x.stl\" scale=\"nan 1 1\"/></geometry></visual>");
  EXPECT_TRUE(Contains(ErrorOf([&] { ParseRobotModel(scale, "/tmp"); }), "link 's': not a valid URDF: urdfdom: Mesh scale"));
  const std::string origin = testing::Robot(
      "o", "<link name=\"c\"/>\n<joint name=\"j\" type=\"fixed\"><origin xyz=\"NaN 0 0\"/><parent link=\"base\"/>"
           "<child link=\"c\"/></joint>");
  EXPECT_TRUE(Contains(ErrorOf([&] { ParseRobotModel(origin, "/tmp", {}, "o.urdf"); }),
                       "o.urdf:5: joint 'j': not a valid URDF: urdfdom: Unable to parse component [NaN]"));
}

TEST(LoadRobotModel, HugeOrZeroNumbersAreErrorsNamingTheLink) {
  std::string msg = ErrorOf([&] {
    ParseRobotModel(WithLink("heavy", "<inertial><mass value=\"1e308\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" "
                                      "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"),
                    "/tmp", {}, "h.urdf");
  });
  EXPECT_TRUE(Contains(msg, "h.urdf:5: link 'heavy': mass 1e+308: expected a finite value > 0 kg and at most 100000 kg"))
      << msg;
  msg = ErrorOf([&] {
    ParseRobotModel(WithLink("big", "<inertial><mass value=\"1\"/><inertia ixx=\"1e300\" iyy=\"1e300\" "
                                    "izz=\"1e300\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"),
                    "/tmp");
  });
  EXPECT_TRUE(Contains(msg, "link 'big': inertia entry 1e+300 kg m^2 is beyond")) << msg;
  // A zero mesh scale: the mesh is not even loaded (a physics run), still an error.
  UrdfOptions o;
  o.load_visual_meshes = false;
  msg = ErrorOf([&] {
    ParseRobotModel(WithLink("s", "<visual><geometry><mesh filename=\"x.stl\" scale=\"0 0 0\"/></geometry></visual>"),
                    "/tmp", o, "s.urdf");
  });
  EXPECT_TRUE(Contains(msg, "s.urdf:6: link 's': visual: mesh 'x.stl' scale 0")) << msg;
  msg = ErrorOf([&] {
    ParseRobotModel(testing::Robot("far", "<link name=\"c\"/>\n<joint name=\"j\" type=\"fixed\"><origin "
                                          "xyz=\"1e300 0 0\"/><parent link=\"base\"/><child link=\"c\"/></joint>"),
                    "/tmp", {}, "f.urdf");
  });
  EXPECT_TRUE(Contains(msg, "f.urdf:5: joint 'j': the joint's origin xyz 1e+300 0 0 m is beyond 1000 m")) << msg;
}

TEST(LoadRobotModel, InertiasMustObeyTheTriangleInequality) {
  auto inertia = [](const char* izz) {
    return WithLink("odd", std::string("<inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"") + izz +
                               "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>");
  };
  const std::string msg = ErrorOf([&] { ParseRobotModel(inertia("3"), "/tmp", {}, "t.urdf"); });
  EXPECT_TRUE(Contains(msg, "t.urdf:5: link 'odd': inertia is impossible for a rigid body: principal moments 1, 1, 3 "
                            "kg m^2 break the triangle inequality (1 + 1 < 3)"))
      << msg;
  // Marginal (2.5 % short, rounding in a published description): a warning.
  auto triangle_warnings = [](const RobotModel& m) {
    std::vector<std::string> out;
    for (const std::string& w : m.warnings())
      if (Contains(w, "triangle")) out.push_back(w);
    return out;
  };
  auto marginal = ParseRobotModel(inertia("2.05"), "/tmp", {}, "t.urdf");
  ASSERT_EQ(triangle_warnings(*marginal).size(), 1u);
  EXPECT_TRUE(Contains(triangle_warnings(*marginal)[0], "t.urdf:5: link 'odd': principal moments 1, 1, 2.05 kg m^2 "
                                                        "break the triangle inequality by 2.43902 %"))
      << triangle_warnings(*marginal)[0];
  EXPECT_TRUE(triangle_warnings(*ParseRobotModel(inertia("2"), "/tmp")).empty());  // a thin disc: on the bound
}

TEST(LoadRobotModel, CyclicJointsAreAnErrorBeforeUrdfdomSeesThem) {
  // A cycle beside the tree: urdfdom accepted it (and leaked the cycle's links).
  const std::string cycle = testing::Robot("c", "<link name=\"a\"/><link name=\"b\"/>\n"
                                                "<joint name=\"ab\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>\n"
                                                "<joint name=\"ba\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>");
  std::string msg = ErrorOf([&] { ParseRobotModel(cycle, "/tmp", {}, "c.urdf"); });
  EXPECT_TRUE(Contains(msg, "the joints form a cycle (")) << msg;
  EXPECT_TRUE(Contains(msg, "c.urdf:")) << msg;
  // A link with two parents.
  const std::string two = testing::Robot("t", "<link name=\"a\"/>\n"
                                              "<joint name=\"j1\" type=\"fixed\"><parent link=\"base\"/><child link=\"a\"/></joint>\n"
                                              "<joint name=\"j2\" type=\"fixed\"><parent link=\"base\"/><child link=\"a\"/></joint>");
  msg = ErrorOf([&] { ParseRobotModel(two, "/tmp", {}, "t.urdf"); });
  EXPECT_TRUE(Contains(msg, "t.urdf:6: joint 'j2': link 'a' is already the child of joint 'j1' (line 5)")) << msg;
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

// The URDFs the fuzzer found (fuzz/crashes/): each loads or is one clean
// RobotError naming the file. Under the sanitizers (CI) a heap read past the
// text or a leak inside urdfdom (cyclic joints) would fail this test.
TEST(LoadRobotModel, TheFuzzersFindingsAreCleanErrorsWithoutLeaks) {
  int seen = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(FORMATION_SOURCE_DIR) + "/fuzz/crashes")) {
    if (entry.path().extension() != ".urdf") continue;
    ++seen;
    UrdfOptions o;
    o.load_visual_meshes = o.load_collision_meshes = false;
    try {
      LoadRobotModel(entry.path().string(), o);
    } catch (const RobotError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(entry.path().filename().string()), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
  EXPECT_GE(seen, 2);
}

}  // namespace
}  // namespace formation
