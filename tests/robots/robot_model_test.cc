#include "formation/robots/robot_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "test_urdfs.h"

namespace formation {
namespace {

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(Pose3, ComposesAndInverts) {
  Pose3 a{{1, 2, 3}, Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()))};
  Pose3 b{{1, 0, 0}, Eigen::Quaterniond::Identity()};
  // b's origin, seen from a's parent: a's origin + a's x axis (which is +y).
  EXPECT_TRUE((a * b).position.isApprox(Eigen::Vector3d(1, 3, 3)));
  EXPECT_TRUE((a * a.Inverse()).position.isZero(1e-12));
  EXPECT_NEAR((a * a.Inverse()).rotation.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
  EXPECT_TRUE((a * Eigen::Vector3d(0, 1, 0)).isApprox(Eigen::Vector3d(0, 2, 3)));
}

TEST(GroupRigidLinks, WeldsTheTurtleBot3IntoABaseAndTwoWheels) {
  UrdfOptions o;
  o.load_visual_meshes = false;
  auto m = LoadRobotModel(TurtleBot3UrdfPath(TurtleBot3Model::kBurger), o);
  const std::vector<RigidGroup> groups = GroupRigidLinks(*m);
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(m->link(groups[0].root_link).name, "base_footprint");
  EXPECT_EQ(groups[0].links.size(), 5u);  // footprint, base, caster, imu, scan
  EXPECT_EQ(groups[0].parent_group, -1);
  EXPECT_EQ(m->link(groups[1].root_link).name, "wheel_left_link");
  EXPECT_EQ(groups[1].parent_group, 0);
  EXPECT_EQ(m->joint(groups[1].joint).name, "wheel_left_joint");
  double mass = 0.0;
  for (const RigidGroup& g : groups) mass += g.mass;
  EXPECT_NEAR(mass, m->total_mass(), 1e-12);

  // The base group's centre of mass by hand: base_link (0.8257 kg at z = 0.010),
  // caster (0.005 kg at (-0.081, 0, 0.006)), lidar (0.114 kg at (-0.032, 0, 0.182)).
  const double mb = 0.82573504, mc = 0.005, ms = 0.114;
  const double x = (mc * -0.081 + ms * -0.032) / (mb + mc + ms);
  const double z = (mb * 0.010 + mc * 0.006 + ms * 0.182) / (mb + mc + ms);
  EXPECT_NEAR(groups[0].com.x(), x, 1e-12);
  EXPECT_NEAR(groups[0].com.z(), z, 1e-12);
  // Parallel axis: Izz gains sum m (x^2 + y^2) about the combined centre; still symmetric.
  EXPECT_TRUE(groups[0].inertia.isApprox(groups[0].inertia.transpose()));
  EXPECT_GT(groups[0].inertia(2, 2), 2.0064271e-03 + 0.001 + 0.001);
}

TEST(RobotModel, RejectsTreesThatAreNotTrees) {
  Link a, b;
  a.name = "a";
  b.name = "b";
  Joint j1;
  j1.name = "j1";
  j1.parent_link = 0;
  j1.child_link = 1;
  Joint j2 = j1;
  j2.name = "j2";
  j2.parent_link = 1;
  j2.child_link = 0;  // a cycle: no root
  EXPECT_THROW(RobotModel("c", "x.urdf", {a, b}, {j1, j2}), RobotError);
  EXPECT_THROW(RobotModel("two", "x.urdf", {a, b}, {}), RobotError);  // two roots
  EXPECT_NO_THROW(RobotModel("ok", "x.urdf", {a, b}, {j1}));
}

TEST(MassPropertyWarnings, AnInertiaTooLargeForTheBodysSizeIsAWarningWithTheNumbers) {
  // A Pioneer-class base: 3.5 kg in a 0.35 x 0.25 x 0.14 m box, given 1 kg m^2.
  const std::string urdf =
      "<robot name=\"p\">\n<link name=\"base_link\"><inertial><origin xyz=\"-0.05 0 0.15\"/><mass value=\"3.5\"/>"
      "<inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial><collision><origin "
      "xyz=\"-0.045 0 0.148\"/><geometry><box size=\"0.35 0.25 0.14\"/></geometry></collision></link>\n</robot>";
  auto m = ParseRobotModel(urdf, "/tmp", {}, "p.urdf");
  ASSERT_EQ(m->warnings().size(), 1u);
  const std::string& w = m->warnings()[0];
  // The farthest corner from the centre of mass: (0.18, 0.125, 0.072) m -> r = 0.230671 m, m r^2 = 0.186231.
  EXPECT_TRUE(Contains(w, "p.urdf:2: link 'base_link': implausible inertia: largest principal moment 1 kg m^2 for 3.5 "
                          "kg within 0.230671 m of the centre of mass (m r^2 = 0.186231 kg m^2)"))
      << w;
  // The same base with a box's own inertia (m (b^2 + c^2) / 12, ...): no warning.
  auto plausible = ParseRobotModel(testing::Robot("b", "", 3.5), "/tmp");
  EXPECT_TRUE(plausible->warnings().empty()) << plausible->warnings()[0];
  // Far too small: 1e-7 kg m^2 for 3.5 kg spread over the box.
  std::string tiny = urdf;
  for (const char* axis : {"ixx", "iyy", "izz"}) tiny.replace(tiny.find(std::string(axis) + "=\"1\""), 7, std::string(axis) + "=\"1e-7\"");
  auto small = ParseRobotModel(tiny, "/tmp", {}, "p.urdf");
  ASSERT_EQ(small->warnings().size(), 1u);
  EXPECT_TRUE(Contains(small->warnings()[0], "largest principal moment 1e-07 kg m^2 for 3.5 kg")) << small->warnings()[0];
}

TEST(MassPropertyWarnings, TheShippedRobotsAndTheTestRobotsHaveNone) {
  for (TurtleBot3Model which : {TurtleBot3Model::kBurger, TurtleBot3Model::kWafflePi}) {
    auto m = LoadRobotModel(TurtleBot3UrdfPath(which));
    EXPECT_TRUE(m->warnings().empty()) << m->warnings()[0];
  }
  EXPECT_TRUE(ParseRobotModel(testing::DiffDriveUrdf(), "/tmp")->warnings().empty());
  EXPECT_TRUE(ParseRobotModel(testing::SkidSteerUrdf(), "/tmp")->warnings().empty());
}

}  // namespace
}  // namespace formation
