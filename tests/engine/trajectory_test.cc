#include "formation/engine/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "formation/core/geometry.h"
#include "formation/engine/kinematic_engine.h"

namespace formation {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

BodyState At(const Pose2& pose) { return {pose, 0.0, 0.0}; }

// Follows the trajectory open loop with exact unicycle steps; returns the final pose.
Pose2 Follow(Trajectory& trajectory, Pose2 pose, double dt, int steps) {
  for (int k = 0; k < steps; ++k) {
    const Command command = trajectory.Next(k * dt, dt, At(pose));
    pose = IntegrateUnicycle(pose, command.a, command.b, dt);
  }
  return pose;
}

TEST(ConstantTrajectoryTest, CommandsTheSameSpeedsAlways) {
  auto trajectory = MakeTrajectory(ConstantVelocitySpec{0.7, -0.2});
  for (double t : {0.0, 1.0, 100.0}) {
    const Command command = trajectory->Next(t, 0.01, At({5.0, -3.0, 2.0}));
    EXPECT_EQ(command.mode, Command::Mode::kVelocity);
    EXPECT_EQ(command.a, 0.7);
    EXPECT_EQ(command.b, -0.2);
  }
}

TEST(CircleTrajectoryTest, ClosesItsCircleAfterOnePeriod) {
  for (double radius : {2.0, -1.5}) {
    SCOPED_TRACE("radius=" + std::to_string(radius));
    const double v = 0.5;
    auto trajectory = MakeTrajectory(CircleSpec{v, radius});
    const Pose2 start{1.0, -1.0, 0.4};
    const int steps = 1000;
    const double dt = 2.0 * kPi * std::abs(radius) / v / steps;
    const Pose2 half = Follow(*trajectory, start, dt, steps / 2);
    // Half way round it is one diameter to the left (radius > 0) or right of the start.
    const double side = radius > 0 ? 1.0 : -1.0;
    EXPECT_NEAR(half.x, start.x - side * 2.0 * std::abs(radius) * std::sin(start.theta), 1e-9);
    EXPECT_NEAR(half.y, start.y + side * 2.0 * std::abs(radius) * std::cos(start.theta), 1e-9);
    const Pose2 end = Follow(*trajectory, start, dt, steps);
    EXPECT_NEAR(end.x, start.x, 1e-9);
    EXPECT_NEAR(end.y, start.y, 1e-9);
    EXPECT_NEAR(WrapAngle(end.theta - start.theta), 0.0, 1e-9);
  }
}

// Largest distance, over two wavelengths, between the followed sinusoid and
// y = A sin(2 pi x / lambda) in the axis frame, with x = speed t.
struct SinusoidErrors {
  double across = 0.0;   // |y - A sin(k x)|
  double along = 0.0;    // |x - speed t|
  double heading = 0.0;  // |theta - (axis + atan(y'(x)))|
};

SinusoidErrors FollowSinusoid(double dt) {
  const SinusoidSpec spec{1.2, 0.5, 4.0};
  const double k = 2.0 * kPi / spec.wavelength;
  const double axis = 0.3;
  const Pose2 origin{1.0, -2.0, axis + std::atan(spec.amplitude * k)};
  auto trajectory = MakeTrajectory(spec);
  const int steps = static_cast<int>(std::lround(2.0 * spec.wavelength / spec.speed / dt));
  Pose2 pose = origin;
  SinusoidErrors errors;
  for (int step = 0; step < steps; ++step) {
    const Command command = trajectory->Next(step * dt, dt, At(pose));
    pose = IntegrateUnicycle(pose, command.a, command.b, dt);
    const double t = (step + 1) * dt;
    const double dx = pose.x - origin.x, dy = pose.y - origin.y;
    const double x = std::cos(axis) * dx + std::sin(axis) * dy;
    const double y = -std::sin(axis) * dx + std::cos(axis) * dy;
    errors.across = std::max(errors.across, std::abs(y - spec.amplitude * std::sin(k * x)));
    errors.along = std::max(errors.along, std::abs(x - spec.speed * t));
    const double path_heading = axis + std::atan(spec.amplitude * k * std::cos(k * x));
    errors.heading = std::max(errors.heading, std::abs(WrapAngle(pose.theta - path_heading)));
  }
  return errors;
}

TEST(SinusoidTrajectoryTest, ReproducesTheSineInTheAxisFrame) {
  const SinusoidErrors errors = FollowSinusoid(0.01);
  // Second order: about 9e-5 m and 5e-5 rad at dt = 0.01, against an amplitude of 0.5 m.
  EXPECT_LT(errors.across, 2.5e-4);
  EXPECT_LT(errors.along, 2.5e-4);
  EXPECT_LT(errors.heading, 2.5e-4);
}

TEST(SinusoidTrajectoryTest, ErrorIsSecondOrderInTheStep) {
  const SinusoidErrors coarse = FollowSinusoid(0.02);
  const SinusoidErrors fine = FollowSinusoid(0.01);
  EXPECT_NEAR(coarse.across / fine.across, 4.0, 0.6);
  EXPECT_NEAR(coarse.along / fine.along, 4.0, 0.6);
}

TEST(SinusoidTrajectoryTest, ZeroAmplitudeIsAStraightLine) {
  auto trajectory = MakeTrajectory(SinusoidSpec{0.8, 0.0, 3.0});
  const Command command = trajectory->Next(1.3, 0.01, At({}));
  EXPECT_EQ(command.a, 0.8);
  EXPECT_EQ(command.b, 0.0);
}

PiecewiseSpec ThreePhases() {
  // Speed up and turn for 1 s, slow down for 2 s, then cruise.
  return {0.2, 0.0, {{1.0, 0.5, 0.1}, {2.0, -0.25, 0.0}}};
}

TEST(PiecewiseTrajectoryTest, SpeedsAfterEachSegment) {
  auto trajectory = MakeTrajectory(ThreePhases());
  const auto speeds_at = [&](double t) { return trajectory->Next(t, 0.0, At({})); };
  EXPECT_NEAR(speeds_at(0.0).a, 0.2, 1e-12);
  EXPECT_NEAR(speeds_at(0.5).a, 0.45, 1e-12);
  EXPECT_NEAR(speeds_at(0.5).b, 0.05, 1e-12);
  EXPECT_NEAR(speeds_at(1.0).a, 0.7, 1e-12);
  EXPECT_NEAR(speeds_at(1.0).b, 0.1, 1e-12);
  EXPECT_NEAR(speeds_at(2.0).a, 0.45, 1e-12);
  EXPECT_NEAR(speeds_at(3.0).a, 0.2, 1e-12);
  EXPECT_NEAR(speeds_at(3.0).b, 0.1, 1e-12);
  EXPECT_NEAR(speeds_at(50.0).a, 0.2, 1e-12);
  EXPECT_NEAR(speeds_at(50.0).b, 0.1, 1e-12);
}

TEST(PiecewiseTrajectoryTest, CommandIsTheSpeedAtTheStepMidpoint) {
  auto trajectory = MakeTrajectory(ThreePhases());
  const Command command = trajectory->Next(0.9, 0.2, At({}));
  EXPECT_NEAR(command.a, 0.7, 1e-12);
  EXPECT_NEAR(command.b, 0.1, 1e-12);
}

TEST(PiecewiseTrajectoryTest, DrivesAnEngineThroughTheSegments) {
  auto trajectory = MakeTrajectory(ThreePhases());
  BodySpec body;
  body.name = "leader";
  KinematicEngine engine(0.01, {body});
  const auto run_until = [&](double t_end) {
    while (engine.time() < t_end - 1e-9) {
      engine.ApplyCommand(0, trajectory->Next(engine.time(), engine.time_step(), engine.State(0)));
      engine.Step();
    }
  };
  // The last step of a segment holds its midpoint speed: within a dt / 2 of the end value.
  run_until(1.0);
  EXPECT_NEAR(engine.State(0).v, 0.7, 0.5 * 0.01 * 0.5 + 1e-12);
  EXPECT_NEAR(engine.State(0).w, 0.1, 0.1 * 0.01 * 0.5 + 1e-12);
  run_until(3.0);
  EXPECT_NEAR(engine.State(0).v, 0.2, 0.25 * 0.01 * 0.5 + 1e-12);
  run_until(5.0);
  EXPECT_NEAR(engine.State(0).v, 0.2, 1e-12);
  EXPECT_NEAR(engine.State(0).w, 0.1, 1e-12);
}

WaypointsSpec Square() {
  WaypointsSpec spec;
  spec.points = {{2.0, 0.0, 0.0}, {2.0, 2.0, 0.0}, {0.0, 2.0, 0.0}};
  spec.speed = 0.5;
  spec.tolerance = 0.1;
  return spec;
}

// Drives a rate-limited robot with the trajectory for up to max_time s and
// returns how many points it came within tolerance of, in order (wrapping with loop).
int DriveThroughWaypoints(const WaypointsSpec& spec, Trajectory& trajectory, KinematicEngine& engine,
                          double max_time) {
  int reached = 0;
  while (engine.time() < max_time) {
    const Pose2& target = spec.points[reached % spec.points.size()];
    const Pose2 pose = engine.State(0).pose;
    if (std::hypot(target.x - pose.x, target.y - pose.y) <= spec.tolerance) ++reached;
    if (!spec.loop && reached == static_cast<int>(spec.points.size())) break;
    engine.ApplyCommand(0, trajectory.Next(engine.time(), engine.time_step(), engine.State(0)));
    engine.Step();
  }
  return reached;
}

BodySpec WaypointRobot() {
  BodySpec body;
  body.name = "obstacle";
  body.initial = {0.0, 0.0, 0.5 * kPi};  // facing away from the first point
  body.limits.w_max = 1.5;
  return body;
}

TEST(WaypointsTrajectoryTest, ReachesEachPointInOrderAndStops) {
  const WaypointsSpec spec = Square();
  auto trajectory = MakeTrajectory(spec);
  KinematicEngine engine(0.01, {WaypointRobot()});
  ASSERT_EQ(DriveThroughWaypoints(spec, *trajectory, engine, 60.0), 3);
  // Past the last point it commands a stop.
  for (int k = 0; k < 3000; ++k) {
    engine.ApplyCommand(0, trajectory->Next(engine.time(), engine.time_step(), engine.State(0)));
    engine.Step();
  }
  EXPECT_EQ(engine.State(0).v, 0.0);
  EXPECT_EQ(engine.State(0).w, 0.0);
  const Pose2 end = engine.State(0).pose;
  EXPECT_LE(std::hypot(end.x - 0.0, end.y - 2.0), spec.tolerance);
}

TEST(WaypointsTrajectoryTest, LoopStartsAgainAtTheFirstPoint) {
  WaypointsSpec spec = Square();
  spec.loop = true;
  auto trajectory = MakeTrajectory(spec);
  KinematicEngine engine(0.01, {WaypointRobot()});
  EXPECT_GE(DriveThroughWaypoints(spec, *trajectory, engine, 40.0), 4);
}

TEST(WaypointsTrajectoryTest, TurnsInPlaceWhenFacingAway) {
  auto trajectory = MakeTrajectory(Square());
  // At the origin facing -x, the first point (2, 0) is straight behind.
  const Command command = trajectory->Next(0.0, 0.01, At({0.0, 0.0, kPi}));
  EXPECT_EQ(command.a, 0.0);
  EXPECT_NE(command.b, 0.0);
}

// With loop and every point within tolerance of the body, Next must return
// (a stop) rather than cycle through the points forever.
TEST(WaypointsTrajectoryTest, LoopOnReachedSinglePointReturns) {
  WaypointsSpec spec;
  spec.points = {{1.0, 0.0, 0.0}};
  spec.loop = true;
  auto trajectory = MakeTrajectory(spec);
  const Command command = trajectory->Next(0.0, 0.01, At({1.0, 0.0, 0.0}));
  EXPECT_EQ(command.a, 0.0);
}

// Each bad spec must throw std::invalid_argument whose message contains `field`.
template <typename Spec>
void ExpectRejected(const Spec& spec, const std::string& field) {
  SCOPED_TRACE(field);
  try {
    MakeTrajectory(spec);
    ADD_FAILURE() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(TrajectorySpecTest, BadSpecsThrowNamingTheField) {
  ExpectRejected(ConstantVelocitySpec{kNaN, 0.0}, "v");
  ExpectRejected(ConstantVelocitySpec{0.0, kInf}, "w");
  ExpectRejected(CircleSpec{kInf, 1.0}, "v");
  ExpectRejected(CircleSpec{1.0, 0.0}, "radius");
  ExpectRejected(CircleSpec{1.0, kNaN}, "radius");
  ExpectRejected(SinusoidSpec{kNaN, 1.0, 10.0}, "speed");
  ExpectRejected(SinusoidSpec{1.0, kInf, 10.0}, "amplitude");
  ExpectRejected(SinusoidSpec{1.0, 1.0, 0.0}, "wavelength");
  ExpectRejected(SinusoidSpec{1.0, 1.0, -4.0}, "wavelength");
  ExpectRejected(PiecewiseSpec{kNaN, 0.0, {}}, "v0");
  ExpectRejected(PiecewiseSpec{0.0, 0.0, {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}}}, "segment 1 duration");
  ExpectRejected(PiecewiseSpec{0.0, 0.0, {{-1.0, 0.0, 0.0}}}, "segment 0 duration");
  ExpectRejected(PiecewiseSpec{0.0, 0.0, {{1.0, kNaN, 0.0}}}, "segment 0 a");

  WaypointsSpec no_points;
  ExpectRejected(no_points, "point");
  const auto spoiled = [](auto spoil) {
    WaypointsSpec spec = Square();
    spoil(spec);
    return spec;
  };
  ExpectRejected(spoiled([](WaypointsSpec& s) { s.speed = 0.0; }), "speed");
  ExpectRejected(spoiled([](WaypointsSpec& s) { s.speed = kNaN; }), "speed");
  ExpectRejected(spoiled([](WaypointsSpec& s) { s.heading_gain = -1.0; }), "heading_gain");
  ExpectRejected(spoiled([](WaypointsSpec& s) { s.tolerance = 0.0; }), "tolerance");
}

TEST(TrajectorySpecTest, GoodSpecsAreAccepted) {
  EXPECT_NO_THROW(MakeTrajectory(ConstantVelocitySpec{}));
  EXPECT_NO_THROW(MakeTrajectory(CircleSpec{}));
  EXPECT_NO_THROW(MakeTrajectory(SinusoidSpec{}));
  EXPECT_NO_THROW(MakeTrajectory(PiecewiseSpec{}));
  EXPECT_NO_THROW(MakeTrajectory(Square()));
}

}  // namespace
}  // namespace formation
