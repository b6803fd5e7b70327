#include "formation/robots/drive.h"

#include <gtest/gtest.h>

#include <cmath>

#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "test_urdfs.h"

namespace formation {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const RobotError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::shared_ptr<const RobotModel> Parse(const std::string& urdf) { return ParseRobotModel(urdf, "/tmp"); }

TEST(FindDrive, TurtleBot3BurgerFromItsUrdf) {
  UrdfOptions o;
  o.load_visual_meshes = false;
  auto m = LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kBurger), o);
  const DriveModel d = FindDrive(*m, TurtleBot3DriveOverrides());
  ASSERT_EQ(d.wheels.size(), 2u);
  EXPECT_EQ(m->joint(d.wheels[0].joint).name, "wheel_left_joint");
  EXPECT_EQ(d.wheels[0].side, WheelSide::kLeft);
  EXPECT_EQ(m->joint(d.wheels[1].joint).name, "wheel_right_joint");
  // The figures the presets quote (robots/presets.cc): r = 33 mm, track 160 mm.
  EXPECT_DOUBLE_EQ(d.wheel_radius, 0.033);
  EXPECT_NEAR(d.track, 0.160, 1e-12);
  EXPECT_NEAR(d.axle_centre.x(), 0.0, 1e-12);
  EXPECT_NEAR(d.axle_centre.y(), 0.0, 1e-12);
  EXPECT_NEAR(d.axle_centre.z(), 0.033, 1e-12);
  // Both joints have axis z rotated by rpy (-1.57, 0, 0): about +y, so a positive speed rolls forward.
  EXPECT_EQ(d.wheels[0].forward_sign, 1.0);
  EXPECT_EQ(d.wheels[1].forward_sign, 1.0);
  EXPECT_DOUBLE_EQ(d.wheels[0].effort, 1.4);
  EXPECT_TRUE(std::isinf(d.wheels[0].speed_limit));
  ASSERT_EQ(d.casters.size(), 1u);
  EXPECT_EQ(m->link(d.casters[0]).name, "caster_back_link");
  EXPECT_TRUE(d.passive_joints.empty());

  // Without the override the URDF has no effort limit: unknown (NaN), not invented.
  EXPECT_TRUE(std::isnan(FindDrive(*m).wheels[0].effort));
}

TEST(FindDrive, TurtleBot3WafflePiHasTheWiderTrackAndTwoCasters) {
  auto m = LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kWafflePi));
  const DriveModel d = FindDrive(*m);
  EXPECT_NEAR(d.track, 0.288, 1e-12);
  EXPECT_EQ(d.casters.size(), 2u);
}

TEST(FindDrive, AnAxisPointingRightGivesAForwardSignOfMinusOne) {
  const DriveModel d = FindDrive(*Parse(testing::DiffDriveUrdf()));
  ASSERT_EQ(d.wheels.size(), 2u);
  EXPECT_EQ(d.wheels[0].forward_sign, 1.0);
  EXPECT_EQ(d.wheels[1].forward_sign, -1.0);
  EXPECT_DOUBLE_EQ(d.wheels[1].effort, 2.0);  // from <limit effort>
  EXPECT_DOUBLE_EQ(d.wheels[1].speed_limit, 20.0);
  EXPECT_NEAR(d.track, 0.2, 1e-12);
  EXPECT_NEAR(d.wheel_radius, 0.04, 1e-12);
  EXPECT_EQ(d.casters.size(), 1u);  // "caster_link"
}

TEST(FindDrive, SkidSteerHasSeveralWheelsPerSide) {
  auto m = Parse(testing::SkidSteerUrdf());
  const DriveModel d = FindDrive(*m);
  EXPECT_EQ(d.num_wheels(WheelSide::kLeft), 2);
  EXPECT_EQ(d.num_wheels(WheelSide::kRight), 2);
  EXPECT_NEAR(d.track, 0.24, 1e-12);
  EXPECT_NEAR(d.axle_centre.x(), 0.0, 1e-12);  // midway between the front and rear axles
}

TEST(FindDrive, SwivelCastersArePassiveAndNotWheels) {
  // A caster wheel on a vertical swivel joint: both joints are passive, the
  // caster's links are casters, the drive is the two side wheels.
  const std::string swivel =
      "<link name=\"fork\">" + testing::Inertial(0.02, 1e-6) + "</link>"
      "<joint name=\"swivel\" type=\"continuous\"><parent link=\"base\"/><child link=\"fork\"/>"
      "<origin xyz=\"-0.08 0 0.03\"/><axis xyz=\"0 0 1\"/></joint>"
      "<link name=\"small_wheel\">" + testing::Inertial(0.01, 1e-6) +
      "<collision><origin rpy=\"1.5707963267948966 0 0\"/><geometry><cylinder radius=\"0.01\" length=\"0.01\"/>"
      "</geometry></collision></link>"
      "<joint name=\"small_wheel_joint\" type=\"continuous\"><parent link=\"fork\"/><child link=\"small_wheel\"/>"
      "<origin xyz=\"-0.01 0 -0.02\"/><axis xyz=\"0 1 0\"/></joint>";
  auto m = Parse(testing::Robot("sw", testing::Wheel("left", 0, 0.1, 0.04) + testing::Wheel("right", 0, -0.1, 0.04) +
                                          swivel));
  const DriveModel d = FindDrive(*m);
  ASSERT_EQ(d.wheels.size(), 2u);
  EXPECT_EQ(d.passive_joints.size(), 2u);
  EXPECT_EQ(d.casters.size(), 2u);  // fork and small_wheel, beyond the passive swivel
}

TEST(FindDrive, NoDrivableWheelsIsAnErrorListingWhatWasConsidered) {
  // One wheel only, and a "wheel" whose axis is vertical.
  const std::string vertical =
      "<link name=\"spinner\">" + testing::Inertial(0.05) +
      "<collision><geometry><cylinder radius=\"0.04\" length=\"0.02\"/></geometry></collision></link>"
      "<joint name=\"spinner_joint\" type=\"continuous\"><parent link=\"base\"/><child link=\"spinner\"/>"
      "<origin xyz=\"0 -0.1 0.04\"/><axis xyz=\"0 0 1\"/></joint>";
  auto m = Parse(testing::Robot("one", testing::Wheel("left", 0, 0.1, 0.04) + vertical));
  const std::string msg = ErrorOf([&] { FindDrive(*m); });
  EXPECT_TRUE(Contains(msg, "<string>: robot 'one': no drivable wheels")) << msg;
  EXPECT_TRUE(Contains(msg, "joint 'spinner_joint' has an axis that is not horizontal")) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos);

  auto none = Parse(testing::Robot("none", ""));
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*none); }), "no continuous or revolute joints"));
}

TEST(FindDrive, EveryFigureCanBeOverridden) {
  auto m = Parse(testing::SkidSteerUrdf());
  DriveOverrides o;
  o.left_wheels = {"front_left_joint"};
  o.right_wheels = {"front_right_joint"};
  o.wheel_radius = 0.05;
  o.track = 0.3;
  o.wheel_effort = 5.0;
  o.wheel_speed_limit = 7.0;
  o.casters = std::vector<std::string>{"rear_left_link"};
  const DriveModel d = FindDrive(*m, o);
  ASSERT_EQ(d.wheels.size(), 2u);
  EXPECT_EQ(m->joint(d.wheels[0].joint).name, "front_left_joint");
  EXPECT_DOUBLE_EQ(d.wheels[0].radius, 0.05);
  EXPECT_DOUBLE_EQ(d.track, 0.3);
  EXPECT_DOUBLE_EQ(d.wheels[1].effort, 5.0);
  EXPECT_DOUBLE_EQ(d.wheels[1].speed_limit, 7.0);
  EXPECT_EQ(d.passive_joints.size(), 2u);  // the rear wheels, now undriven
  ASSERT_EQ(d.casters.size(), 1u);
  EXPECT_EQ(m->link(d.casters[0]).name, "rear_left_link");
}

TEST(FindDrive, BadOverridesNameTheField) {
  auto m = Parse(testing::DiffDriveUrdf());
  DriveOverrides o;
  o.left_wheels = {"left_joint"};
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, o); }), "name both left_wheels and right_wheels"));
  o.right_wheels = {"nope"};
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, o); }), "right_wheels: no joint named 'nope'"));
  o.right_wheels = {"caster_joint"};
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, o); }), "right_wheels: joint 'caster_joint' (line 6) is fixed; a wheel joint is continuous or revolute"))
      << ErrorOf([&] { FindDrive(*m, o); });
  DriveOverrides r;
  r.wheel_radius = -1.0;
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, r); }), "<string>: DriveOverrides::wheel_radius: -1: expected a finite value > 0"));
  DriveOverrides swapped;
  swapped.left_wheels = {"right_joint"};
  swapped.right_wheels = {"left_joint"};
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, swapped); }), "not to the left"));
}

}  // namespace
}  // namespace formation
