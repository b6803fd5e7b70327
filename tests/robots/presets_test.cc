#include "formation/robots/presets.h"

#include <gtest/gtest.h>

namespace formation {
namespace {

TEST(DrivePresets, KnowsTheTurtleBot3s) {
  const auto burger = FindDrivePreset("turtlebot3_burger");
  ASSERT_TRUE(burger);
  EXPECT_DOUBLE_EQ(burger->v_max, 0.22);
  EXPECT_DOUBLE_EQ(burger->w_max, 2.84);
  EXPECT_TRUE(FindDrivePreset("turtlebot3_waffle_pi"));
  EXPECT_FALSE(FindDrivePreset("roomba"));
  EXPECT_NE(KnownDrivePresets().find("turtlebot3_burger"), std::string::npos);
}

}  // namespace
}  // namespace formation
