#include "formation/controllers/first_order_law.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "formation/core/geometry.h"

namespace formation {
namespace {

constexpr double kPi = std::numbers::pi;

// A noiseless observation of a leader at (l, psi) with gamma1, as the sensor
// would report it: bearing = gamma1 - pi, relative heading th12 = gamma1 - psi.
TargetObservation LeaderAt(double l, double psi, double gamma1) {
  TargetObservation o;
  o.status = SampleStatus::kOk;
  o.range = l;
  o.bearing = WrapAngle(gamma1 - kPi);
  o.rel_heading = WrapAngle(gamma1 - psi);
  return o;
}

ControlInput InputWith(double t, std::initializer_list<TargetObservation> targets) {
  ControlInput in;
  in.t = t;
  in.measurement.fresh = true;
  in.measurement.stamp = t;
  for (const TargetObservation& o : targets) in.measurement.targets[in.measurement.num_targets++] = o;
  return in;
}

// V' = q~^T q~' + gamma~^T gamma_bar' for the frozen plant q' = G (u + delta)
// at one instant, with the law's own u and gamma_bar' (read off one update).
double LyapunovRate(FirstOrderVariant variant, const Eigen::Vector2d& gamma_bar0, const Eigen::Vector2d& delta) {
  const double d = 0.1, l = 1.2, psi = 2.0, gamma1 = 2.4;
  FirstOrderGains gains;
  gains.lambda = {1.0, 1.0};
  gains.gamma_bar0 = gamma_bar0;
  const Eigen::Vector2d q_d{1.0, 2.1};
  auto law = MakeFirstOrderLaw(FormationKind::kLPsi, variant, gains, q_d, d);
  ControllerState state = law->InitialState();
  const double dt = 1e-6;
  law->Update(InputWith(0.0, {LeaderAt(l, psi, gamma1)}), state);  // first update: dt = 0
  const Eigen::Vector2d gamma_before = state.adaptive.head<2>();
  const ControlOutput out = law->Update(InputWith(dt, {LeaderAt(l, psi, gamma1)}), state);
  const Eigen::Vector2d gamma_rate = (state.adaptive.head<2>() - gamma_before) / dt;

  const Eigen::Vector2d q_err = Eigen::Vector2d{l, psi} - q_d;
  const Eigen::Matrix2d G = LPsiG({l, psi, gamma1}, d);
  const Eigen::Vector2d u{out.command.a, out.command.b};
  const Eigen::Vector2d q_err_rate = G * (u + delta);
  const Eigen::Vector2d gamma_err = gamma_before - delta;
  return q_err.dot(q_err_rate) + gamma_err.dot(gamma_rate);
}

TEST(FirstOrderLaw, LyapunovVariantMakesVDecreaseAsTheProofNeeds) {
  // With gamma_bar' = G^T q~, V' = -q~^T Lambda q~ exactly, whatever gamma~.
  const Eigen::Vector2d q_err{0.2, -0.1};
  for (const Eigen::Vector2d& gamma0 : {Eigen::Vector2d{0, 0}, Eigen::Vector2d{-3, 2}, Eigen::Vector2d{5, 5}}) {
    const double v_rate = LyapunovRate(FirstOrderVariant::kLyapunov, gamma0, Eigen::Vector2d{0.3, -0.4});
    EXPECT_NEAR(v_rate, -q_err.squaredNorm(), 1e-6);
  }
}

TEST(FirstOrderLaw, PublishedVariantLeavesASignIndefiniteCrossTerm) {
  // Eq. (18) as printed adds -gamma~^T q~ to V'. With gamma~ opposite to q~
  // that term dominates and V grows: the published proof does not close.
  const Eigen::Vector2d q_err{0.2, -0.1};
  const Eigen::Vector2d delta{0.3, -0.4};
  const Eigen::Vector2d gamma0 = delta - 10.0 * q_err;  // gamma~ = -10 q~
  const double v_rate = LyapunovRate(FirstOrderVariant::kPublished, gamma0, delta);
  EXPECT_NEAR(v_rate, -q_err.squaredNorm() + 10.0 * q_err.squaredNorm(), 1e-5);
  EXPECT_GT(v_rate, 0.0);
}

TEST(FirstOrderLaw, CommandIsEquation17) {
  const double d = 0.05;
  FirstOrderGains gains;
  gains.lambda = {2.0, 3.0};
  gains.gamma_bar0 = {0.1, -0.2};
  const Eigen::Vector2d q_d{0.5, 2 * kPi / 3};
  auto law = MakeFirstOrderLaw(FormationKind::kLPsi, FirstOrderVariant::kPublished, gains, q_d, d);
  ControllerState state = law->InitialState();
  const LPsiGeometry g{0.7, 1.9, 2.2};
  const ControlOutput out = law->Update(InputWith(0.0, {LeaderAt(g.l, g.psi, g.gamma1)}), state);
  const Eigen::Vector2d q_err = Eigen::Vector2d{g.l, g.psi} - q_d;
  const Eigen::Vector2d expected =
      LPsiG(g, d).inverse() * (-(gains.lambda.asDiagonal() * q_err)) - gains.gamma_bar0;
  EXPECT_EQ(out.status, ControlStatus::kOk);
  EXPECT_NEAR(out.command.a, expected(0), 1e-9);
  EXPECT_NEAR(out.command.b, expected(1), 1e-9);
  EXPECT_EQ(out.command.mode, Command::Mode::kVelocity);
}

TEST(FirstOrderLaw, ClosedLoopConvergesForBothVariantsWithAStraightLeader) {
  // Perfect sensing and exact kinematics of the test's own; leader at 0.1 m/s.
  for (FirstOrderVariant variant : {FirstOrderVariant::kPublished, FirstOrderVariant::kLyapunov}) {
    const double d = 0.05, dt = 1e-3;
    FirstOrderGains gains;
    gains.lambda = {2.0, 2.0};
    const Eigen::Vector2d q_d{0.5, 2 * kPi / 3};
    auto law = MakeFirstOrderLaw(FormationKind::kLPsi, variant, gains, q_d, d);
    ControllerState state = law->InitialState();
    Pose2 leader{0, 0, 0}, follower{-0.3, 0.3, 0.2};
    double v = 0, w = 0;
    for (int k = 0; k <= 20000; ++k) {
      const double t = k * dt;
      const Pose2 c = ReferencePoint(follower, d);
      TargetObservation o;
      o.status = SampleStatus::kOk;
      o.range = std::hypot(leader.x - c.x, leader.y - c.y);
      o.bearing = WrapAngle(std::atan2(leader.y - c.y, leader.x - c.x) - follower.theta);
      o.rel_heading = WrapAngle(leader.theta - follower.theta);
      const ControlOutput out = law->Update(InputWith(t, {o}), state);
      v = out.command.a;
      w = out.command.b;
      leader.x += 0.1 * dt;
      follower = {follower.x + v * std::cos(follower.theta) * dt, follower.y + v * std::sin(follower.theta) * dt,
                  follower.theta + w * dt};
    }
    const LPsiGeometry g = LPsiFromPoses(leader, follower, d);
    EXPECT_NEAR(g.l, q_d(0), 1e-3) << "variant " << static_cast<int>(variant);
    EXPECT_NEAR(WrapAngle(g.psi - q_d(1)), 0.0, 1e-3) << "variant " << static_cast<int>(variant);
  }
}

TEST(FirstOrderLaw, HoldsTheLastCommandWithoutAFreshUsableSample) {
  auto law = MakeFirstOrderLaw(FormationKind::kLPsi, FirstOrderVariant::kLyapunov, FirstOrderGains{},
                               Eigen::Vector2d{0.5, 2.0}, 0.05);
  ControllerState state = law->InitialState();
  const ControlOutput first = law->Update(InputWith(0.0, {LeaderAt(0.8, 1.5, 2.0)}), state);
  ASSERT_EQ(first.status, ControlStatus::kOk);

  ControlInput dropped = InputWith(0.01, {LeaderAt(0.8, 1.5, 2.0)});
  dropped.measurement.targets[0].status = SampleStatus::kDropout;
  const ControlOutput held = law->Update(dropped, state);
  EXPECT_EQ(held.status, ControlStatus::kHoldNoSample);
  EXPECT_EQ(held.command.a, first.command.a);
  EXPECT_EQ(held.command.b, first.command.b);

  ControlInput stale = InputWith(0.02, {LeaderAt(0.3, 1.0, 1.0)});
  stale.measurement.fresh = false;
  const ControlOutput stale_out = law->Update(stale, state);
  EXPECT_EQ(stale_out.status, ControlStatus::kHold);
  EXPECT_EQ(stale_out.command.a, first.command.a);

  // Not fresh, and the newest sample was unusable, or none has arrived
  // yet (a latency longer than the time so far): hold_no_sample, not hold.
  ControlInput stale_dropout = dropped;
  stale_dropout.measurement.fresh = false;
  EXPECT_EQ(law->Update(stale_dropout, state).status, ControlStatus::kHoldNoSample);
  ControlInput nothing_yet;
  nothing_yet.t = 0.03;
  nothing_yet.measurement.num_targets = 1;  // targets[0].status: none
  EXPECT_EQ(law->Update(nothing_yet, state).status, ControlStatus::kHoldNoSample);
}

TEST(FirstOrderLaw, NonFiniteOutputsAreNeverOk) {
  auto law = MakeFirstOrderLaw(FormationKind::kLPsi, FirstOrderVariant::kLyapunov, FirstOrderGains{},
                               Eigen::Vector2d{0.5, 2.0}, 0.05);
  ControllerState state = law->InitialState();
  const ControlOutput out =
      law->Update(InputWith(0.0, {LeaderAt(std::numeric_limits<double>::quiet_NaN(), 1.5, 2.0)}), state);
  EXPECT_EQ(out.status, ControlStatus::kNonFinite);
}

TEST(FirstOrderLaw, StopsBelowTheMinimumRange) {
  FirstOrderGains gains;
  gains.min_range = 0.05;
  auto law = MakeFirstOrderLaw(FormationKind::kLPsi, FirstOrderVariant::kLyapunov, gains, Eigen::Vector2d{0.5, 2.0},
                               0.05);
  ControllerState state = law->InitialState();
  const ControlOutput out = law->Update(InputWith(0.0, {LeaderAt(0.01, 1.0, 1.0)}), state);
  EXPECT_EQ(out.status, ControlStatus::kTooClose);
  EXPECT_EQ(out.command.a, 0.0);
  EXPECT_EQ(out.command.b, 0.0);
}

TEST(FirstOrderLaw, LeaderLeaderNearSingularityUsesABoundedDampedInverse) {
  const double d = 0.05;
  auto law = MakeFirstOrderLaw(FormationKind::kLL, FirstOrderVariant::kLyapunov, FirstOrderGains{},
                               Eigen::Vector2d{0.5, 0.5}, d);
  for (double offset : {0.0, 1e-9, 1e-4, 0.01}) {
    ControllerState state = law->InitialState();
    // Both leaders on one line through C: gamma2 = gamma1 + pi + offset.
    TargetObservation a = LeaderAt(0.6, 0.3, 0.4), b = LeaderAt(0.9, -0.2, 0.4 + kPi + offset);
    const ControlOutput out = law->Update(InputWith(0.0, {a, b}), state);
    EXPECT_EQ(out.status, ControlStatus::kNearSingular) << offset;
    EXPECT_TRUE(std::isfinite(out.command.a) && std::isfinite(out.command.b)) << offset;
    EXPECT_LT(std::abs(out.command.b), 1e3) << offset;
  }
  ControllerState state = law->InitialState();
  const ControlOutput regular =
      law->Update(InputWith(0.0, {LeaderAt(0.6, 0.3, 0.4), LeaderAt(0.9, -0.2, 0.4 + kPi / 2)}), state);
  EXPECT_EQ(regular.status, ControlStatus::kOk);
}

TEST(FirstOrderLaw, RejectsBadGainsNamingTheField) {
  FirstOrderGains gains;
  gains.lambda = {-1.0, 1.0};
  try {
    MakeFirstOrderLaw(FormationKind::kLPsi, FirstOrderVariant::kPublished, gains, Eigen::Vector2d{1, 0}, 0.1);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lambda[0]"), std::string::npos) << e.what();
  }
  gains = FirstOrderGains{};
  gains.adaptation_rate = std::nan("");
  EXPECT_THROW(MakeFirstOrderLaw(FormationKind::kLPsi, FirstOrderVariant::kPublished, gains, Eigen::Vector2d{1, 0}, 0.1),
               std::invalid_argument);
  EXPECT_THROW(MakeFirstOrderLaw(FormationKind::kLPsi, FirstOrderVariant::kPublished, FirstOrderGains{},
                                 Eigen::Vector2d{1, 0}, 0.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace formation
