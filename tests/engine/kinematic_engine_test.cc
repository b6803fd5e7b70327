#include "formation/engine/kinematic_engine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace formation {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// State of a unicycle whose speeds may ramp: (x, y, theta, v, w).
struct UnicycleState {
  double x, y, theta, v, w;
};

UnicycleState Derivative(const UnicycleState& s, double a, double alpha) {
  return {s.v * std::cos(s.theta), s.v * std::sin(s.theta), s.w, a, alpha};
}

UnicycleState Add(const UnicycleState& s, const UnicycleState& ds, double h) {
  return {s.x + h * ds.x, s.y + h * ds.y, s.theta + h * ds.theta, s.v + h * ds.v, s.w + h * ds.w};
}

// Forward Euler on paper eq. 1 with constant speeds.
Pose2 IntegrateEuler(Pose2 pose, double v, double w, double duration, int substeps) {
  const double h = duration / substeps;
  for (int i = 0; i < substeps; ++i) {
    pose.x += h * v * std::cos(pose.theta);
    pose.y += h * v * std::sin(pose.theta);
    pose.theta += h * w;
  }
  return pose;
}

// Classical RK4 on the unicycle with constant accelerations (a, alpha).
UnicycleState IntegrateRk4(UnicycleState s, double a, double alpha, double duration, int substeps) {
  const double h = duration / substeps;
  for (int i = 0; i < substeps; ++i) {
    const UnicycleState k1 = Derivative(s, a, alpha);
    const UnicycleState k2 = Derivative(Add(s, k1, h / 2), a, alpha);
    const UnicycleState k3 = Derivative(Add(s, k2, h / 2), a, alpha);
    const UnicycleState k4 = Derivative(Add(s, k3, h), a, alpha);
    s.x += h / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x);
    s.y += h / 6 * (k1.y + 2 * k2.y + 2 * k3.y + k4.y);
    s.theta += h / 6 * (k1.theta + 2 * k2.theta + 2 * k3.theta + k4.theta);
    s.v += h * a;
    s.w += h * alpha;
  }
  return s;
}

double PositionError(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

double HeadingError(double a, double b) { return std::abs(WrapAngle(a - b)); }

BodySpec Body(const std::string& name, DriveLimits limits = {}, Pose2 initial = {}) {
  BodySpec spec;
  spec.name = name;
  spec.initial = initial;
  spec.limits = limits;
  return spec;
}

struct ArcCase {
  double v, w, theta0;
};

// Arcs of 1 s: left and right turns, backwards, and more than a full turn.
const ArcCase kArcs[] = {{1.0, 1.0, 0.0}, {1.5, -0.7, 2.0}, {-0.8, 0.4, -1.0}, {0.5, 8.0, 3.0}};

TEST(IntegrateUnicycleTest, OneExactStepMatchesFineEuler) {
  // Euler's heading is exact for constant w; its position is a left Riemann
  // sum of v (cos th, sin th), whose error is at most |v| h. So the honest
  // tolerance for h = 1e-5 is ~1e-5, and halving h must halve the error.
  constexpr int kSubsteps = 100000;
  for (const ArcCase& arc : kArcs) {
    SCOPED_TRACE("v=" + std::to_string(arc.v) + " w=" + std::to_string(arc.w));
    const Pose2 start{0.3, -0.2, arc.theta0};
    const Pose2 exact = IntegrateUnicycle(start, arc.v, arc.w, 1.0);
    const Pose2 euler = IntegrateEuler(start, arc.v, arc.w, 1.0, kSubsteps);
    const Pose2 finer_euler = IntegrateEuler(start, arc.v, arc.w, 1.0, 2 * kSubsteps);
    const double error = PositionError(exact, euler);
    const double finer_error = PositionError(exact, finer_euler);
    EXPECT_LT(error, std::abs(arc.v) / kSubsteps);
    EXPECT_NEAR(finer_error / error, 0.5, 0.01);
    EXPECT_LT(HeadingError(exact.theta, euler.theta), 1e-9);
  }
}

TEST(IntegrateUnicycleTest, OneExactStepMatchesRk4To1e9) {
  for (const ArcCase& arc : kArcs) {
    SCOPED_TRACE("v=" + std::to_string(arc.v) + " w=" + std::to_string(arc.w));
    const Pose2 start{0.3, -0.2, arc.theta0};
    const Pose2 exact = IntegrateUnicycle(start, arc.v, arc.w, 1.0);
    const UnicycleState rk4 = IntegrateRk4({start.x, start.y, start.theta, arc.v, arc.w}, 0.0, 0.0, 1.0, 2000);
    EXPECT_LT(PositionError(exact, {rk4.x, rk4.y, 0.0}), 1e-9);
    EXPECT_LT(HeadingError(exact.theta, rk4.theta), 1e-9);
  }
}

TEST(IntegrateUnicycleTest, ArcLandsOnItsCircle) {
  // Left turn from the origin facing +x: centre (0, v/w), quarter turn ends at (r, r).
  const double v = 2.0, w = 0.5, radius = v / w;
  const Pose2 end = IntegrateUnicycle({0.0, 0.0, 0.0}, v, w, 0.5 * kPi / w);
  EXPECT_NEAR(end.x, radius, 1e-12);
  EXPECT_NEAR(end.y, radius, 1e-12);
  EXPECT_NEAR(end.theta, 0.5 * kPi, 1e-12);
}

TEST(IntegrateUnicycleTest, StraightLineWhenTurnRateIsZero) {
  const double theta = 0.7;
  const Pose2 end = IntegrateUnicycle({1.0, 2.0, theta}, 1.5, 0.0, 2.0);
  EXPECT_NEAR(end.x, 1.0 + 3.0 * std::cos(theta), 1e-14);
  EXPECT_NEAR(end.y, 2.0 + 3.0 * std::sin(theta), 1e-14);
  EXPECT_DOUBLE_EQ(end.theta, theta);
}

TEST(IntegrateUnicycleTest, PureRotationWhenSpeedIsZero) {
  const Pose2 end = IntegrateUnicycle({1.0, 2.0, 3.0}, 0.0, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(end.x, 1.0);
  EXPECT_DOUBLE_EQ(end.y, 2.0);
  // 3 + 1 rad wraps to 4 - 2 pi.
  EXPECT_NEAR(end.theta, 4.0 - 2.0 * kPi, 1e-14);
}

TEST(IntegrateUnicycleTest, ContinuousAcrossTheSmallTurnSeries) {
  // The series branch starts at |w dt| = 1e-6; both sides must agree with RK4.
  const double v = 1.0, dt = 0.1;
  for (double turn : {0.5e-6, 0.999e-6, 1.001e-6, 2e-6, -1.001e-6}) {
    SCOPED_TRACE("turn=" + std::to_string(turn));
    const double w = turn / dt;
    const Pose2 exact = IntegrateUnicycle({0.0, 0.0, 0.4}, v, w, dt);
    const UnicycleState rk4 = IntegrateRk4({0.0, 0.0, 0.4, v, w}, 0.0, 0.0, dt, 10);
    EXPECT_LT(PositionError(exact, {rk4.x, rk4.y, 0.0}), 1e-9 * v * dt);
  }
}

TEST(KinematicEngineTest, HoldsInitialSpeedsUntilCommanded) {
  BodySpec spec = Body("leader", {}, {0.0, 0.0, 0.0});
  spec.v0 = 1.0;
  KinematicEngine engine(0.01, {spec});
  for (int i = 0; i < 100; ++i) engine.Step();
  EXPECT_NEAR(engine.time(), 1.0, 1e-12);
  EXPECT_NEAR(engine.State(0).pose.x, 1.0, 1e-12);
  EXPECT_EQ(engine.ReadOdometry(0).v, 1.0);
}

TEST(KinematicEngineTest, VelocityCommandMovesOnTheExactArc) {
  const Pose2 start{0.5, -1.0, 0.3};
  KinematicEngine engine(0.05, {Body("robot", {}, start)});
  engine.ApplyCommand(0, {Command::Mode::kVelocity, 0.8, -0.6});
  Pose2 expected = start;
  for (int i = 0; i < 40; ++i) {
    engine.Step();
    expected = IntegrateUnicycle(expected, 0.8, -0.6, 0.05);
  }
  const BodyState state = engine.State(0);
  EXPECT_NEAR(state.pose.x, expected.x, 1e-12);
  EXPECT_NEAR(state.pose.y, expected.y, 1e-12);
  EXPECT_NEAR(state.pose.theta, expected.theta, 1e-12);
  EXPECT_EQ(state.v, 0.8);
  EXPECT_EQ(state.w, -0.6);
  EXPECT_EQ(engine.ReadOdometry(0).v, 0.8);
  EXPECT_EQ(engine.ReadOdometry(0).w, -0.6);
  EXPECT_FALSE(engine.Saturated(0));
}

TEST(KinematicEngineTest, VelocityLimitsClipCommands) {
  DriveLimits limits;
  limits.v_max = 0.5;
  limits.w_max = 1.0;
  KinematicEngine engine(0.1, {Body("robot", limits)});
  engine.ApplyCommand(0, {Command::Mode::kVelocity, 2.0, -3.0});
  engine.Step();
  EXPECT_EQ(engine.State(0).v, 0.5);
  EXPECT_EQ(engine.State(0).w, -1.0);
  EXPECT_TRUE(engine.Saturated(0));
  // The pose follows the clipped speeds, not the commanded ones.
  const Pose2 expected = IntegrateUnicycle({}, 0.5, -1.0, 0.1);
  EXPECT_NEAR(engine.State(0).pose.x, expected.x, 1e-14);
  EXPECT_NEAR(engine.State(0).pose.y, expected.y, 1e-14);

  engine.ApplyCommand(0, {Command::Mode::kVelocity, -0.4, 0.9});
  engine.Step();
  EXPECT_NEAR(engine.State(0).v, -0.4, 1e-15);
  EXPECT_NEAR(engine.State(0).w, 0.9, 1e-15);
  EXPECT_FALSE(engine.Saturated(0));

  engine.ApplyCommand(0, {Command::Mode::kVelocity, -7.0, 0.0});
  engine.Step();
  EXPECT_EQ(engine.State(0).v, -0.5);
  EXPECT_TRUE(engine.Saturated(0));
}

TEST(KinematicEngineTest, AccelerationLimitsRampVelocityCommands) {
  DriveLimits limits;
  limits.a_max = 2.0;
  limits.alpha_max = 1.0;
  const double dt = 0.01;
  KinematicEngine engine(dt, {Body("robot", limits)});
  engine.ApplyCommand(0, {Command::Mode::kVelocity, 1.0, -2.0});
  // v reaches 1 after 50 steps at 2 m/s^2; w reaches -2 after 200 steps at 1 rad/s^2.
  for (int k = 1; k <= 250; ++k) {
    engine.Step();
    SCOPED_TRACE("step " + std::to_string(k));
    ASSERT_NEAR(engine.State(0).v, std::min(k * 2.0 * dt, 1.0), 1e-12);
    ASSERT_NEAR(engine.State(0).w, -std::min(k * 1.0 * dt, 2.0), 1e-12);
    // At step 200 the remaining gap equals one step's change; rounding decides.
    if (k != 200) {
      ASSERT_EQ(engine.Saturated(0), k < 200);
    }
  }
  // Braking is limited the same way.
  engine.ApplyCommand(0, {Command::Mode::kVelocity, 0.0, 0.0});
  for (int k = 1; k <= 10; ++k) engine.Step();
  EXPECT_NEAR(engine.State(0).v, 1.0 - 10 * 2.0 * dt, 1e-12);
  EXPECT_NEAR(engine.State(0).w, -2.0 + 10 * 1.0 * dt, 1e-12);
  EXPECT_TRUE(engine.Saturated(0));
}

TEST(KinematicEngineTest, ARampedVelocityCommandTravelsLikeTheSameAcceleration) {
  // From rest to 1 m/s with a_max = 1 m/s^2: after 1 s, 0.5 m, whether the
  // robot is commanded the speed (and ramped by the limit) or the acceleration.
  DriveLimits limits;
  limits.a_max = 1.0;
  KinematicEngine by_speed(0.01, {Body("a", limits)});
  KinematicEngine by_acceleration(0.01, {Body("b", limits)});
  by_speed.ApplyCommand(0, {Command::Mode::kVelocity, 1.0, 0.0});
  by_acceleration.ApplyCommand(0, {Command::Mode::kAcceleration, 1.0, 0.0});
  for (int k = 0; k < 100; ++k) {
    by_speed.Step();
    by_acceleration.Step();
  }
  EXPECT_NEAR(by_speed.State(0).pose.x, 0.5, 1e-12);
  EXPECT_NEAR(by_acceleration.State(0).pose.x, 0.5, 1e-12);
  // An unlimited command is taken exactly, not as s.v + (target - s.v).
  KinematicEngine free(0.01, {Body("c")});
  free.ApplyCommand(0, {Command::Mode::kVelocity, 0.9, 0.3});
  free.Step();
  EXPECT_EQ(free.State(0).v, 0.9);
  EXPECT_EQ(free.State(0).w, 0.3);
}

TEST(KinematicEngineTest, AccelerationCommandsIntegrateToVelocities) {
  const double dt = 0.01, a = 0.5, alpha = -0.2;
  KinematicEngine engine(dt, {Body("robot")});
  engine.ApplyCommand(0, {Command::Mode::kAcceleration, a, alpha});
  for (int k = 1; k <= 300; ++k) {
    engine.Step();
    ASSERT_NEAR(engine.State(0).v, a * k * dt, 1e-12) << "step " << k;
    ASSERT_NEAR(engine.State(0).w, alpha * k * dt, 1e-12) << "step " << k;
    ASSERT_FALSE(engine.Saturated(0));
  }
}

TEST(KinematicEngineTest, AccelerationInAStraightLineGivesHalfATSquared) {
  const double dt = 0.01, a = 0.5;
  KinematicEngine engine(dt, {Body("robot", {}, {0.0, 0.0, 0.0})});
  engine.ApplyCommand(0, {Command::Mode::kAcceleration, a, 0.0});
  for (int k = 0; k < 200; ++k) engine.Step();
  EXPECT_NEAR(engine.State(0).pose.x, 0.5 * a * 2.0 * 2.0, 1e-12);
  EXPECT_NEAR(engine.State(0).pose.y, 0.0, 1e-15);
}

// Pose error after 2 s of constant (a, alpha) from (v, w) = (0.3, 0.1), against RK4.
double AccelerationPathError(double dt) {
  const double a = 0.4, alpha = 0.6, duration = 2.0;
  BodySpec spec = Body("robot");
  spec.v0 = 0.3;
  spec.w0 = 0.1;
  KinematicEngine engine(dt, {spec});
  engine.ApplyCommand(0, {Command::Mode::kAcceleration, a, alpha});
  const int steps = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k < steps; ++k) engine.Step();
  const UnicycleState reference = IntegrateRk4({0.0, 0.0, 0.0, 0.3, 0.1}, a, alpha, duration, 4000);
  return PositionError(engine.State(0).pose, {reference.x, reference.y, 0.0});
}

TEST(KinematicEngineTest, AccelerationPathIsSecondOrderAccurate) {
  const double coarse = AccelerationPathError(0.02);
  const double fine = AccelerationPathError(0.01);
  EXPECT_LT(fine, 1e-5);  // ~2e-6 at dt = 0.01
  EXPECT_NEAR(coarse / fine, 4.0, 0.5);
}

TEST(KinematicEngineTest, AccelerationLimitsClipAccelerationCommands) {
  DriveLimits limits;
  limits.a_max = 1.0;
  limits.alpha_max = 0.5;
  limits.v_max = 0.3;
  const double dt = 0.1;
  KinematicEngine engine(dt, {Body("robot", limits)});
  engine.ApplyCommand(0, {Command::Mode::kAcceleration, 10.0, -10.0});
  engine.Step();
  EXPECT_NEAR(engine.State(0).v, 1.0 * dt, 1e-15);
  EXPECT_NEAR(engine.State(0).w, -0.5 * dt, 1e-15);
  EXPECT_TRUE(engine.Saturated(0));

  // A permitted acceleration that would exceed v_max stops at v_max.
  engine.ApplyCommand(0, {Command::Mode::kAcceleration, 0.5, 0.0});
  engine.Step();
  EXPECT_NEAR(engine.State(0).v, 0.15, 1e-15);
  EXPECT_FALSE(engine.Saturated(0));
  for (int k = 0; k < 5; ++k) engine.Step();
  EXPECT_EQ(engine.State(0).v, 0.3);
  EXPECT_TRUE(engine.Saturated(0));
}

TEST(KinematicEngineTest, SaturationIsPerBody) {
  DriveLimits tight;
  tight.v_max = 0.2;
  KinematicEngine engine(0.01, {Body("tight", tight), Body("free")});
  engine.ApplyCommand(0, {Command::Mode::kVelocity, 1.0, 0.0});
  engine.ApplyCommand(1, {Command::Mode::kVelocity, 1.0, 0.0});
  engine.Step();
  EXPECT_TRUE(engine.Saturated(0));
  EXPECT_FALSE(engine.Saturated(1));
  EXPECT_EQ(engine.State(0).v, 0.2);
  EXPECT_EQ(engine.State(1).v, 1.0);
}

TEST(KinematicEngineTest, RejectsBadTimeStep) {
  for (double dt : {0.0, -0.01, kNaN, kInf}) {
    SCOPED_TRACE("dt=" + std::to_string(dt));
    EXPECT_THROW(KinematicEngine(dt, {Body("robot")}), std::invalid_argument);
  }
}

TEST(KinematicEngineTest, RejectsNonPositiveLimitsNamingBodyAndField) {
  struct LimitCase {
    const char* field;
    double DriveLimits::*member;
  };
  const LimitCase cases[] = {{"v_max", &DriveLimits::v_max},
                             {"w_max", &DriveLimits::w_max},
                             {"a_max", &DriveLimits::a_max},
                             {"alpha_max", &DriveLimits::alpha_max}};
  for (const LimitCase& c : cases) {
    for (double bad : {0.0, -1.0, kNaN}) {
      SCOPED_TRACE(std::string(c.field) + "=" + std::to_string(bad));
      DriveLimits limits;
      limits.*c.member = bad;
      try {
        KinematicEngine engine(0.01, {Body("follower_2", limits)});
        ADD_FAILURE() << "expected std::invalid_argument";
      } catch (const std::invalid_argument& e) {
        const std::string message = e.what();
        EXPECT_NE(message.find("follower_2"), std::string::npos) << message;
        EXPECT_NE(message.find(c.field), std::string::npos) << message;
      }
    }
  }
}

TEST(KinematicEngineTest, AcceptsUnlimitedAndPositiveLimits) {
  DriveLimits limits;
  limits.v_max = 0.5;
  EXPECT_NO_THROW(KinematicEngine(0.01, {Body("a"), Body("b", limits)}));
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

TEST(KinematicEngineTest, DisturbanceMovesTheBodyButNotItsOdometry) {
  BodySpec spec = Body("a");
  spec.disturbance.v = 0.05;  // a constant push forward
  spec.disturbance.w = 0.1;
  KinematicEngine engine(0.01, {spec});
  engine.ApplyCommand(0, {Command::Mode::kVelocity, 0.0, 0.0});
  for (int k = 0; k < 100; ++k) engine.Step();
  // Commanded to stand still, it moved as a unicycle at (0.05, 0.1) for 1 s.
  const Pose2 expected = IntegrateUnicycle({}, 0.05, 0.1, 1.0);
  EXPECT_NEAR(engine.State(0).pose.x, expected.x, 1e-9);
  EXPECT_NEAR(engine.State(0).pose.y, expected.y, 1e-9);
  EXPECT_NEAR(engine.State(0).pose.theta, 0.1, 1e-9);
  EXPECT_NEAR(engine.State(0).v, 0.05, 1e-12);  // ground truth includes it
  EXPECT_EQ(engine.ReadOdometry(0).v, 0.0);     // the wheels do not
  // A sinusoidal disturbance averages out over whole periods.
  BodySpec wave = Body("b");
  wave.disturbance.v_amplitude = 0.2;
  wave.disturbance.frequency = 1.0;
  KinematicEngine waving(0.001, {wave});
  waving.ApplyCommand(0, {Command::Mode::kVelocity, 0.0, 0.0});
  for (int k = 0; k < 2000; ++k) waving.Step();
  EXPECT_NEAR(waving.State(0).pose.x, 0.0, 1e-9);
}

// An acceleration disturbance adds to an acceleration command (a body told
// to hold its speed speeds up at a: v = a t, x = a t^2 / 2), and a speed
// command's servo takes it out again: the body holds the commanded speed
// and lags by only a dt t / 2.
TEST(KinematicEngineTest, AccelerationDisturbanceAddsToAccelerationAndIsServoedOutOfSpeed) {
  BodySpec spec = Body("a");
  spec.disturbance.a = 0.2;       // m/s^2
  spec.disturbance.alpha = -0.5;  // rad/s^2
  KinematicEngine pushed(0.001, {spec});
  pushed.ApplyCommand(0, {Command::Mode::kAcceleration, 0.0, 0.0});
  for (int k = 0; k < 1000; ++k) pushed.Step();
  EXPECT_NEAR(pushed.State(0).v, 0.2, 1e-9);
  EXPECT_NEAR(pushed.State(0).w, -0.5, 1e-9);
  EXPECT_NEAR(pushed.State(0).pose.theta, -0.25, 1e-9);  // alpha t^2 / 2

  BodySpec servoed = Body("b");
  servoed.disturbance.a = 0.2;
  KinematicEngine held(0.001, {servoed});
  held.ApplyCommand(0, {Command::Mode::kVelocity, 0.1, 0.0});
  for (int k = 0; k < 1000; ++k) held.Step();
  EXPECT_NEAR(held.State(0).v, 0.1 + 0.2 * 0.001, 1e-12);          // one step's worth, no more
  EXPECT_NEAR(held.State(0).pose.x, 0.1 + 0.5 * 0.2 * 0.001, 1e-9);  // 0.1 m plus a dt t / 2
}

TEST(KinematicEngineTest, ADisturbanceForceIsRejectedNamingTheAlternative) {
  BodySpec spec = Body("a");
  spec.disturbance.force_y = 1.0;
  try {
    KinematicEngine engine(0.01, {spec});
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("body 'a': disturbance: forces and torques need a physics engine"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("v, w, v_amplitude, w_amplitude"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace formation
