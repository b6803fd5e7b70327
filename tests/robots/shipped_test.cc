#include "formation/robots/shipped.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "formation/robots/robot_model.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

TEST(Shipped, TurtleBot3FilesAreInTheTreeWithTheirLicence) {
  for (TurtleBot3Model m : {TurtleBot3Model::kBurger, TurtleBot3Model::kWafflePi})
    EXPECT_TRUE(fs::is_regular_file(TurtleBot3UrdfPath(m))) << TurtleBot3UrdfPath(m);
  const fs::path dir = fs::path(ShippedRobotsDir()) / "turtlebot3";
  EXPECT_TRUE(fs::is_regular_file(dir / "LICENSE"));
  EXPECT_TRUE(fs::is_regular_file(dir / "SOURCE.txt"));
  EXPECT_TRUE(fs::equivalent(ShippedRobotsDir(), fs::path(FORMATION_SOURCE_DIR) / "robots"));
  ASSERT_EQ(ShippedPackages().size(), 1u);
  EXPECT_EQ(ShippedPackages()[0].first, "turtlebot3_description");
  EXPECT_TRUE(fs::is_directory(ShippedPackages()[0].second));
}

// Found beside the library (the build tree's share/formation, which links to
// the source folders), with no path compiled in; FORMATION_DATA_DIR overrides.
TEST(Shipped, DataIsFoundBesideTheLibraryAndTheEnvironmentOverrides) {
  ASSERT_EQ(std::getenv("FORMATION_DATA_DIR"), nullptr);
  const fs::path found = ShippedDataDir();
  EXPECT_EQ(found.filename(), "formation");
  EXPECT_EQ(found.parent_path().filename(), "share");
  EXPECT_TRUE(fs::equivalent(found / "worlds", fs::path(FORMATION_SOURCE_DIR) / "worlds"));
  EXPECT_TRUE(fs::equivalent(ShippedWorldsDir(), fs::path(FORMATION_SOURCE_DIR) / "worlds"));

  const fs::path other = fs::temp_directory_path() / "formation_shipped_test_data";
  fs::create_directories(other / "robots");
  setenv("FORMATION_DATA_DIR", other.c_str(), 1);
  EXPECT_EQ(ShippedRobotsDir(), (other / "robots").string());
  setenv("FORMATION_DATA_DIR", (other / "missing").c_str(), 1);
  try {
    ShippedDataDir();
    ADD_FAILURE() << "a FORMATION_DATA_DIR without robots/ was accepted";
  } catch (const RobotError& e) {
    EXPECT_NE(std::string(e.what()).find("FORMATION_DATA_DIR=" + (other / "missing").string()), std::string::npos)
        << e.what();
  }
  unsetenv("FORMATION_DATA_DIR");
  EXPECT_EQ(fs::path(ShippedDataDir()), found);
  fs::remove_all(other);
}

TEST(Shipped, TurtleBot3OverridesSupplyTheMissingTorque) {
  const DriveOverrides o = TurtleBot3DriveOverrides();
  ASSERT_TRUE(o.wheel_effort);
  EXPECT_DOUBLE_EQ(*o.wheel_effort, 1.4);
  EXPECT_TRUE(o.left_wheels.empty());  // the wheels are detected
}

TEST(Shipped, RobotsAreFoundByTheNamesWorldFilesUse) {
  EXPECT_EQ(FindShippedRobot("turtlebot3_burger"), TurtleBot3Model::kBurger);
  EXPECT_EQ(FindShippedRobot("turtlebot3_waffle_pi"), TurtleBot3Model::kWafflePi);
  EXPECT_FALSE(FindShippedRobot("turtlebot3_burgr"));
  EXPECT_FALSE(FindShippedRobot("robots/turtlebot3/urdf/turtlebot3_burger.urdf"));  // a path is a path
  EXPECT_EQ(ShippedRobotNames(), "turtlebot3_burger, turtlebot3_waffle_pi");
}

}  // namespace
}  // namespace formation
