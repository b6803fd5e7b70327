// Scenario tests: the formation pipeline (worlds' Simulation) running on
// the Bullet engine at TurtleBot3 scale.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "formation/controllers/formation_model.h"
#include "formation/core/geometry.h"
#include "formation/engine/bullet_engine.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_spec.h"

namespace formation {
namespace {

// worlds/default_kinematic.yaml in code: three burgers, r1 on a circle (0.1 m/s,
// radius 3 m), r2 keeps (l, psi) = (0.5 m, 2 pi / 3) to r1, r3 keeps
// (l13, l23) = (0.5 m, 0.866 m) to r1 and r2; the first-order law with the
// Lyapunov adaptation and Lambda = diag(1, 1); controllers at 100 Hz on a
// 1 kHz engine. The sensor is ideal unless `noisy`.
WorldSpec DefaultLikeWorld(double duration, bool noisy) {
  WorldSpec w;
  w.source = "DefaultLikeWorld";
  w.time_step = 1e-3;
  w.duration = duration;
  w.control_rate = 100.0;
  w.log_rate = 50.0;
  w.seed = 7;
  DriveLimits limits;
  limits.v_max = 0.22;
  limits.w_max = 2.84;
  DriveLimits follower_limits = limits;
  follower_limits.a_max = 1.0;
  follower_limits.alpha_max = 5.0;
  SensorConfig sensor;
  if (noisy) {
    sensor.rate_hz = 30.0;
    sensor.latency = 0.02;
    sensor.noise_sigma = {0.005, 0.005, 0.01};
    sensor.dropout_probability = 0.02;
  }

  RobotSpec r1;
  r1.body.name = "r1";
  r1.body.limits = limits;
  r1.trajectory = CircleSpec{0.1, 3.0};
  RobotSpec r2;
  r2.body.name = "r2";
  r2.body.initial = {-0.6, 0.3, 0.0};
  r2.body.limits = follower_limits;
  r2.d = 0.05;
  r2.sensor = sensor;
  RobotSpec r3 = r2;
  r3.body.name = "r3";
  r3.body.initial = {-0.5, -0.6, 0.0};
  w.robots = {r1, r2, r3};

  const ControllerSpec law = FirstOrderControllerSpec(FirstOrderVariant::kLyapunov, FirstOrderGains{});
  LinkSpec a;
  a.follower = "r2";
  a.leaders = {"r1"};
  a.kind = FormationKind::kLPsi;
  a.desired = {0.5, 2.0 * std::numbers::pi / 3.0};
  a.controller = law;
  LinkSpec b;
  b.follower = "r3";
  b.leaders = {"r1", "r2"};
  b.kind = FormationKind::kLL;
  b.desired = {0.5, 0.866};
  b.controller = law;
  w.links = {a, b};
  return w;
}

// The same robots as TurtleBot3 burgers on Bullet, in the world's order.
std::unique_ptr<Engine> BulletFor(const WorldSpec& w) {
  BulletWorldSpec spec;
  spec.time_step = w.time_step;
  spec.seed = w.seed;
  for (const RobotSpec& r : w.robots) {
    BulletRobotSpec b = TurtleBot3RobotSpec(r.body.name, r.body.initial);
    b.body = r.body;
    spec.robots.push_back(b);
  }
  return std::make_unique<BulletEngine>(spec);
}

// Ground-truth errors of the two links, from the engine's poses (d = 0.05 m).
class ErrorTrace final : public TickObserver {
 public:
  void Observe(const Simulation& sim) override {
    const Engine& e = sim.engine();
    const Pose2 p1 = e.State(0).pose, p2 = e.State(1).pose, p3 = e.State(2).pose;
    const LPsiGeometry a = LPsiFromPoses(p1, p2, 0.05);
    const LLGeometry b = LLFromPoses(p1, p2, p3, 0.05);
    const Eigen::Vector2d err[2] = {{a.l - 0.5, WrapAngle(a.psi - 2.0 * std::numbers::pi / 3.0)},
                                    {b.l13 - 0.5, b.l23 - 0.866}};
      for (int i = 0; i < 2; ++i) {
      if (sim.tick_index() == 0) initial[i] = err[i].cwiseAbs();
      if (sim.time() >= 12.0) late_max[i] = late_max[i].cwiseMax(err[i].cwiseAbs());
    }
  }
  Eigen::Vector2d initial[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  Eigen::Vector2d late_max[2] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
};

// Both links start off their formation (r2: 0.13 m and 0.55 rad; r3:
// 0.25 m and 0.05 m); with Lambda = 1 the errors decay with a 1 s time
// constant, down to the residual a turning leader leaves (DESIGN.md
// section 4), which the ideal kinematic engine shows too. Measured over the
// last 8 s of 20 s: Bullet 6.5 mm, 10.8 mrad, 13.5 mm, 15.2 mm; kinematic
// the same to within 0.1 mm. Bounds: each below 2 cm (rad), within 2 mm
// (mrad) of the kinematic engine's, and each link's error norm below a fifth
// of its initial one.
TEST(BulletFormation, ThreeRobotFirstOrderFormationConverges) {
  const WorldSpec w = DefaultLikeWorld(20.0, /*noisy=*/false);
  Simulation sim(w, BulletFor(w));
  ErrorTrace bullet;
  sim.Run({&bullet});
  Simulation kin(w);
  ErrorTrace kinematic;
  kin.Run({&kinematic});
  const char* names[2][2] = {{"r2 l", "r2 psi"}, {"r3 l13", "r3 l23"}};
  for (int i = 0; i < 2; ++i) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_LT(bullet.late_max[i](c), 0.02) << names[i][c];
      EXPECT_NEAR(bullet.late_max[i](c), kinematic.late_max[i](c), 0.002) << names[i][c];
    }
    EXPECT_LT(bullet.late_max[i].norm(), 0.2 * bullet.initial[i].norm()) << "link " << i;
  }
}

std::string LogOf(const WorldSpec& w) {
  Simulation sim(w, BulletFor(w));
  CsvLogger logger(sim);
  sim.Run({&logger});
  return logger.text();
}

// The same world and seed give the same log, byte for byte (noisy sensor,
// so the seed matters: another seed gives another log).
TEST(BulletFormation, SameSeedGivesAnIdenticalLog) {
  WorldSpec w = DefaultLikeWorld(3.0, /*noisy=*/true);
  const std::string a = LogOf(w);
  const std::string b = LogOf(w);
  ASSERT_GT(a.size(), 1000u);
  EXPECT_TRUE(a == b);
  w.seed += 1;
  EXPECT_NE(LogOf(w), a);
}

}  // namespace
}  // namespace formation
