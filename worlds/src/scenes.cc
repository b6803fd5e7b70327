#include "formation/worlds/scenes.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "formation/robots/presets.h"

namespace formation {

WorldSpec ChainScene(int num_robots, double duration) {
  if (num_robots < 1)
    throw std::invalid_argument("ChainScene: num_robots: expected a value >= 1, got " + std::to_string(num_robots));
  if (!(duration > 0.0))
    throw std::invalid_argument("ChainScene: duration: expected a value > 0, got " + std::to_string(duration));

  constexpr double kD = 0.05;       // m, sensor offset
  constexpr double kL = 0.5;        // m, desired l
  constexpr double kLeaderV = 0.1;  // m/s
  const double kPsi = 2.0 * std::numbers::pi / 3.0;
  const DrivePreset burger = *FindDrivePreset("turtlebot3_burger");
  DriveLimits limits;
  limits.v_max = burger.v_max;
  limits.w_max = burger.w_max;

  WorldSpec w;
  w.source = "ChainScene(" + std::to_string(num_robots) + ")";
  w.duration = duration;

  RobotSpec leader;
  leader.body.name = "r0";
  leader.body.v0 = kLeaderV;
  leader.body.limits = limits;
  leader.trajectory = ConstantVelocitySpec{kLeaderV, 0.0};
  w.robots.push_back(leader);

  // Gentle gains: an l-psi chain amplifies a follower's error down the chain
  // (with Lambda = diag(1, 1), rounding errors grow ~5x per link). With these
  // a 1000-robot chain holds formation to 2e-5 over 60 s.
  FirstOrderGains gains;
  gains.lambda = {0.1, 0.1};
  gains.adaptation_rate = 0.1;
  // Eq. (17) at q~ = 0 gives u = -gamma_bar: start with the cruise command.
  gains.gamma_bar0 = {-kLeaderV, 0.0};
  const ControllerSpec controller = FirstOrderControllerSpec(FirstOrderVariant::kLyapunov, gains);
  for (int i = 1; i < num_robots; ++i) {
    const Pose2 ahead = w.robots.back().body.initial;
    const double psi = (i % 2 == 1) ? kPsi : -kPsi;
    // C_i = P_{i-1} + l (cos(th + psi), sin(th + psi)); P_i = C_i - d (1, 0).
    RobotSpec r;
    r.body.name = "r" + std::to_string(i);
    r.body.initial = {ahead.x + kL * std::cos(ahead.theta + psi) - kD, ahead.y + kL * std::sin(ahead.theta + psi),
                      0.0};
    r.body.v0 = kLeaderV;
    r.body.limits = limits;
    r.d = kD;
    r.sensor = SensorConfig{};
    w.robots.push_back(r);

    LinkSpec link;
    link.follower = r.body.name;
    link.leaders = {w.robots[i - 1].body.name};
    link.kind = FormationKind::kLPsi;
    link.desired = {kL, psi};
    link.controller = controller;
    w.links.push_back(link);
  }
  return w;
}

WorldSpec PaperSim1Scene() {
  WorldSpec w;
  w.source = "PaperSim1Scene()";
  w.engine = "kinematic";
  w.time_step = 0.001;
  w.duration = 30.0;
  w.log_rate = 100.0;
  w.seed = 1;

  RobotSpec leader;
  leader.body.name = "leader";
  leader.body.initial = {0.0, 0.0, 0.0};
  leader.trajectory = ConstantVelocitySpec{10.0, 0.0};
  w.robots.push_back(leader);

  // C = P_1 + 150 (cos pi/2, sin pi/2) = (0, 150); P = C - d (1, 0).
  RobotSpec follower;
  follower.body.name = "follower";
  follower.body.initial = {-10.0, 150.0, 0.0};
  follower.d = 10.0;
  follower.sensor = SensorConfig{};
  w.robots.push_back(follower);

  FirstOrderGains gains;
  gains.lambda = {10.0, 10.0};
  gains.gamma_bar0 = {0.0, 0.0};
  LinkSpec link;
  link.follower = "follower";
  link.leaders = {"leader"};
  link.kind = FormationKind::kLPsi;
  link.desired = {200.0, 2.0 * std::numbers::pi / 3.0};
  link.controller = FirstOrderControllerSpec(FirstOrderVariant::kPublished, gains);
  w.links.push_back(link);
  return w;
}

}  // namespace formation
