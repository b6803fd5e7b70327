#include "internal/mass_matrix.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "formation/engine/bullet_engine.h"
#include "formation/robots/urdf.h"
#include "internal/bullet_robot.h"
#include "../robots/test_urdfs.h"

namespace formation::internal {
namespace {

// A robot of `model` in a world of its own, tipped, turned and with its
// joints at random angles, with its link transforms and the articulated-body
// pass done at that configuration (as a step does before its constraints;
// dt = 0: velocities untouched).
class Posed {
 public:
  Posed(std::shared_ptr<const RobotModel> model, const DriveOverrides& drive, unsigned seed) {
    parts_ = MakeWorld(BulletWorldSpec{});
    tmpl_ = BuildRobotTemplate(model, FindDrive(*model, drive), 0.0, Eigen::Vector3d::Zero(), "r");
    robot_ = AddRobot(*parts_.world, *tmpl_, Pose2{0.3, -0.2, 0.7}, 0.1, 0.2, 1e-3, ColliderTag{});
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    btMultiBody& mb = *robot_.mb;
    mb.setWorldToBaseRot(btQuaternion(btVector3(u(rng), u(rng), u(rng)).normalized(), u(rng)));
    for (int i = 0; i < mb.getNumLinks(); ++i)
      if (mb.getLink(i).m_dofCount == 1) mb.setJointPos(i, u(rng));
    btAlignedObjectArray<btQuaternion> world_to_local;
    btAlignedObjectArray<btVector3> local_origin;
    mb.forwardKinematics(world_to_local, local_origin);
    btAlignedObjectArray<btScalar> r;
    btAlignedObjectArray<btVector3> v;
    btAlignedObjectArray<btMatrix3x3> m;
    mb.computeAccelerationsArticulatedBodyAlgorithmMultiDof(0.0, r, v, m, false, false, false);
  }
  ~Posed() { RemoveRobot(*parts_.world, robot_); }
  const btMultiBody& mb() const { return *robot_.mb; }

 private:
  WorldParts parts_;
  std::shared_ptr<RobotTemplate> tmpl_;
  RobotInstance robot_;
};

// The velocity change of a unit impulse along each coordinate, a column of
// M^-1, against Bullet's articulated-body solve of it.
void ExpectMatchesBullet(const btMultiBody& mb) {
  ASSERT_TRUE(HasInverseMass(mb));
  const int n = 6 + mb.getNumDofs();
  MassScratch scratch;
  Eigen::MatrixXd mass(n, n);
  MassMatrix(mb, scratch, mass.data());
  EXPECT_LT((mass - mass.transpose()).norm(), 1e-12 * mass.norm());
  Eigen::MatrixXd factor = mass, minv(n, n);
  ASSERT_TRUE(InvertSpd(factor.data(), n, minv.data()));
  EXPECT_LT((mass * minv - Eigen::MatrixXd::Identity(n, n)).norm(), 1e-9);
  btAlignedObjectArray<btScalar> r;
  btAlignedObjectArray<btVector3> v;
  btAlignedObjectArray<btMatrix3x3> m;

  // Row Jacobians at points of every body along a few directions.
  const int bodies = 1 + mb.getNumLinks();
  std::vector<double> jacobians(6 * n * bodies), to_body(9 * bodies);
  MassMatrix(mb, scratch, mass.data(), jacobians.data(), to_body.data());
  for (int b = 0; b < bodies; ++b) {
    const btVector3 com = b == 0 ? mb.getBasePos() : mb.getLink(b - 1).m_cachedWorldTransform.getOrigin();
    for (const btVector3& dir : {btVector3(0, 0, 1), btVector3(0.6, -0.8, 0), btVector3(0.2, 0.3, -0.9).normalized()}) {
      const btVector3 at = com + btVector3(0.05, -0.02, -0.07);
      Eigen::VectorXd ours(n), bullet(n);
      PointJacobian(jacobians.data(), to_body.data(), n, b, com, at, dir, ours.data());
      mb.fillContactJacobianMultiDof(b - 1, at, dir, bullet.data(), r, v, m);
      EXPECT_LT((ours - bullet).norm(), 1e-12) << "body " << b;
    }
  }

  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd unit = Eigen::VectorXd::Unit(n, k);
    Eigen::VectorXd bullet(n);
    mb.calcAccelerationDeltasMultiDof(unit.data(), bullet.data(), r, v);
    for (int i = 0; i < n; ++i)
      EXPECT_NEAR(minv(i, k), bullet[i], 1e-9 * std::max(1.0, std::abs(bullet[i]))) << "row " << i << ", column " << k;
  }
}

TEST(InvertSpd, InvertsAndRejectsWhatIsNotPositiveDefinite) {
  Eigen::Matrix4d a;
  a << 4, 2, 0.4, 0.1, 2, 5, 1, -0.3, 0.4, 1, 3, 0.2, 0.1, -0.3, 0.2, 2;
  Eigen::Matrix4d scratch = a, inverse;
  ASSERT_TRUE(InvertSpd(scratch.data(), 4, inverse.data()));
  EXPECT_LT((inverse - a.inverse()).norm(), 1e-14);
  Eigen::Matrix2d indefinite, out;
  indefinite << 1, 2, 2, 1;
  EXPECT_FALSE(InvertSpd(indefinite.data(), 2, out.data()));
}

TEST(MassMatrix, MatchesBulletsArticulatedBodySolveForTheBurger) {
  const BulletRobotSpec burger = TurtleBot3RobotSpec("r", Pose2{});
  for (unsigned seed = 1; seed <= 3; ++seed) ExpectMatchesBullet(Posed(burger.model, burger.drive, seed).mb());
}

TEST(MassMatrix, MatchesBulletsArticulatedBodySolveForTheWafflePi) {
  const BulletRobotSpec waffle = TurtleBot3RobotSpec("r", Pose2{}, TurtleBot3Model::kWafflePi);
  ExpectMatchesBullet(Posed(waffle.model, waffle.drive, 7).mb());
}

TEST(MassMatrix, MatchesBulletsArticulatedBodySolveForASkidSteer) {
  ExpectMatchesBullet(Posed(ParseRobotModel(testing::SkidSteerUrdf(), "/tmp"), {}, 11).mb());
}

// A chain two joints deep, its centres of mass off the joint axes: a
// revolute arm (tilted axis) carrying a prismatic slider.
TEST(MassMatrix, MatchesBulletsArticulatedBodySolveForAChainOffItsAxes) {
  const std::string arm =
      "<link name=\"arm\">" + testing::Inertial(0.3, 2e-3, 0.05) + "</link>"
      "<joint name=\"arm_joint\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/>"
      "<origin xyz=\"0.02 0.01 0.1\" rpy=\"0.3 -0.2 0.5\"/><axis xyz=\"0.6 0 0.8\"/>"
      "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>"
      "<link name=\"slider\">" + testing::Inertial(0.2, 1e-3, -0.04) + "</link>"
      "<joint name=\"slider_joint\" type=\"prismatic\"><parent link=\"arm\"/><child link=\"slider\"/>"
      "<origin xyz=\"0.1 0 0\" rpy=\"0 0.4 0\"/><axis xyz=\"0 1 0\"/>"
      "<limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/></joint>";
  const std::string urdf = testing::Robot("chain", testing::Wheel("left", 0.0, 0.1, 0.03) +
                                                       testing::Wheel("right", 0.0, -0.1, 0.03) + arm);
  ExpectMatchesBullet(Posed(ParseRobotModel(urdf, "/tmp"), {}, 5).mb());
}

}  // namespace
}  // namespace formation::internal
