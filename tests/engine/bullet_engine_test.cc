#include "formation/engine/bullet_engine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "formation/core/geometry.h"
#include "formation/engine/kinematic_engine.h"
#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "../robots/test_urdfs.h"

namespace formation {
namespace {

constexpr double kDt = 1e-3;

Command Vel(double v, double w) { return {Command::Mode::kVelocity, v, w}; }

BulletWorldSpec Burgers(std::vector<Pose2> poses) {
  BulletWorldSpec spec;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    std::string name = "r";
    name += std::to_string(i);
    spec.robots.push_back(TurtleBot3RobotSpec(name, poses[i]));
  }
  return spec;
}

void RunFor(BulletEngine& e, double seconds) {
  const long long n = std::llround(seconds / e.time_step());
  for (long long k = 0; k < n; ++k) e.Step();
}

double Distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

// ---- the drive against the unicycle model ---------------------------------

// Largest position and heading errors of a burger already rolling at
// (0.2 m/s, 0.5 rad/s), held for 10 s on mu = 1, against the exact unicycle
// arc from the same pose.
struct ArcError {
  double position = 0.0, heading = 0.0;
};
ArcError HoldTheArc(BulletEngine& e, const Pose2& start) {
  e.ApplyCommand(0, Vel(0.2, 0.5));
  Pose2 ref = start;
  ArcError err;
  for (int k = 0; k < 10000; ++k) {
    e.Step();
    ref = IntegrateUnicycle(ref, 0.2, 0.5, kDt);
    const BodyState s = e.State(0);
    err.position = std::max(err.position, Distance(s.pose, ref));
    err.heading = std::max(err.heading, std::abs(WrapAngle(s.pose.theta - ref.theta)));
  }
  return err;
}

BulletWorldSpec RollingBurger() {
  BulletWorldSpec spec = Burgers({{0.5, -0.2, 0.3}});
  spec.robots[0].body.v0 = 0.2;
  spec.robots[0].body.w0 = 0.5;
  return spec;
}

// Measured with the default settings (4 iterations, contacts warm-started):
// 0.19 mm and 0.07 mrad; bounds: 1 mm and 2 mrad.
TEST(BulletEngine, FollowsTheUnicycleModelOnHighFriction) {
  const BulletWorldSpec spec = RollingBurger();
  BulletEngine e(spec);
  const ArcError err = HoldTheArc(e, spec.robots[0].body.initial);
  EXPECT_LT(err.position, 1e-3);
  EXPECT_LT(err.heading, 2e-3);
  const BodyState s = e.State(0);
  EXPECT_NEAR(s.v, 0.2, 2e-3);  // 1 %
  EXPECT_NEAR(s.w, 0.5, 5e-3);
  const Odometry odo = e.ReadOdometry(0);
  EXPECT_NEAR(odo.v, 0.2, 2e-3);
  EXPECT_NEAR(odo.w, 0.5, 5e-3);
}

// Warm starting the friction is what lets 4 iterations be accurate: each
// step a turning robot leans on its wheels' friction as much as the last,
// and from zero 4 iterations do not rebuild it (measured: 0.19 mm and
// 0.07 mrad warm, 1.97 mm and 4.1 mrad cold, which is Bullet's default).
TEST(BulletEngine, WarmStartedContactsKeepFewIterationsOnTheArc) {
  BulletWorldSpec spec = RollingBurger();
  spec.solver_iterations = 4;
  spec.warm_start_contacts = true;
  BulletEngine warm(spec);
  const ArcError w = HoldTheArc(warm, spec.robots[0].body.initial);
  spec.warm_start_contacts = false;
  BulletEngine cold(spec);
  const ArcError c = HoldTheArc(cold, spec.robots[0].body.initial);
  EXPECT_LT(w.position, 0.5e-3);
  EXPECT_LT(w.heading, 1e-3);
  EXPECT_GT(c.position, 2.0 * w.position);
  EXPECT_GT(c.heading, 2.0 * w.heading);
}

// From rest the robot needs a few tens of milliseconds to reach the
// commanded speeds (friction-limited acceleration) and then tracks them:
// measured 6 mm and 15 mrad behind the ideal unicycle after 10 s (all of it
// from the start-up); bounds: 2 cm and 30 mrad.
TEST(BulletEngine, FromRestLagsTheUnicycleOnlyByItsStartUp) {
  BulletEngine e(Burgers({{0, 0, 0}}));
  e.ApplyCommand(0, Vel(0.2, 0.5));
  Pose2 ref;
  for (int k = 0; k < 10000; ++k) {
    e.Step();
    ref = IntegrateUnicycle(ref, 0.2, 0.5, kDt);
  }
  EXPECT_LT(Distance(e.State(0).pose, ref), 0.02);
  EXPECT_LT(std::abs(WrapAngle(e.State(0).pose.theta - ref.theta)), 0.03);
}

// (0, 1 rad/s) for 3 s: the axle centre stays put (measured 0.2 mm, bound
// 3 mm) and the yaw rate matches (measured within 0.1 %, bound 2 %).
TEST(BulletEngine, TurnsInPlace) {
  BulletEngine e(Burgers({{1.0, 2.0, 0.0}}));
  e.ApplyCommand(0, Vel(0.0, 1.0));
  double max_offset = 0.0;
  for (int k = 0; k < 3000; ++k) {
    e.Step();
    max_offset = std::max(max_offset, Distance(e.State(0).pose, {1.0, 2.0, 0.0}));
  }
  EXPECT_LT(max_offset, 3e-3);
  EXPECT_NEAR(e.State(0).w, 1.0, 0.02);
  EXPECT_NEAR(e.State(0).v, 0.0, 1e-3);
  // About 3 rad turned, less the start-up lag (measured 2 mrad).
  EXPECT_NEAR(WrapAngle(e.State(0).pose.theta - 3.0), 0.0, 0.02);
}

// Driven, then commanded to stop: after a 0.5 s braking window, the next 3 s
// move the axle centre by less than 0.5 mm and the heading by less than
// 1 mrad (measured: micrometres); the encoders read zero.
TEST(BulletEngine, DoesNotCreepWhenStopped) {
  BulletEngine e(Burgers({{0, 0, 0}}));
  e.ApplyCommand(0, Vel(0.2, 0.3));
  RunFor(e, 1.0);
  e.ApplyCommand(0, Vel(0.0, 0.0));
  RunFor(e, 0.5);
  const Pose2 stopped = e.State(0).pose;
  RunFor(e, 3.0);
  EXPECT_LT(Distance(e.State(0).pose, stopped), 5e-4);
  EXPECT_LT(std::abs(WrapAngle(e.State(0).pose.theta - stopped.theta)), 1e-3);
  EXPECT_NEAR(e.ReadOdometry(0).v, 0.0, 1e-4);
  EXPECT_NEAR(e.State(0).v, 0.0, 1e-4);
}

// Two burgers side by side, one on a patch with mu = 0.05, the other on the
// default mu = 1, both given a step to 0.22 m/s. The motors spin the wheels
// up in milliseconds; on mu = 0.05 the body can accelerate at most at
// mu g = 0.49 m/s^2, so over 0.05..0.25 s the wheels slip: slip ratio
// (rim - ground) / rim measured ~0.6, bound > 0.3. On mu = 1 the same
// window shows rolling: measured < 0.01, bound < 0.05.
TEST(BulletEngine, WheelsSlipOnALowFrictionPatch) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}, {0, 2, 0}});
  FrictionPatch ice;
  ice.name = "ice";
  ice.x_min = -1.0;
  ice.x_max = 1.0;
  ice.y_min = -0.5;
  ice.y_max = 0.5;
  ice.surface.friction = 0.05;
  spec.ground.patches.push_back(ice);
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(0.22, 0.0));
  e.ApplyCommand(1, Vel(0.22, 0.0));
  RunFor(e, 0.05);
  double ice_ratio = 0.0, grip_ratio = 0.0, odo_minus_truth = 0.0;
  int samples = 0;
  for (int k = 0; k < 200; ++k, ++samples) {
    e.Step();
    for (int w = 0; w < e.num_wheels(0); ++w) {
      ice_ratio += e.Slip(0, w).slip_ratio / e.num_wheels(0);
      grip_ratio += std::abs(e.Slip(1, w).slip_ratio) / e.num_wheels(1);
    }
    odo_minus_truth += e.ReadOdometry(0).v - e.State(0).v;
  }
  ice_ratio /= samples;
  grip_ratio /= samples;
  EXPECT_GT(ice_ratio, 0.3);
  EXPECT_LT(grip_ratio, 0.05);
  // The encoders report the spinning wheels, not the ground speed.
  EXPECT_GT(odo_minus_truth / samples, 0.05);
  // The slip is longitudinal: the wheels do not slide sideways.
  EXPECT_LT(std::abs(e.Slip(0, 0).lateral_speed), 0.01);
  // Commanded and measured rim speeds agree (the motor is strong enough).
  EXPECT_NEAR(e.Slip(0, 0).rim_speed, e.Slip(0, 0).commanded_rim_speed, 1e-3);
  EXPECT_NEAR(e.Slip(0, 0).commanded_rim_speed, 0.22, 1e-12);
}

// Head-on at 0.2 m/s from 0.6 m apart for 3 s: without contact they would
// meet at 1.5 s and end swapped, 0.6 m apart. Their fronts are 38 mm ahead
// of the axle (chassis box and lidar), so their axle centres cannot come
// closer than ~76 mm; bound 60 mm, and they never swap sides.
TEST(BulletEngine, TwoRobotsDrivenIntoEachOtherCollide) {
  BulletEngine e(Burgers({{-0.3, 0, 0}, {0.3, 0, std::numbers::pi}}));
  e.ApplyCommand(0, Vel(0.2, 0.0));
  e.ApplyCommand(1, Vel(0.2, 0.0));
  double closest = 1.0;
  for (int k = 0; k < 3000; ++k) {
    e.Step();
    closest = std::min(closest, Distance(e.State(0).pose, e.State(1).pose));
    ASSERT_LT(e.State(0).pose.x, e.State(1).pose.x) << "passed through at t = " << e.time();
  }
  EXPECT_GT(closest, 0.06);
  EXPECT_LT(closest, 0.1);  // and they did touch
}

// ---- obstacles, bumps, payload ----------------------------------------------

// A static box across the path stops a robot driving at it for 4 s.
TEST(BulletEngine, StaticObstaclesStopRobots) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}});
  ObstacleSpec wall;
  wall.name = "wall";
  wall.size = {0.1, 1.0, 0.3};
  wall.pose = {0.5, 0.0, 0.0};
  spec.obstacles.push_back(wall);
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(0.2, 0.0));
  RunFor(e, 4.0);
  // The wall's face is at x = 0.45; the robot's front is 38 mm ahead of its axle.
  EXPECT_LT(e.State(0).pose.x, 0.45 - 0.03);
  EXPECT_GT(e.State(0).pose.x, 0.3);
}

// A kinematic box moving at +0.2 m/s keeps its velocity and shoves a
// standing robot ahead of it.
TEST(BulletEngine, MovingObstaclesMoveAtTheirVelocityAndPushRobots) {
  BulletWorldSpec spec = Burgers({{0.3, 0, std::numbers::pi / 2}});
  ObstacleSpec box;
  box.name = "box";
  box.size = {0.2, 0.4, 0.2};
  box.pose = {-0.2, 0.0, 0.0};
  box.velocity = {0.2, 0.0};
  spec.obstacles.push_back(box);
  BulletEngine e(spec);
  ASSERT_EQ(e.num_obstacles(), 1);
  RunFor(e, 3.0);
  EXPECT_NEAR(e.Obstacle(0).pose.x, -0.2 + 0.2 * 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(e.Obstacle(0).vx, 0.2);
  // Contact at ~1.25 s (box face at x = -0.1 + 0.2 t meets the robot's side
  // at x = 0.3 - 0.09): pushed ~0.35 m by t = 3 s.
  EXPECT_GT(e.State(0).pose.x, 0.5);
}

// A 1 cm ramp bump (5 cm ramps, 10 cm top) across the path: the robot
// climbs it (its base rises by about the bump's height) and crosses it.
TEST(BulletEngine, RobotsDriveOverBumps) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}});
  BumpSpec bump;
  bump.name = "bump";
  bump.pose = {0.4, 0.0, 0.0};
  bump.length = 0.1;
  bump.width = 1.0;
  bump.height = 0.01;
  bump.ramp_length = 0.05;
  spec.bumps.push_back(bump);
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(0.2, 0.0));
  double top = 0.0;
  for (int k = 0; k < 5000; ++k) {
    e.Step();
    top = std::max(top, e.RootPose(0).position.z());
  }
  EXPECT_GT(top, 0.006);
  EXPECT_LT(top, 0.02);
  EXPECT_GT(e.State(0).pose.x, 0.7);                // past the bump (ends at x = 0.5)
  EXPECT_LT(std::abs(e.State(0).pose.y), 0.02);     // and still on course
  EXPECT_LT(e.RootPose(0).position.z(), 0.002);     // back on the ground
}

// Rolling and spinning friction come from the patch under the wheels. With
// weak motors (0.01 and 0.05 N m), a patch with rolling friction 0.01 m
// (resisting ~0.04 N m per wheel at ~4 N load) holds a robot that drives
// freely beside it (measured 0.165 m in 1 s), and spinning friction 0.05 m
// stops a turn in place that succeeds off the patch (measured 0.99 rad).
TEST(BulletEngine, RollingAndSpinningFrictionComeFromThePatch) {
  for (const bool spinning : {false, true}) {
    BulletWorldSpec spec = Burgers({{0, 0, 0}, {0, 1, 0}});
    for (BulletRobotSpec& r : spec.robots) r.drive.wheel_effort = spinning ? 0.05 : 0.01;
    FrictionPatch p;
    p.x_min = p.y_min = -0.5;
    p.x_max = p.y_max = 0.5;
    (spinning ? p.surface.spinning_friction : p.surface.rolling_friction) = spinning ? 0.05 : 0.01;
    spec.ground.patches.push_back(p);
    BulletEngine e(spec);
    const Command c = spinning ? Vel(0.0, 1.0) : Vel(0.2, 0.0);
    e.ApplyCommand(0, c);
    e.ApplyCommand(1, c);
    RunFor(e, 1.0);
    if (spinning) {
      EXPECT_LT(std::abs(e.State(0).pose.theta), 0.05);
      EXPECT_GT(e.State(1).pose.theta, 0.9);
    } else {
      EXPECT_LT(e.State(0).pose.x, 0.01);
      EXPECT_GT(e.State(1).pose.x, 0.15);
    }
  }
}

// A soft ground (contact spring 2e4 N/m per contact point, damped) lets
// the robot sink: the ~10 N weight over its three or four contact points
// gives a few tenths of a millimetre (measured 0.24 mm); rigid ground: none.
TEST(BulletEngine, ContactStiffnessMakesTheGroundSoft) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}, {0, 1, 0}});
  FrictionPatch mud;
  mud.x_min = -0.5;
  mud.x_max = 0.5;
  mud.y_min = -0.5;
  mud.y_max = 0.5;
  mud.surface.contact_stiffness = 2e4;
  mud.surface.contact_damping = 200.0;
  spec.ground.patches.push_back(mud);
  BulletEngine e(spec);
  RunFor(e, 1.0);
  EXPECT_LT(e.RootPose(0).position.z(), -1e-4);
  EXPECT_GT(e.RootPose(0).position.z(), -3e-3);
  EXPECT_GT(e.RootPose(1).position.z(), -5e-5);
}

// Payload: the mass reports it, and a burger carrying 2 kg still drives as
// commanded (measured within 0.5 % of 0.2 m/s).
TEST(BulletEngine, PayloadAddsMassAndTheRobotStillDrives) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}, {0, 1, 0}});
  spec.robots[1].payload_mass = 2.0;
  BulletEngine e(spec);
  EXPECT_NEAR(e.mass(1) - e.mass(0), 2.0, 1e-12);
  EXPECT_NEAR(e.mass(0), e.model(0).total_mass(), 1e-12);
  e.ApplyCommand(1, Vel(0.2, 0.0));
  RunFor(e, 2.0);
  EXPECT_NEAR(e.State(1).v, 0.2, 2e-3);
  EXPECT_NEAR(e.State(1).pose.x, 0.4, 0.01);
}

// ---- disturbance forces -----------------------------------------------------

// One stopped burger (commanded to stand still) on ground of friction mu,
// pushed by `push`.
BulletWorldSpec Pushed(double mu, const Disturbance& push, double heading = 0.0) {
  BulletWorldSpec spec = Burgers({{0, 0, heading}});
  spec.ground.surface.friction = mu;
  spec.robots[0].body.disturbance = push;
  return spec;
}

Eigen::Vector2d Position(const BulletEngine& e) { return {e.State(0).pose.x, e.State(0).pose.y}; }

// Acceleration along `direction` from three positions h apart, from t0 on.
double Acceleration(BulletEngine& e, double t0, double h, const Eigen::Vector2d& direction) {
  RunFor(e, t0 - e.time());
  const Eigen::Vector2d p0 = Position(e);
  RunFor(e, h);
  const Eigen::Vector2d p1 = Position(e);
  RunFor(e, h);
  const Eigen::Vector2d p2 = Position(e);
  return (p2 - 2.0 * p1 + p0).dot(direction) / (h * h);
}

// A constant 2 N to the left on mu = 0.05 (friction can hold at most
// mu m g = 0.49 N): the burger (1.0 kg) slides to its left, with an
// acceleration between (F - mu m g) / m and F / m (measured 1.52 m/s^2;
// bounds 1.51 and 2.0).
// Turned to face +y, the same body-frame force pushes it towards -x. The
// base's centre of mass is 4 mm behind the axle and the caster grips less
// than the wheels, so the robot also yaws a little clockwise (measured
// 0.055 rad after 0.5 s; bound 0.1 rad).
TEST(BulletEngine, ALateralForceOnLowFrictionSlidesTheRobotSideways) {
  Disturbance push;
  push.force_y = 2.0;
  for (const double heading : {0.0, std::numbers::pi / 2}) {
    BulletEngine e(Pushed(0.05, push, heading));
    e.ApplyCommand(0, Vel(0.0, 0.0));
    const double m = e.mass(0), g = e.spec().gravity;
    const Eigen::Vector2d left(-std::sin(heading), std::cos(heading));
    const double a = Acceleration(e, 0.1, 0.2, left);
    EXPECT_GT(a, 0.95 * (2.0 - 0.05 * m * g) / m) << "heading " << heading;
    EXPECT_LT(a, 2.0 / m) << "heading " << heading;
    // Sideways: along the heading less than 5 % of that.
    const Eigen::Vector2d forward(std::cos(heading), std::sin(heading));
    EXPECT_GT(Position(e).dot(left), 0.15) << "heading " << heading;
    EXPECT_LT(std::abs(Position(e).dot(forward)), 0.05 * Position(e).dot(left)) << "heading " << heading;
    EXPECT_LT(std::abs(WrapAngle(e.State(0).pose.theta - heading)), 0.1) << "heading " << heading;
    // The wheels' lateral slip shows it.
    EXPECT_GT(e.Slip(0, 0).lateral_speed, 0.3) << "heading " << heading;
    EXPECT_DOUBLE_EQ(e.AppliedDisturbance(0).force_y, 2.0);
  }
}

// On mu = 1, static friction holds a sideways force well below mu m g (0.3
// of it): the axle centre stays put (measured 0.07 mm over 2 s, bound
// 0.5 mm) and the heading creeps only as the solver lets it (measured
// 9 mrad, bound 20 mrad). 1.5 mu m g slides the burger at between
// (F - mu m g) / m = 4.9 m/s^2 and F / m = 14.7 m/s^2 (measured 5.4 across
// and 5.2 along; along the heading the braked wheels slide).
TEST(BulletEngine, StaticFrictionHoldsASmallForceButNotOneAboveMuMG) {
  BulletEngine probe(Pushed(1.0, {}));
  const double m = probe.mass(0);
  const double limit = 1.0 * m * probe.spec().gravity;  // mu m g, N
  Disturbance small;
  small.force_y = 0.3 * limit;
  BulletEngine held(Pushed(1.0, small));
  held.ApplyCommand(0, Vel(0.0, 0.0));
  RunFor(held, 0.2);
  const Eigen::Vector2d start = Position(held);
  const double heading = held.State(0).pose.theta;
  RunFor(held, 2.0);
  EXPECT_LT((Position(held) - start).norm(), 5e-4);
  EXPECT_LT(std::abs(held.State(0).pose.theta - heading), 0.02);

  for (const bool along : {false, true}) {
    Disturbance large;
    (along ? large.force_x : large.force_y) = 1.5 * limit;
    BulletEngine slides(Pushed(1.0, large));
    slides.ApplyCommand(0, Vel(0.0, 0.0));
    const double a = Acceleration(slides, 0.05, 0.05, along ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1));
    EXPECT_GT(a, 0.9 * (1.5 * limit - limit) / m) << (along ? "along" : "across");
    EXPECT_LT(a, 1.5 * limit / m) << (along ? "along" : "across");
  }
}

// Along the heading it is the wheels' velocity motors that hold a stopped
// robot, not friction: 1 N needs 0.017 N m from each, far below their
// effort limit, so the robot stays put with its wheels still (bounds 0.1 mm
// over 2 s, 0.1 mm/s at the rims). (Solved from zero each step, Bullet's
// motors do not converge in few iterations and let it creep: 2.2 mm/s with
// 10 iterations and no warm start.)
TEST(BulletEngine, APushAlongTheHeadingIsHeldByTheMotors) {
  Disturbance push;
  push.force_x = 1.0;
  BulletEngine e(Pushed(1.0, push));
  e.ApplyCommand(0, Vel(0.0, 0.0));
  RunFor(e, 0.2);
  const Eigen::Vector2d start = Position(e);
  RunFor(e, 2.0);
  EXPECT_LT((Position(e) - start).norm(), 1e-4);
  EXPECT_LT(std::abs(e.Slip(0, 0).rim_speed), 1e-4);
  EXPECT_LT(std::abs(e.Slip(0, 1).rim_speed), 1e-4);
}

// A torque of 0.1 N m about the vertical (friction resists about
// mu m g track / 2 = 0.04 N m) turns a stopped burger on mu = 0.05
// counter-clockwise, the negative torque clockwise, without moving its axle
// centre far.
TEST(BulletEngine, ATorqueTurnsTheRobot) {
  for (const double torque : {0.1, -0.1}) {
    Disturbance d;
    d.torque = torque;
    BulletEngine e(Pushed(0.05, d));
    e.ApplyCommand(0, Vel(0.0, 0.0));
    RunFor(e, 0.3);
    const double sign = torque > 0.0 ? 1.0 : -1.0;
    EXPECT_GT(sign * e.State(0).w, 1.0) << torque;  // measured 4.9 rad/s
    EXPECT_GT(sign * e.State(0).pose.theta, 0.2) << torque;
    EXPECT_LT(Position(e).norm(), 0.01) << torque;
  }
}

// The sinusoidal parts are taken at the middle of each step, and two engines
// from the same spec give the same states, bit for bit.
TEST(BulletEngine, ASinusoidalForceIsAppliedAtMidStepAndIsDeterministic) {
  Disturbance d;
  d.force_x = 0.5;
  d.force_x_amplitude = 1.0;
  d.force_y_amplitude = 3.0;
  d.torque_amplitude = 0.1;
  d.frequency = 2.0;
  BulletWorldSpec spec = Pushed(0.2, d);
  spec.robots[0].body.v0 = 0.1;
  BulletEngine a(spec), b(spec);
  a.ApplyCommand(0, Vel(0.1, 0.2));
  b.ApplyCommand(0, Vel(0.1, 0.2));
  EXPECT_EQ(a.AppliedDisturbance(0).force_y, 0.0);  // nothing applied yet
  for (int k = 0; k < 3000; ++k) {
    a.Step();
    b.Step();
    const double phase = std::sin(2.0 * std::numbers::pi * 2.0 * (k + 0.5) * kDt);
    ASSERT_NEAR(a.AppliedDisturbance(0).force_x, 0.5 + phase, 1e-12);
    ASSERT_NEAR(a.AppliedDisturbance(0).force_y, 3.0 * phase, 1e-12);
    ASSERT_NEAR(a.AppliedDisturbance(0).torque, 0.1 * phase, 1e-12);
  }
  const BodyState sa = a.State(0), sb = b.State(0);
  EXPECT_EQ(sa.pose.x, sb.pose.x);
  EXPECT_EQ(sa.pose.y, sb.pose.y);
  EXPECT_EQ(sa.pose.theta, sb.pose.theta);
  EXPECT_EQ(sa.v, sb.v);
  // It did push: the undisturbed robot ends elsewhere.
  spec.robots[0].body.disturbance = {};
  BulletEngine calm(spec);
  calm.ApplyCommand(0, Vel(0.1, 0.2));
  RunFor(calm, 3.0);
  EXPECT_GT(Distance(calm.State(0).pose, sa.pose), 0.01);
}

// ---- limits, state, models ----------------------------------------------------

TEST(BulletEngine, LimitsClipCommandsAndSaturationIsReported) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}, {0, 1, 0}});
  spec.robots[1].body.limits.a_max = 0.5;
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(1.0, 0.0));  // beyond v_max = 0.22
  e.ApplyCommand(1, Vel(0.2, 0.0));  // ramped at 0.5 m/s^2
  e.Step();
  EXPECT_TRUE(e.Saturated(0));
  EXPECT_TRUE(e.Saturated(1));
  EXPECT_NEAR(e.Reference(0).v, 0.22, 1e-12);
  EXPECT_NEAR(e.Reference(1).v, 0.5 * kDt, 1e-12);
  RunFor(e, 1.0);
  EXPECT_FALSE(e.Saturated(1));  // reached 0.2 after 0.4 s
  EXPECT_NEAR(e.State(0).v, 0.22, 2e-3);
  EXPECT_NEAR(e.State(1).v, 0.2, 2e-3);
  // Acceleration commands integrate into the speed the wheels track.
  e.ApplyCommand(1, {Command::Mode::kAcceleration, -0.1, 0.0});
  RunFor(e, 1.0);
  EXPECT_NEAR(e.Reference(1).v, 0.1, 1e-9);
  EXPECT_NEAR(e.State(1).v, 0.1, 3e-3);
}

TEST(BulletEngine, StateIsTheAxleCentreOnTheGround) {
  BulletWorldSpec spec = Burgers({{1.5, -0.5, 2.0}});
  spec.robots.push_back(TurtleBot3RobotSpec("w", {-1, 1, -1.0}, TurtleBot3Model::kWafflePi));
  BulletEngine e(spec);
  for (int i = 0; i < 2; ++i) {
    const BodyState s = e.State(i);
    EXPECT_NEAR(s.pose.x, spec.robots[i].body.initial.x, 1e-9);
    EXPECT_NEAR(s.pose.y, spec.robots[i].body.initial.y, 1e-9);
    EXPECT_NEAR(s.pose.theta, spec.robots[i].body.initial.theta, 1e-9);
    EXPECT_NEAR(e.RootPose(i).position.z(), 0.0, 1e-6);  // wheels on the ground (to a micrometre)
  }
  EXPECT_NEAR(e.drive(1).track, 0.288, 1e-12);
  // Link poses: the left wheel is 80 mm to the robot's left, 33 mm up.
  const int wheel = e.model(0).FindLink("wheel_left_link");
  const Eigen::Vector3d p = e.LinkPose(0, wheel).position;
  EXPECT_NEAR(p.x(), 1.5 - 0.08 * std::sin(2.0), 1e-6);
  EXPECT_NEAR(p.y(), -0.5 + 0.08 * std::cos(2.0), 1e-6);
  EXPECT_NEAR(p.z(), 0.033, 1e-6);
  // Settles onto its caster within a millimetre, heading unchanged.
  RunFor(e, 0.5);
  EXPECT_LT(Distance(e.State(0).pose, spec.robots[0].body.initial), 1e-3);
  EXPECT_NEAR(e.State(0).pose.theta, 2.0, 1e-3);
}

TEST(BulletEngine, StartsAtTheGivenSpeeds) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}});
  spec.robots[0].body.v0 = 0.15;
  spec.robots[0].body.w0 = -0.4;
  BulletEngine e(spec);
  EXPECT_NEAR(e.State(0).v, 0.15, 1e-9);
  EXPECT_NEAR(e.State(0).w, -0.4, 1e-9);
  EXPECT_NEAR(e.ReadOdometry(0).v, 0.15, 1e-9);
  EXPECT_NEAR(e.ReadOdometry(0).w, -0.4, 1e-9);
}

// A robot from an inline URDF with two wheels per side and axes of both
// signs drives straight and turns.
TEST(BulletEngine, DrivesASkidSteerRobot) {
  BulletWorldSpec spec;
  BulletRobotSpec r;
  r.body.name = "skid";
  r.model = ParseRobotModel(testing::SkidSteerUrdf(), "/tmp");
  spec.robots.push_back(r);
  BulletEngine e(spec);
  EXPECT_EQ(e.num_wheels(0), 4);
  e.ApplyCommand(0, Vel(0.2, 0.0));
  RunFor(e, 2.0);
  EXPECT_NEAR(e.State(0).v, 0.2, 5e-3);
  EXPECT_NEAR(e.State(0).pose.x, 0.4, 0.02);
  EXPECT_NEAR(e.State(0).pose.y, 0.0, 0.01);
  // Its centre of mass is 3 cm behind its centre: turning in place it
  // pivots about its rear axle, whose wheels roll (the drive's estimate:
  // chi = 1), and turns at about the commanded rate (measured 0.93 rad/s for
  // 1 rad/s).
  EXPECT_NEAR(e.drive(0).icr_expansion, 1.0, 1e-6);
  e.ApplyCommand(0, Vel(0.0, 1.0));
  RunFor(e, 1.0);
  EXPECT_NEAR(e.State(0).w, 1.0, 0.15);
  EXPECT_GT(e.State(0).pose.theta, 0.5);
}

// ---- skid steer -------------------------------------------------------------------

std::shared_ptr<const RobotModel> ShippedSkidSteer(const char* file) {
  UrdfOptions o;
  o.load_visual_meshes = false;
  return LoadRobotModel(ShippedRobotsDir() + "/skid_steer/urdf/" + file, o);
}

// The robot of `file` from rest at the origin commanded (v, w) for 3 s,
// then its mean speed and turn rate, true and from its encoders, over 2 s.
struct Turn {
  double v = 0.0, w = 0.0, odometry_w = 0.0, drift = 0.0;  // drift: largest distance from the start, m
};
Turn TurnOf(const char* file, double v, double w, const DriveOverrides& drive = {}, double stiffness = 0.0) {
  BulletWorldSpec spec;
  spec.ground.surface.contact_stiffness = stiffness;
  spec.ground.surface.contact_damping = stiffness > 0.0 ? 1e3 : 0.0;
  BulletRobotSpec r;
  r.body.name = "skid";
  r.model = ShippedSkidSteer(file);
  r.drive = drive;
  r.body.limits.v_max = r.body.limits.w_max = 10.0;
  spec.robots.push_back(r);
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(v, w));
  Turn t;
  for (int k = 0; k < 5000; ++k) {
    e.Step();
    t.drift = std::max(t.drift, Distance(e.State(0).pose, {}));
    if (k < 3000) continue;
    t.v += e.State(0).v / 2000;
    t.w += e.State(0).w / 2000;
    t.odometry_w += e.ReadOdometry(0).w / 2000;
  }
  return t;
}

// The 10 kg 4-wheel base (robots/skid_steer) with its wheel speeds from the
// ICR model, chi = 1.64 estimated from its layout: it turns in place, on a
// circle of 0.8 m and on one of 0.3 m as commanded, and its encoders read
// the true turn rate. Measured: 1.0000 rad/s; 0.5006 rad/s at 0.403 m/s
// (radius 0.805 m); -1.0026 rad/s at 0.297 m/s (radius 0.296 m). Bounds:
// 0.5 % in place, 1 % in rate and 1.5 % in radius on the circles.
TEST(BulletEngine, ASkidSteerTurnsAsCommanded) {
  const Turn spin = TurnOf("skid_steer_4wd.urdf", 0.0, 1.0);
  EXPECT_NEAR(spin.w, 1.0, 5e-3);
  EXPECT_LT(spin.drift, 1e-3);
  EXPECT_NEAR(spin.odometry_w, spin.w, 5e-3);
  for (const auto [v, w] : {std::pair{0.4, 0.5}, std::pair{0.3, -1.0}}) {
    const Turn t = TurnOf("skid_steer_4wd.urdf", v, w);
    EXPECT_NEAR(t.w, w, 0.01 * std::abs(w)) << v << ", " << w;
    EXPECT_NEAR(t.v / t.w, v / w, 0.015 * std::abs(v / w)) << v << ", " << w;
    EXPECT_NEAR(t.odometry_w, t.w, 0.01 * std::abs(w)) << v << ", " << w;
  }
}

// The quasi-static Coulomb model (robots/drive.h, QuasiStaticSpin) against
// the contact solver: rim speeds of the unicycle model (chi forced to 1)
// turn the 4-wheel base in place at 1 / chi of the command with chi = 1.64
// from the model: measured 0.60980 rad/s for 1 / 1.64 = 0.60976. Bound:
// 0.5 %.
TEST(BulletEngine, ASkidSteerSpinsAtTheRateOfTheQuasiStaticCoulombModel) {
  const DriveModel d = FindDrive(*ShippedSkidSteer("skid_steer_4wd.urdf"));
  const SkidSteerSpin model = QuasiStaticSpin(d, StaticWheelLoads(d, 98.1, Eigen::Vector3d::Zero()), 1.0, 1.0);
  DriveOverrides unicycle;
  unicycle.icr_expansion = 1.0;
  const Turn t = TurnOf("skid_steer_4wd.urdf", 0.0, 1.0, unicycle);
  EXPECT_NEAR(t.w, 1.0 / model.icr_expansion, 0.005 / model.icr_expansion);
}

// With 1 N m motors the turn needs more torque than the wheels have (the
// model: 1.23 N m each, not reachable): the base does not turn at all
// (measured 0 rad/s); with its 5 N m it does.
TEST(BulletEngine, ASkidSteerWithWeakMotorsCannotTurnInPlace) {
  DriveOverrides weak;
  weak.wheel_effort = 1.0;
  const DriveModel d = FindDrive(*ShippedSkidSteer("skid_steer_4wd.urdf"), weak);
  EXPECT_FALSE(QuasiStaticSpin(d, StaticWheelLoads(d, 98.1, Eigen::Vector3d::Zero()), 1.0, 1.0).reachable);
  EXPECT_LT(std::abs(TurnOf("skid_steer_4wd.urdf", 0.0, 1.0, weak).w), 0.05);
}

// Six wheels on three axles: on a compliant ground (contact springs, as
// tyres are) the loads are equal and the base turns as commanded with the
// estimate chi = 1.45 (measured 1.0000 rad/s in place; 0.4998 rad/s at
// 0.401 m/s). On rigid ground the three axles' loads are not fixed by
// statics: the solver loads the middle one less and the base turns slower,
// between the estimate and the model with the middle axle unloaded
// (chi = 2; measured 0.79 rad/s for 1 rad/s).
TEST(BulletEngine, ASixWheelSkidSteerTurnsAsCommandedOnACompliantGround) {
  const Turn spin = TurnOf("skid_steer_6wd.urdf", 0.0, 1.0, {}, 1e5);
  EXPECT_NEAR(spin.w, 1.0, 5e-3);
  EXPECT_LT(spin.drift, 1e-3);
  const Turn circle = TurnOf("skid_steer_6wd.urdf", 0.4, 0.5, {}, 1e5);
  EXPECT_NEAR(circle.w, 0.5, 0.005);
  EXPECT_NEAR(circle.v / circle.w, 0.8, 0.012);
  const double chi = FindDrive(*ShippedSkidSteer("skid_steer_6wd.urdf")).icr_expansion;
  const Turn rigid = TurnOf("skid_steer_6wd.urdf", 0.0, 1.0);
  EXPECT_LT(rigid.w, 1.0);
  EXPECT_GT(rigid.w, chi / 2.0);
}

TEST(BulletEngine, DrivesAWheelWithANegativeAxis) {
  BulletWorldSpec spec;
  BulletRobotSpec r;
  r.body.name = "diff";
  r.model = ParseRobotModel(testing::DiffDriveUrdf(), "/tmp");
  spec.robots.push_back(r);
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(0.2, 0.5));
  RunFor(e, 2.0);
  EXPECT_NEAR(e.State(0).v, 0.2, 4e-3);
  EXPECT_NEAR(e.State(0).w, 0.5, 0.02);
  EXPECT_NEAR(e.ReadOdometry(0).w, 0.5, 0.02);
}

// ---- the solver's row setup --------------------------------------------------

// Rows from one inverse mass matrix per robot (the default) against
// Bullet's articulated-body pass per row, in a world with every kind of
// contact: robots on the ground, into each other, into a static wall and
// pushed by a moving box (that contact is Bullet's in both runs), one on a
// patch with rolling friction (Bullet's too), a skid steer with four
// wheels. Both build the friction rows in the same frames (each wheel's,
// each other part's) and solve them the same way, so the rows agree to
// rounding: the runs differ by 3e-12 m at most by 2 s and 4e-11 m by 3 s
// (measured; the old solver's world-fixed rows reached 3e-7 m by 3 s, once
// the robot sliding along the wall started to slip). Bounds: 1e-9 m and
// 1e-8 m.
TEST(BulletEngine, SharedInverseMassBuildsBulletsRowsToRounding) {
  BulletWorldSpec spec = Burgers({{-0.3, 0, 0}, {0.3, 0, std::numbers::pi}, {0, 0.6, 0}, {0, -0.6, 0}, {1, 1, 0}});
  ObstacleSpec wall;
  wall.name = "wall";
  wall.size = {0.1, 1.0, 0.3};
  wall.pose = {0.4, 0.6, 0.0};
  spec.obstacles.push_back(wall);
  ObstacleSpec box;
  box.name = "box";
  box.size = {0.2, 0.4, 0.2};
  box.pose = {-0.4, -0.6, 0.0};
  box.velocity = {0.2, 0.0};
  spec.obstacles.push_back(box);
  FrictionPatch patch;
  patch.x_min = 0.8, patch.x_max = 1.5, patch.y_min = 0.8, patch.y_max = 1.2;
  patch.surface.rolling_friction = 0.002;
  spec.ground.patches.push_back(patch);
  BulletRobotSpec skid;
  skid.body.name = "skid";
  skid.body.initial = {-1, 1, 0};
  skid.model = ParseRobotModel(testing::SkidSteerUrdf(), "/tmp");
  spec.robots.push_back(skid);

  BulletWorldSpec per_row = spec;
  per_row.shared_inverse_mass = false;
  BulletEngine shared_engine(spec), per_row_engine(per_row);
  for (BulletEngine* e : {&shared_engine, &per_row_engine}) {
    e->ApplyCommand(0, Vel(0.2, 0.0));  // into each other
    e->ApplyCommand(1, Vel(0.2, 0.0));
    e->ApplyCommand(2, Vel(0.2, 0.5));  // into the wall
    e->ApplyCommand(3, Vel(0.0, 0.0));  // pushed by the box
    e->ApplyCommand(4, Vel(0.2, 0.0));  // over the patch
    e->ApplyCommand(5, Vel(0.2, 1.0));  // skid steer, turning
  }
  double largest = 0.0;
  for (int k = 0; k < 3000; ++k) {
    shared_engine.Step();
    per_row_engine.Step();
    for (int i = 0; i < shared_engine.num_bodies(); ++i)
      largest = std::max(largest, Distance(shared_engine.State(i).pose, per_row_engine.State(i).pose));
    if (k == 2000) {
      EXPECT_LT(largest, 1e-9) << "by 2 s";
    }
  }
  EXPECT_LT(largest, 1e-8);
  EXPECT_GT(shared_engine.State(3).pose.x, -0.55);  // the scene did what it says: the box reached robot 3
  EXPECT_GT(std::abs(shared_engine.State(5).pose.theta), 0.5);
}

// ---- bad input ------------------------------------------------------------------

std::string InvalidArgument(const BulletWorldSpec& spec) {
  try {
    BulletEngine e(spec);
  } catch (const std::invalid_argument& ex) {
    return ex.what();
  }
  return "";
}

TEST(BulletEngine, BadSpecsNameTheFieldAndTheValue) {
  BulletWorldSpec s = Burgers({{0, 0, 0}});
  s.time_step = 0.0;
  EXPECT_EQ(InvalidArgument(s), "bullet world: time_step = 0: expected a finite value > 0");
  s = Burgers({{0, 0, 0}});
  s.robots[0].payload_mass = -1.0;
  EXPECT_EQ(InvalidArgument(s), "bullet world: robots[0] 'r0': payload_mass = -1: expected a finite value >= 0");
  s = Burgers({{0, 0, 0}});
  s.ground.patches.push_back({"p", 1.0, 0.0, 0.5, 1.0, {}});
  EXPECT_NE(InvalidArgument(s).find("ground.patches[0] 'p': x_max = 0.5: expected a value > x_min = 1"),
            std::string::npos);
  s = Burgers({{0, 0, 0}});
  s.ground.surface.restitution = 2.0;
  EXPECT_NE(InvalidArgument(s).find("ground.surface: restitution = 2"), std::string::npos);
  s = Burgers({{0, 0, 0}});
  s.ground.surface.lateral_friction = -0.1;
  EXPECT_NE(InvalidArgument(s).find("ground.surface: lateral_friction = -0.1: expected a finite value >= 0"),
            std::string::npos)
      << InvalidArgument(s);
  s = Burgers({{0, 0, 0}, {1, 0, 0}});
  s.robots[1].body.name = "r0";
  EXPECT_NE(InvalidArgument(s).find("'r0' is used twice"), std::string::npos);
  s = Burgers({{0, 0, 0}});
  s.robots[0].model = nullptr;
  EXPECT_NE(InvalidArgument(s).find("model: missing"), std::string::npos);
  s = Burgers({{0, 0, 0}});
  s.robots[0].body.disturbance.v = 0.1;
  EXPECT_NE(InvalidArgument(s).find("robots[0] 'r0': body.disturbance: speed and acceleration terms (v, w, a, alpha "
                                    "and their amplitudes) are not supported by the Bullet engine"),
            std::string::npos)
      << InvalidArgument(s);
  EXPECT_NE(InvalidArgument(s).find("push the robot with force_x, force_y, torque"), std::string::npos);
  s = Burgers({{0, 0, 0}});
  s.robots[0].body.disturbance.a = 0.1;
  EXPECT_NE(InvalidArgument(s).find("speed and acceleration terms"), std::string::npos) << InvalidArgument(s);
  s = Burgers({{0, 0, 0}});
  s.robots[0].body.disturbance.force_y = std::nan("");
  EXPECT_EQ(InvalidArgument(s), "bullet world: robots[0] 'r0': body.disturbance.force_y = nan: expected a finite value");
  s = Burgers({{0, 0, 0}});
  s.robots[0].body.disturbance.frequency = -1.0;
  EXPECT_EQ(InvalidArgument(s),
            "bullet world: robots[0] 'r0': body.disturbance.frequency = -1: expected a finite value >= 0");
  s = Burgers({{0, 0, 0}});
  s.solver_iterations = 0;
  EXPECT_NE(InvalidArgument(s).find("solver_iterations = 0"), std::string::npos);
}

TEST(BulletEngine, AWheelWithoutATorqueLimitIsARobotError) {
  BulletWorldSpec spec = Burgers({{0, 0, 0}});
  spec.robots[0].drive = DriveOverrides{};  // the TurtleBot3 URDF has no <limit effort>
  try {
    BulletEngine e(spec);
    FAIL() << "no error";
  } catch (const RobotError& ex) {
    const std::string msg = ex.what();
    EXPECT_NE(msg.find("turtlebot3_burger.urdf"), std::string::npos) << msg;
    EXPECT_NE(msg.find("wheel_left_joint"), std::string::npos) << msg;
    EXPECT_NE(msg.find("DriveOverrides::wheel_effort"), std::string::npos) << msg;
  }
}

TEST(BulletEngine, AMovingLinkWithoutMassIsARobotError) {
  const std::string urdf = testing::Robot(
      "massless", testing::Wheel("left", 0, 0.1, 0.04) + testing::Wheel("right", 0, -0.1, 0.04) +
                      "<link name=\"flap\"><collision><geometry><box size=\"0.01 0.01 0.01\"/></geometry></collision>"
                      "</link><joint name=\"flap_joint\" type=\"revolute\"><parent link=\"base\"/>"
                      "<child link=\"flap\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"1 0 0\"/>"
                      "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>");
  BulletWorldSpec spec;
  BulletRobotSpec r;
  r.body.name = "m";
  r.model = ParseRobotModel(urdf, "/tmp");
  spec.robots.push_back(r);
  try {
    BulletEngine e(spec);
    FAIL() << "no error";
  } catch (const RobotError& ex) {
    EXPECT_NE(std::string(ex.what()).find("link 'flap'"), std::string::npos) << ex.what();
    EXPECT_NE(std::string(ex.what()).find("no <inertial> mass"), std::string::npos) << ex.what();
  }
}

// Collision meshes become convex hulls: a robot whose chassis is a mesh
// box (OBJ, scaled) stands on its wheels and is stopped by a wall.
TEST(BulletEngine, CollisionMeshesAreConvexHulls) {
  testing::TempDir dir;
  dir.Write("meshes/cube.obj", testing::CubeObj());
  const std::string urdf = dir.Write(
      "hull.urdf",
      testing::Robot("hull", testing::Wheel("left", 0, 0.1, 0.04) + testing::Wheel("right", 0, -0.1, 0.04) +
                                 testing::BallCaster(-0.08) +
                                 "<link name=\"shell\">" + testing::Inertial(0.01, 1e-5) +
                                 "<collision><origin xyz=\"-0.05 -0.05 0.03\"/><geometry><mesh "
                                 "filename=\"meshes/cube.obj\" scale=\"0.1 0.1 0.05\"/></geometry></collision></link>"
                                 "<joint name=\"shell_joint\" type=\"fixed\"><parent link=\"base\"/>"
                                 "<child link=\"shell\"/><origin xyz=\"0.1 0 0\"/></joint>"));
  BulletWorldSpec spec;
  BulletRobotSpec r;
  r.body.name = "hull";
  r.model = LoadRobotModel(urdf);
  spec.robots.push_back(r);
  ObstacleSpec wall;
  wall.size = {0.1, 1.0, 0.3};
  wall.pose = {0.6, 0.0, 0.0};
  spec.obstacles.push_back(wall);
  BulletEngine e(spec);
  e.ApplyCommand(0, Vel(0.2, 0.0));
  RunFor(e, 4.0);
  // The hull's front is at x = 0.1 (joint) + 0.05 (cube half) ahead of the
  // axle; the wall's face at 0.55.
  EXPECT_LT(e.State(0).pose.x, 0.55 - 0.14);
  EXPECT_GT(e.State(0).pose.x, 0.3);
}

}  // namespace
}  // namespace formation
