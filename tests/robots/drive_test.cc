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

// Overrides as a world file sets them: messages name its keys and line.
DriveOverrides FromWorld() {
  DriveOverrides o;
  o.key_prefix = "robots[1].drive.";
  o.key_location = "w.yaml:7";
  return o;
}

TEST(FindDrive, OverrideMessagesNameTheKeysWhereTheyAreSet) {
  auto m = ParseRobotModel(testing::DiffDriveUrdf(), "/tmp", {}, "diff.urdf");
  DriveOverrides o = FromWorld();
  o.left_wheels = {"left_joint"};
  o.right_wheels = {"nope"};
  std::string msg = ErrorOf([&] { FindDrive(*m, o); });
  EXPECT_TRUE(Contains(msg, "w.yaml:7: robots[1].drive.right_wheels: no joint named 'nope' (continuous and revolute "
                            "joints: left_joint, right_joint) (in diff.urdf)"))
      << msg;
  DriveOverrides c = FromWorld();
  c.casters = std::vector<std::string>{"castor_link"};
  msg = ErrorOf([&] { FindDrive(*m, c); });
  EXPECT_TRUE(Contains(msg, "w.yaml:7: robots[1].drive.casters: no link named 'castor_link' (links: base, left_link"))
      << msg;
  c.casters = std::vector<std::string>{"left_link"};
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, c); }), "link 'left_link' is a wheel, not a caster"));
  // A figure the URDF does not give: which key to set, and where.
  const std::string no_radius = testing::Robot(
      "nr", "<link name=\"l\">" + testing::Inertial(0.05) + "<collision><geometry><box size=\"0.05 0.02 0.05\"/>"
            "</geometry></collision></link><joint name=\"lj\" type=\"continuous\"><parent link=\"base\"/>"
            "<child link=\"l\"/><origin xyz=\"0 0.1 0.04\"/><axis xyz=\"0 1 0\"/></joint>" +
            testing::Wheel("right", 0, -0.1, 0.04));
  auto nr = ParseRobotModel(no_radius, "/tmp", {}, "nr.urdf");
  DriveOverrides named = FromWorld();
  named.left_wheels = {"lj"};
  named.right_wheels = {"right_joint"};
  msg = ErrorOf([&] { FindDrive(*nr, named); });
  EXPECT_TRUE(Contains(msg, "nr.urdf:4: joint 'lj': no wheel radius")) << msg;
  EXPECT_TRUE(Contains(msg, "set robots[1].drive.wheel_radius in w.yaml:7")) << msg;
  // No wheels found: how to name them.
  auto none = ParseRobotModel(testing::Robot("none", ""), "/tmp", {}, "none.urdf");
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*none, FromWorld()); }),
                       "name them with set robots[1].drive.left_wheels in w.yaml:7 and right_wheels"));
}

TEST(CheckPhysicalDrive, AWheelWithoutAnEffortLimitNamesTheKeyToSet) {
  auto m = ParseRobotModel(testing::Robot("e", testing::Wheel("left", 0, 0.1, 0.04, 1, "") +
                                                   testing::Wheel("right", 0, -0.1, 0.04, -1, "") +
                                                   testing::BallCaster(-0.08)),
                           "/tmp", {}, "e.urdf");
  const DriveOverrides o = FromWorld();
  const std::string msg = ErrorOf([&] { CheckPhysicalDrive(*m, FindDrive(*m, o), o); });
  EXPECT_EQ(msg, "e.urdf:4: joint 'left_joint': wheel joint has no effort limit (<limit effort=...>): set "
                 "robots[1].drive.wheel_effort in w.yaml:7 (N m per wheel)");
  DriveOverrides with = FromWorld();
  with.wheel_effort = 1.0;
  EXPECT_NO_THROW(CheckPhysicalDrive(*m, FindDrive(*m, with), with));
  // Without a world file, the C++ field.
  EXPECT_TRUE(Contains(ErrorOf([&] { CheckPhysicalDrive(*m, FindDrive(*m)); }), "set DriveOverrides::wheel_effort"));
}

TEST(CheckPhysicalDrive, EveryMovingBodyNeedsAMassAndAMomentAboutItsAxis) {
  const std::string wheels = testing::Wheel("left", 0, 0.1, 0.04) + testing::Wheel("right", 0, -0.1, 0.04);
  // A swivel link without an <inertial>.
  auto massless = ParseRobotModel(
      testing::Robot("m", wheels + "\n<link name=\"fork\"/><joint name=\"swivel\" type=\"continuous\"><parent "
                                   "link=\"base\"/><child link=\"fork\"/><origin xyz=\"-0.08 0 0.03\"/><axis "
                                   "xyz=\"0 0 1\"/></joint>"),
      "/tmp", {}, "m.urdf");
  std::string msg = ErrorOf([&] { CheckPhysicalDrive(*massless, FindDrive(*massless)); });
  EXPECT_TRUE(Contains(msg, "m.urdf:5: link 'fork': moves on joint 'swivel' (line 5) but has no mass")) << msg;
  // A wheel with all-zero inertia (made NaN of the simulation).
  auto zero = ParseRobotModel(
      testing::Robot("z", "<link name=\"left_link\"><inertial><mass value=\"0.05\"/><inertia ixx=\"0\" iyy=\"0\" "
                          "izz=\"0\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><origin "
                          "rpy=\"1.5707963267948966 0 0\"/><geometry><cylinder radius=\"0.04\" length=\"0.02\"/>"
                          "</geometry></collision></link><joint name=\"left_joint\" type=\"continuous\"><parent "
                          "link=\"base\"/><child link=\"left_link\"/><origin xyz=\"0 0.1 0.04\"/><axis xyz=\"0 1 "
                          "0\"/><limit effort=\"2\" velocity=\"20\"/></joint>" +
                          testing::Wheel("right", 0, -0.1, 0.04)),
      "/tmp", {}, "z.urdf");
  msg = ErrorOf([&] { CheckPhysicalDrive(*zero, FindDrive(*zero)); });
  EXPECT_TRUE(Contains(msg, "z.urdf:4: link 'left_link': moves on joint 'left_joint' (line 4) but has no moment of "
                            "inertia about its axis"))
      << msg;
  // A base of zero inertia (one link, all zero).
  auto flat = ParseRobotModel("<robot name=\"f\"><link name=\"base\"><inertial><mass value=\"1\"/><inertia "
                              "ixx=\"0\" iyy=\"0\" izz=\"0\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>" +
                                  wheels + "</robot>",
                              "/tmp", {}, "f.urdf");
  msg = ErrorOf([&] { CheckPhysicalDrive(*flat, FindDrive(*flat)); });
  EXPECT_TRUE(Contains(msg, "link 'base': the base's principal moments are 0,")) << msg;
  // A wheel without collision geometry.
  auto bare = ParseRobotModel(
      testing::Robot("b", "<link name=\"left_link\">" + testing::Inertial(0.05, 2e-5) +
                              "</link><joint name=\"left_joint\" type=\"continuous\"><parent link=\"base\"/><child "
                              "link=\"left_link\"/><origin xyz=\"0 0.1 0.04\"/><axis xyz=\"0 1 0\"/><limit "
                              "effort=\"2\" velocity=\"20\"/></joint>" +
                              testing::Wheel("right", 0, -0.1, 0.04)),
      "/tmp", {}, "b.urdf");
  DriveOverrides radius;
  radius.wheel_radius = 0.04;
  msg = ErrorOf([&] { CheckPhysicalDrive(*bare, FindDrive(*bare, radius), radius); });
  EXPECT_TRUE(Contains(msg, "b.urdf:4: link 'left_link': wheel link has no <collision> geometry")) << msg;
  // The shipped robots pass.
  for (TurtleBot3Model which : {TurtleBot3Model::kBurger, TurtleBot3Model::kWafflePi}) {
    auto tb3 = LoadRobotModel(TurtleBot3UrdfPath(which));
    EXPECT_NO_THROW(CheckPhysicalDrive(*tb3, FindDrive(*tb3, TurtleBot3DriveOverrides()), TurtleBot3DriveOverrides()));
  }
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

std::shared_ptr<const RobotModel> ShippedSkidSteer(const char* file) {
  UrdfOptions o;
  o.load_visual_meshes = false;
  return LoadRobotModel(ShippedRobotsDir() + "/skid_steer/urdf/" + file, o);
}

// Four wheels at (+-a, +-B/2) with equal loads turning in place: the yaw
// moment of their sliding friction cancels at w = U (B/2) / (a^2 + (B/2)^2)
// for rim speeds +-U, so chi = 1 + (2 a / B)^2 whatever mu: 1.64 for the
// shipped base (a = 0.16 m, B = 0.40 m). A differential drive keeps chi = 1.
TEST(SkidSteer, FourWheelsOnCoulombFrictionTurnWithChiOnePlusWheelbaseOverTrackSquared) {
  auto m = ShippedSkidSteer("skid_steer_4wd.urdf");
  const DriveModel d = FindDrive(*m);
  ASSERT_EQ(d.wheels.size(), 4u);
  EXPECT_TRUE(d.skid_steer());
  EXPECT_NEAR(d.track, 0.40, 1e-12);
  EXPECT_NEAR(d.icr_expansion, 1.0 + (0.32 / 0.40) * (0.32 / 0.40), 1e-9);
  EXPECT_NEAR(d.effective_track(), 0.40 * 1.64, 1e-9);
  EXPECT_NEAR(d.RimSpeed(d.wheels[0], 0.1, 1.0), 0.1 - 1.64 * 0.40 / 2, 1e-9);  // left
  EXPECT_NEAR(d.RimSpeed(d.wheels[3], 0.1, 1.0), 0.1 + 1.64 * 0.40 / 2, 1e-9);  // right
  // mu does not matter, a friction ellipse does (wheels gripping less
  // sideways drag less: chi closer to 1).
  const std::vector<double> loads = StaticWheelLoads(d, 98.1, Eigen::Vector3d::Zero());
  EXPECT_NEAR(QuasiStaticSpin(d, loads, 0.3, 0.3).icr_expansion, 1.64, 1e-9);
  EXPECT_LT(QuasiStaticSpin(d, loads, 1.0, 0.5).icr_expansion, 1.64 - 0.1);

  UrdfOptions o;
  o.load_visual_meshes = false;
  const DriveModel burger = FindDrive(*LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kBurger), o));
  EXPECT_FALSE(burger.skid_steer());
  EXPECT_EQ(burger.icr_expansion, 1.0);
}

// Six wheels at x = -a, 0, a with equal loads: the middle pair slips only
// along its rolling direction, and the balance of the yaw moments,
// 4 (w a^2 + h (w h - 1)) / |(w h - 1, w a)| = 2 h with h = B / 2 (rims
// +-1), holds at the estimated chi (1.45 for the shipped 6-wheel base).
TEST(SkidSteer, SixWheelsBalanceTheirYawMomentsAtTheEstimatedRate) {
  const DriveModel d = FindDrive(*ShippedSkidSteer("skid_steer_6wd.urdf"));
  ASSERT_EQ(d.wheels.size(), 6u);
  const double a = 0.2, h = 0.2, w = 1.0 / (d.icr_expansion * h);
  const double outer = 4.0 * (w * a * a + h * (w * h - 1.0)) / std::hypot(w * h - 1.0, w * a);
  EXPECT_NEAR(outer, 2.0 * h, 1e-9);
  EXPECT_NEAR(d.icr_expansion, 1.4514, 1e-4);
}

// The loads carry the weight at the centre of mass: for four wheels the
// lever rule (centre of mass 4 cm ahead: the front pair carries
// (0.16 + 0.04) / 0.32 of it).
TEST(SkidSteer, StaticWheelLoadsCarryTheWeightAtTheCentreOfMass) {
  const DriveModel d = FindDrive(*ShippedSkidSteer("skid_steer_4wd.urdf"));
  const std::vector<double> loads = StaticWheelLoads(d, 100.0, Eigen::Vector3d(0.04, 0.0, 0.3));
  ASSERT_EQ(loads.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const bool front = d.wheels[i].centre.x() > 0.0;
    EXPECT_NEAR(loads[i], 50.0 * (front ? 0.20 : 0.12) / 0.32, 1e-9) << i;
  }
}

// Spinning in place on mu = 1 the 10 kg base drags its wheels round with a
// moment of sum mu N |r| = 98.1 N x 0.256 m = 25.1 N m; its motors could
// push with 4 x (5 N m / 0.08 m) x 0.2 m = 50 N m; in the sliding turn each
// needs (a / |r|) mu N r = 0.625 x 24.5 N x 0.08 m = 1.23 N m of its 5.
// With 1 N m motors the turn is not reachable.
TEST(SkidSteer, TurningInPlaceNeedsTorqueTheMotorsMayNotHave) {
  const DriveModel d = FindDrive(*ShippedSkidSteer("skid_steer_4wd.urdf"));
  const std::vector<double> loads = StaticWheelLoads(d, 10.0 * 9.81, Eigen::Vector3d::Zero());
  const SkidSteerSpin s = QuasiStaticSpin(d, loads, 1.0, 1.0);
  const double r = std::hypot(0.16, 0.20);
  EXPECT_NEAR(s.drag_moment, 98.1 * r, 1e-9);
  EXPECT_NEAR(s.drive_moment, 4.0 * (5.0 / 0.08) * 0.20, 1e-9);
  EXPECT_NEAR(s.motor_torque, 0.16 / r * 24.525 * 0.08, 1e-9);
  EXPECT_NEAR(s.spin_centre_x, 0.0, 1e-12);
  EXPECT_TRUE(s.reachable);
  DriveOverrides weak;
  weak.wheel_effort = 1.0;
  EXPECT_FALSE(QuasiStaticSpin(FindDrive(*ShippedSkidSteer("skid_steer_4wd.urdf"), weak), loads, 1.0, 1.0).reachable);
}

TEST(SkidSteer, TheExpansionCanBeGivenAndIsChecked) {
  auto m = ShippedSkidSteer("skid_steer_4wd.urdf");
  DriveOverrides chi;
  chi.icr_expansion = 1.5;
  EXPECT_DOUBLE_EQ(FindDrive(*m, chi).icr_expansion, 1.5);
  DriveOverrides track;
  track.effective_track = 0.6;
  EXPECT_DOUBLE_EQ(FindDrive(*m, track).icr_expansion, 1.5);
  DriveOverrides both = chi;
  both.effective_track = 0.6;
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, both); }), "give icr_expansion or effective_track, not both"));
  DriveOverrides narrow;
  narrow.effective_track = 0.3;
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, narrow); }), "expected at least 1")) << ErrorOf([&] { FindDrive(*m, narrow); });
  DriveOverrides negative;
  negative.icr_expansion = -2.0;
  EXPECT_TRUE(Contains(ErrorOf([&] { FindDrive(*m, negative); }), "DriveOverrides::icr_expansion: -2: expected a finite value > 0"));
}

}  // namespace
}  // namespace formation
