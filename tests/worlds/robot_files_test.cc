// How a world file names its robots' descriptions: the URDF path, the
// shipped robots, the drive overrides under the world's keys, the package
// path and allowed folders relative to the world file.
#include "formation/worlds/robot_files.h"

#include <gtest/gtest.h>
#include <sys/stat.h>  // mkfifo

#include "../robots/test_urdfs.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

using testing::TempDir;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::string World(const std::string& robot_keys, const std::string& top = "") {
  return "engine: bullet\nduration: 1\n" + top + "robots:\n  - name: a\n    pose: [0, 0, 0]\n" + robot_keys;
}

TEST(WorldUrdfPath, IsRelativeToTheWorldFileAndNamesTheKeyWhenMissing) {
  TempDir dir;
  const std::string urdf = dir.Write("robots/r.urdf", testing::DiffDriveUrdf());
  const std::string path = dir.Write("w.yaml", World("    urdf: robots/r.urdf\n"));
  EXPECT_EQ(WorldUrdfPath(LoadWorldFile(path), 0), urdf);
  const std::string missing = dir.Write("m.yaml", World("    urdf: robots/none.urdf\n"));
  EXPECT_EQ(ErrorOf([&] { WorldUrdfPath(LoadWorldFile(missing), 0); }),
            missing + ":4: robots[0].urdf: no file " + (dir.path() / "robots/none.urdf").string() +
                " (a relative path is taken from the world file's folder)");
  ASSERT_EQ(mkfifo((dir.path() / "pipe.urdf").c_str(), 0600), 0);
  const std::string fifo = dir.Write("f.yaml", World("    urdf: pipe.urdf\n"));
  EXPECT_TRUE(Contains(ErrorOf([&] { WorldUrdfPath(LoadWorldFile(fifo), 0); }),
                       "f.yaml:4: robots[0].urdf: " + (dir.path() / "pipe.urdf").string() + " is a FIFO, not a URDF file"));
}

TEST(WorldUrdfPath, ATypoInAShippedRobotsNameListsTheShippedRobots) {
  TempDir dir;
  const std::string path = dir.Write("w.yaml", World("    urdf: turtlebot3_burgr\n"));
  const std::string msg = ErrorOf([&] { WorldUrdfPath(LoadWorldFile(path), 0); });
  EXPECT_TRUE(Contains(msg, path + ":4: robots[0].urdf: no shipped robot 'turtlebot3_burgr' (did you mean "
                                   "'turtlebot3_burger'?)"))
      << msg;
  EXPECT_TRUE(Contains(msg, "give one of the shipped robots (turtlebot3_burger, turtlebot3_waffle_pi) or a URDF path"))
      << msg;
  const std::string far = dir.Write("x.yaml", World("    urdf: husky\n"));
  EXPECT_FALSE(Contains(ErrorOf([&] { WorldUrdfPath(LoadWorldFile(far), 0); }), "did you mean")) ;
}

TEST(WorldDriveOverrides, CarryEveryDriveKeyAndNameThemForMessages) {
  const WorldSpec w = ParseWorld(World("    urdf: r.urdf\n"
                                       "    drive:\n"
                                       "      left_wheels: [fl, rl]\n"
                                       "      right_wheels: [fr, rr]\n"
                                       "      casters: [ball]\n"
                                       "      wheel_radius: 0.05\n"
                                       "      track: 0.3\n"
                                       "      wheel_effort: 2\n"
                                       "      wheel_speed_limit: 20\n"),
                                 "w.yaml");
  DriveOverrides base;
  base.wheel_effort = 1.4;  // a shipped robot's, replaced
  const DriveOverrides o = WorldDriveOverrides(w, 0, base);
  EXPECT_EQ(o.left_wheels, (std::vector<std::string>{"fl", "rl"}));
  EXPECT_EQ(o.right_wheels, (std::vector<std::string>{"fr", "rr"}));
  EXPECT_EQ(*o.casters, std::vector<std::string>{"ball"});
  EXPECT_EQ(*o.wheel_radius, 0.05);
  EXPECT_EQ(*o.track, 0.3);
  EXPECT_EQ(*o.wheel_effort, 2.0);
  EXPECT_EQ(*o.wheel_speed_limit, 20.0);
  EXPECT_EQ(o.key_prefix, "robots[0].drive.");
  EXPECT_EQ(o.key_location, "w.yaml:8");  // in the drive map
  // Without a drive map: the base's figures, and the robot's line to add one at.
  const DriveOverrides plain = WorldDriveOverrides(ParseWorld(World("    urdf: r.urdf\n"), "w.yaml"), 0, base);
  EXPECT_EQ(*plain.wheel_effort, 1.4);
  EXPECT_EQ(plain.key_location, "w.yaml:4");
}

TEST(WorldDriveOverrides, BadValuesAreBlamedOnTheWorldFile) {
  auto error = [](const std::string& drive) {
    return ErrorOf([&] { ParseWorld(World("    urdf: r.urdf\n    drive: " + drive + "\n"), "w.yaml"); });
  };
  EXPECT_TRUE(Contains(error("{wheel_radius: -1}"), "w.yaml:7: robots[0].drive.wheel_radius: expected a value in "
                                                    "[1e-04, 100], got -1"))
      << error("{wheel_radius: -1}");
  EXPECT_TRUE(Contains(error("{wheel_effort: 0}"), "robots[0].drive.wheel_effort: expected a value in"));
  EXPECT_TRUE(Contains(error("{left_wheels: [a]}"), "robots[0].drive.right_wheels: name the wheel joints of both sides"));
  EXPECT_TRUE(Contains(error("{left_wheels: [], right_wheels: [b]}"), "robots[0].drive.left_wheels: expected at least "
                                                                      "one joint name"));
  EXPECT_TRUE(Contains(error("{wheels: [a]}"), "robots[0].drive.wheels"));  // unknown key
}

TEST(WorldUrdfOptions, PackagePathAndAllowedFoldersAreRelativeToTheWorldFile) {
  const WorldSpec w = ParseWorld(World("    urdf: r.urdf\n", "package_path: [ws, my_pkg=pkgs/mine, /abs]\n"
                                                            "allowed_folders: [shared, /data/meshes]\n"),
                                 "/worlds/here/w.yaml", LoadOptions{.allow_folders = {"/abs", "/data"}});
  const UrdfOptions o = WorldUrdfOptions(w);
  EXPECT_EQ(o.package_path.roots, (std::vector<std::string>{"/worlds/here/ws", "/abs"}));
  ASSERT_EQ(o.package_path.packages.size(), 1u);
  EXPECT_EQ(o.package_path.packages[0].first, "my_pkg");
  EXPECT_EQ(o.package_path.packages[0].second, "/worlds/here/pkgs/mine");
  // Then the folders the user allowed, which bound every read with the world's own.
  EXPECT_EQ(o.allowed_folders, (std::vector<std::string>{"/worlds/here/shared", "/data/meshes", "/abs", "/data"}));
  EXPECT_EQ(o.confine_to, (std::vector<std::string>{"/worlds/here", "/abs", "/data"}));
  EXPECT_FALSE(o.load_visual_meshes);  // physics reads collision geometry only
  // Kinematic worlds have no robots to load: the keys are errors there.
  EXPECT_TRUE(Contains(ErrorOf([] { ParseWorld("duration: 1\nallowed_folders: [x]\nrobots: [{name: a, pose: [0, 0, 0]}]\n", "k.yaml"); }),
                       "k.yaml:2: allowed_folders: only with engine: bullet"));
}

}  // namespace
}  // namespace formation
