#include "formation/controllers/desai_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "formation/core/geometry.h"

namespace formation {
namespace {

TEST(DesaiLaw, WithTheOracleTheErrorDecaysExactlyAtLambda) {
  // Feedback linearisation: q~' = -Lambda q~ whatever the leader does.
  const double d = 0.05;
  DesaiGains gains;
  gains.lambda = {2.0, 3.0};
  const Eigen::Vector2d q_d{0.5, 2 * std::numbers::pi / 3};
  auto law = MakeDesaiLaw(FormationKind::kLPsi, gains, q_d, d);
  ASSERT_TRUE(law->uses_oracle());
  ControllerState state = law->InitialState();
  const Pose2 leader{0.3, -0.2, 0.4}, follower{-0.2, 0.3, 1.0};
  const Eigen::Vector2d leader_vw{0.15, 0.3};
  const Pose2 c = ReferencePoint(follower, d);
  ControlInput in;
  in.measurement.fresh = true;
  in.measurement.num_targets = 1;
  TargetObservation& o = in.measurement.targets[0];
  o.status = SampleStatus::kOk;
  o.range = std::hypot(leader.x - c.x, leader.y - c.y);
  o.bearing = WrapAngle(std::atan2(leader.y - c.y, leader.x - c.x) - follower.theta);
  o.rel_heading = WrapAngle(leader.theta - follower.theta);
  in.oracle.valid = true;
  in.oracle.leaders[0] = {leader_vw(0), leader_vw(1)};
  const ControlOutput out = law->Update(in, state);
  const LPsiGeometry g = LPsiFromPoses(leader, follower, d);
  const Eigen::Vector2d q_rate = LPsiRate(g, d, Eigen::Vector2d{out.command.a, out.command.b}, leader_vw);
  Eigen::Vector2d q_err{g.l - q_d(0), WrapAngle(g.psi - q_d(1))};
  EXPECT_NEAR(q_rate(0), -2.0 * q_err(0), 1e-9);
  EXPECT_NEAR(q_rate(1), -3.0 * q_err(1), 1e-9);
}

TEST(DesaiLaw, RefusesToRunWithoutTheOracle) {
  auto law = MakeDesaiLaw(FormationKind::kLPsi, DesaiGains{}, Eigen::Vector2d{0.5, 2.0}, 0.05);
  ControllerState state = law->InitialState();
  ControlInput in;
  in.measurement.fresh = true;
  in.measurement.num_targets = 1;
  in.measurement.targets[0].status = SampleStatus::kOk;
  in.measurement.targets[0].range = 0.5;
  EXPECT_THROW(law->Update(in, state), std::logic_error);
}

}  // namespace
}  // namespace formation
