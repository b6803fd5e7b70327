// engine: bullet from world files: the shipped Bullet world converges and
// logs wheel slip; physics-only keys and Bullet-only needs are checked.
#include "formation/worlds/bullet_world.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "../robots/descriptions.h"

#include "formation/worlds/engines.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

class BulletWorld : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { RegisterBulletEngine(); }
  static std::string ErrorOf(const std::string& text) {
    try {
      WorldSpec w = ParseWorld(text, "bad.yaml");
      Simulation sim(w);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(BulletWorld, ShippedTurtleBot3FormationConvergesAndLogsSlip) {
  WorldSpec w = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/default.yaml");
  w.duration = 25.0;
  Simulation sim(w);
  CsvLogger logger(sim);
  MetricsObserver metrics(sim);
  sim.Run({&logger, &metrics});
  // The follower robots drove over the wet patch and still hold the formation
  // within 2 cm and 0.05 rad at the end.
  for (const LinkRuntime& link : sim.links()) {
    EXPECT_LT(std::abs(link.primary.error_true(0)), 0.02) << link.spec.follower;
    EXPECT_LT(std::abs(link.primary.error_true(1)), 0.05) << link.spec.follower;
  }
  const std::string header = logger.text().substr(0, logger.text().find('\n'));
  EXPECT_NE(header.find("r2.wheel0.slip_ratio"), std::string::npos);
  EXPECT_NE(header.find("r3.wheel1.lateral_slip"), std::string::npos);
  const nlohmann::json summary = metrics.Summary(sim);
  ASSERT_TRUE(summary.contains("engine_channels"));
  EXPECT_GT(summary["engine_channels"]["r2.wheel0.slip_ratio"]["max_abs"].get<double>(), 0.0);
}

// Skid steers (robots/skid_steer, 10 kg, four wheels) in the default
// formation's shape at twice its size, noisy sensors, across a grass patch:
// the followers hold it within 2 cm and 0.05 rad at 25 s (measured over the
// full 40 s: 2.1 mm and 4.7 mrad for r2, 1.4 mm and 0.7 mm for r3). On the
// old contact solver (world-fixed friction rows, the unicycle's wheel
// speeds) r2 ended 1.14 m off and r3 9 cm.
TEST_F(BulletWorld, ShippedSkidSteerFormationHoldsItsFormation) {
  WorldSpec w = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/bullet/skid_steer_formation.yaml");
  w.duration = 25.0;
  Simulation sim(w);
  sim.Run({});
  for (const LinkRuntime& link : sim.links()) {
    EXPECT_LT(std::abs(link.primary.error_true(0)), 0.02) << link.spec.follower;
    EXPECT_LT(std::abs(link.primary.error_true(1)), link.spec.kind == FormationKind::kLPsi ? 0.05 : 0.02)
        << link.spec.follower;
  }
}

// The paper's twins on Bullet (worlds/paper/twins/*_bullet.yaml) build as
// `formation check` builds them, URDFs and engine included. The twin of
// simulation 1 converges as its kinematic twin
// (sim1_first_order_turtlebot3.yaml) does: from 15 s on within 5 mm and
// 0.01 rad of (0.5 m, 2 pi/3) (measured: 3.3 mm and 4.7 mrad, the kinematic
// twin's figures within 0.01 mm and 0.01 mrad), its wheels clipped on the
// way there.
TEST_F(BulletWorld, PaperTwinsBuildAndTheFirstConvergesOnTheBurgers) {
  const std::string dir = std::string(FORMATION_SOURCE_DIR) + "/worlds/paper/twins/";
  for (const char* name : {"sim2_second_order_bullet", "sim3_leader_obstacle_bullet"}) {
    const WorldSpec w = LoadWorldFile(dir + name + ".yaml");
    EXPECT_EQ(w.engine, "bullet") << name;
    EXPECT_NO_THROW(Simulation{w}) << name;
  }
  class Envelope final : public TickObserver {
   public:
    void Observe(const Simulation& sim) override {
      const LinkRuntime& link = sim.links()[0];
      if (link.saturated) ++saturated_ticks;
      if (sim.time() >= 15.0 - 1e-9) max_error = max_error.cwiseMax(link.primary.error_true.cwiseAbs());
    }
    Eigen::Vector2d max_error = Eigen::Vector2d::Zero();
    long long saturated_ticks = 0;
  } envelope;
  const WorldSpec w = LoadWorldFile(dir + "sim1_first_order_bullet.yaml");
  ASSERT_EQ(w.engine, "bullet");
  Simulation sim(w);
  sim.Run({&envelope});
  EXPECT_LT(envelope.max_error(0), 0.005);
  EXPECT_LT(envelope.max_error(1), 0.01);
  EXPECT_GT(envelope.saturated_ticks, 0);
}

// A skid steer's ICR expansion, or its effective track, from the world
// file (one of them).
TEST_F(BulletWorld, ASkidSteersExpansionComesFromTheWorldFile) {
  const std::string base = R"(engine: bullet
duration: 1
robots:
  - name: a
    urdf: ../../robots/skid_steer/urdf/skid_steer_4wd.urdf
    pose: [0, 0, 0]
)";
  const std::string source = std::string(FORMATION_SOURCE_DIR) + "/worlds/bullet/inline.yaml";
  const WorldSpec chi = ParseWorld(base + "    drive: {icr_expansion: 1.5}\n", source);
  EXPECT_EQ(chi.robots[0].physical->drive.icr_expansion, 1.5);
  const WorldSpec track = ParseWorld(base + "    drive: {effective_track: 0.7}\n", source);
  EXPECT_EQ(track.robots[0].physical->drive.effective_track, 0.7);
  EXPECT_NO_THROW(MakeBulletWorldEngine(track));
  const std::string both = ErrorOf(base + "    drive: {icr_expansion: 1.5, effective_track: 0.7}\n");
  EXPECT_NE(both.find("bad.yaml:7: robots[0].drive.effective_track: give icr_expansion or effective_track, not both"),
            std::string::npos)
      << both;
}

// A follower pushed by a sinusoidal sideways force (peaks above the
// friction's mu m g = 2.9 N) and a torque on Bullet: the same world and seed
// give the same log, byte for byte; the log and the summary carry the
// applied force; the push moves the follower (measured 0.3 m off the
// undisturbed run's end; bound 5 cm).
TEST_F(BulletWorld, ASinusoidalPushIsLoggedAndDeterministic) {
  const std::string world = R"(engine: bullet
duration: 3
control_rate: 100
seed: 5
ground: {friction: 0.3}
robots:
  - name: r1
    urdf: turtlebot3_burger
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 0.1}
  - name: r2
    urdf: turtlebot3_burger
    pose: [-0.45, 0.25, 0]
    d: 0.05
    sensor: {rate: 30, noise: {range: 0.005, bearing: 0.005}, dropout: 0.05}
    disturbance: {force_y_amplitude: 4, torque: 0.02, frequency: 0.5}
formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order}
)";
  auto run = [](const std::string& text, nlohmann::json* summary = nullptr) {
    WorldSpec w = ParseWorld(text, "push.yaml");
    Simulation sim(w);
    CsvLogger logger(sim);
    MetricsObserver metrics(sim);
    sim.Run({&logger, &metrics});
    if (summary) *summary = metrics.Summary(sim);
    return logger.text();
  };
  nlohmann::json summary;
  const std::string log = run(world, &summary);
  EXPECT_EQ(run(world), log);
  const std::string header = log.substr(0, log.find('\n'));
  EXPECT_NE(header.find(",r2.disturbance.force_x,r2.disturbance.force_y,r2.disturbance.torque"), std::string::npos)
      << header;
  EXPECT_EQ(header.find("r1.disturbance"), std::string::npos) << header;
  // 4 sin(pi t) over 3 s peaks at 4 N; the torque is constant.
  const auto& channels = summary["engine_channels"];
  EXPECT_NEAR(channels["r2.disturbance.force_y"]["max_abs"].get<double>(), 4.0, 1e-4);
  EXPECT_NEAR(channels["r2.disturbance.torque"]["max_abs"].get<double>(), 0.02, 1e-15);
  EXPECT_EQ(channels["r2.disturbance.force_x"]["max_abs"].get<double>(), 0.0);
  // Without the push, r2 ends elsewhere.
  std::string calm = world;
  calm.replace(calm.find("    disturbance:"), calm.find("formation:") - calm.find("    disturbance:"), "");
  const std::string calm_log = run(calm);
  auto last_row = [](const std::string& text) {
    const std::string body = text.substr(0, text.size() - 1);
    return body.substr(body.rfind('\n') + 1);
  };
  auto r2_position = [](const std::string& row) {  // t, r1.x..r1.w, r2.x, r2.y
    std::stringstream s(row);
    std::string cell;
    for (int i = 0; i < 7; ++i) std::getline(s, cell, ',');
    const double x = std::stod(cell);
    std::getline(s, cell, ',');
    return Eigen::Vector2d(x, std::stod(cell));
  };
  EXPECT_GT((r2_position(last_row(calm_log)) - r2_position(last_row(log))).norm(), 0.05);
}

TEST_F(BulletWorld, WorldErrorsNameTheFileAndTheProblem) {
  const std::string base = R"(engine: bullet
duration: 1
robots:
  - name: a
    pose: [0, 0, 0]
)";
  EXPECT_NE(ErrorOf(base).find("robots[0].urdf: missing required key"), std::string::npos) << ErrorOf(base);
  const std::string missing = base + "    urdf: no/such/robot.urdf\n";
  EXPECT_NE(ErrorOf(missing).find("robot.urdf"), std::string::npos) << ErrorOf(missing);
  const std::string turning = base + "    urdf: turtlebot3_burger\nobstacles:\n  - {name: o, pose: [1, 0, 0], radius: 0.1, "
                                     "trajectory: {type: circle, v: 0.1, radius: 1}}\n";
  EXPECT_NE(ErrorOf(turning).find("constant speed"), std::string::npos) << ErrorOf(turning);
  const std::string speed_push = base + "    urdf: turtlebot3_burger\n    disturbance: {force_y: 1, w: 0.2}\n";
  EXPECT_NE(ErrorOf(speed_push).find("bad.yaml:7: robots[0].disturbance.w: a speed term is not available on engine: "
                                     "bullet"),
            std::string::npos)
      << ErrorOf(speed_push);
  EXPECT_NE(ErrorOf(speed_push).find("push the robot with force_x, force_y, torque"), std::string::npos);
  const std::string accel_push = base + "    urdf: turtlebot3_burger\n    disturbance: {alpha: 0.5}\n";
  EXPECT_NE(ErrorOf(accel_push).find("bad.yaml:7: robots[0].disturbance.alpha: an acceleration term is not available "
                                     "on engine: bullet"),
            std::string::npos)
      << ErrorOf(accel_push);
  const std::string nan_push = base + "    urdf: turtlebot3_burger\n    disturbance: {torque: .nan}\n";
  EXPECT_NE(ErrorOf(nan_push).find("torque"), std::string::npos) << ErrorOf(nan_push);
  const std::string kinematic_ground = "duration: 1\nground: {friction: 0.5}\nrobots: [{name: a, pose: [0, 0, 0]}]\n";
  const std::string message = ErrorOf(kinematic_ground);
  EXPECT_NE(message.find("bad.yaml:2:"), std::string::npos) << message;
  EXPECT_NE(message.find("only with engine: bullet"), std::string::npos) << message;
}


// A follower pushed sideways hard on a grippy ground rolls over: the run
// stops there as tipped_over, with the robot and its tilt named, and the
// channels and states it logged are finite.
TEST_F(BulletWorld, ARobotThatTipsOverStopsTheRun) {
  const std::string text = R"(engine: bullet
control_rate: 100
duration: 3
ground: {friction: 3}
robots:
  - {name: r1, urdf: turtlebot3_burger, pose: [0, 0, 0], trajectory: {type: constant, v: 0.1}}
  - {name: r2, urdf: turtlebot3_burger, pose: [-0.5, 0, 0], d: 0.05, sensor: {}, disturbance: {force_y: 40}}
formation:
  - {follower: r2, leader: r1, desired: {l: 0.5, psi: pi}, controller: {type: first_order}}
)";
  WorldSpec w = ParseWorld(text, "tip.yaml");
  Simulation sim(w);
  MetricsObserver metrics(sim);
  sim.Run({&metrics});
  EXPECT_EQ(sim.outcome().status, RunStatus::kTippedOver);
  EXPECT_LT(sim.outcome().t, 1.0);
  EXPECT_EQ(sim.outcome().detail.rfind("r2: tilted ", 0), 0u) << sim.outcome().detail;
  EXPECT_GT(sim.engine().Tilt(1), w.metrics.max_tilt);
  EXPECT_LT(sim.engine().Tilt(0), 0.1);  // the leader is still upright
  const nlohmann::json summary = metrics.Summary(sim);
  EXPECT_EQ(summary["status"], "tipped_over");
  EXPECT_DOUBLE_EQ(summary["stopped_at"].get<double>(), sim.outcome().t);
  // Unpushed, the same world runs to its end upright.
  w.robots[1].body.disturbance = {};
  Simulation calm(w);
  calm.Run({});
  EXPECT_EQ(calm.outcome().status, RunStatus::kCompleted);
  EXPECT_LT(calm.engine().Tilt(1), 0.1);
}

// One robot from `d` on Bullet, driven at (v, w) for `duration` s: its
// final state. The world file sits in `dir`; `extra` replaces the
// description's own robot keys when given.
struct Drive {
  BodyState end;
  std::string warnings;  // what the run printed on stderr
};

Drive DriveRobot(const testing::TempDir& dir, const testing::Description& d, double v, double w,
                 double duration = 3.0, const std::string* extra = nullptr) {
  const std::string world = dir.Write("world.yaml", "engine: bullet\nduration: " + std::to_string(duration) +
                                                        "\ncontrol_rate: 100\n" + d.world_top +
                                                        "robots:\n  - name: r\n    urdf: " + d.urdf +
                                                        "\n    pose: [0, 0, 0]\n" + (extra ? *extra : d.world_robot) +
                                                        "    trajectory: {type: constant, v: " + std::to_string(v) +
                                                        ", w: " + std::to_string(w) + "}\n");
  ::testing::internal::CaptureStderr();
  Drive out;
  try {
    WorldSpec spec = LoadWorldFile(world);
    Simulation sim(spec);
    sim.Run({});
    out.end = sim.engine().State(0);
  } catch (...) {
    out.warnings = ::testing::internal::GetCapturedStderr();
    throw;
  }
  out.warnings = ::testing::internal::GetCapturedStderr();
  return out;
}

// The kinds of public descriptions users bring (tests/robots/descriptions.h)
// load from their world keys and drive as commanded: 0.2 m/s straight for
// 3 s ends 0.6 m ahead (within 5 cm, the spin-up included) on its line.
TEST_F(BulletWorld, PublicStyleDescriptionsLoadAndDriveStraight) {
  using Make = testing::Description (*)(const testing::TempDir&);
  for (const auto& [name, make] : {std::pair<const char*, Make>{"skid steer, DAE, inertial link", testing::SkidSteerDae},
                                   {"skid steer, STL collision meshes", testing::SkidSteerStl},
                                   {"two wheels, casters, relative DAE", testing::TwoWheelDae},
                                   {"pioneer-like swivel caster", testing::PioneerLike},
                                   {"primitives only", testing::PrimitiveOnly}}) {
    SCOPED_TRACE(name);
    testing::TempDir dir;
    const testing::Description d = make(dir);
    Drive run;
    ASSERT_NO_THROW(run = DriveRobot(dir, d, 0.2, 0.0)) << name;
    EXPECT_NEAR(run.end.pose.x, 0.6, 0.05);
    EXPECT_NEAR(run.end.pose.y, 0.0, 0.02);
    EXPECT_NEAR(run.end.pose.theta, 0.0, 0.03);
    EXPECT_NEAR(run.end.v, 0.2, 0.01);
  }
}

// The differential drives turn as commanded too: 0.5 rad/s for 3 s.
TEST_F(BulletWorld, PublicStyleDifferentialDrivesTurn) {
  using Make = testing::Description (*)(const testing::TempDir&);
  for (const auto& [name, make] : {std::pair<const char*, Make>{"two wheels", testing::TwoWheelDae},
                                   {"pioneer-like", testing::PioneerLike},
                                   {"primitives only", testing::PrimitiveOnly}}) {
    SCOPED_TRACE(name);
    testing::TempDir dir;
    const Drive run = DriveRobot(dir, make(dir), 0.1, 0.5);
    EXPECT_NEAR(run.end.pose.theta, 1.5, 0.08);
    EXPECT_NEAR(run.end.w, 0.5, 0.05);
  }
}

TEST_F(BulletWorld, APioneerLikeDescriptionWarnsOfItsInertiaAndMissingVisualsAndStillRuns) {
  testing::TempDir dir;
  const testing::Description d = testing::PioneerLike(dir);
  const Drive run = DriveRobot(dir, d, 0.2, 0.0, 0.5);
  EXPECT_NE(run.warnings.find("formation: warning: " + d.urdf + ":3: link 'base_link': implausible inertia: largest "
                              "principal moment 1 kg m^2 for 3.5 kg"),
            std::string::npos)
      << run.warnings;
  EXPECT_NE(run.warnings.find("link 'base_link': visual: mesh 'package://pioneer_like_description/meshes/chassis.stl' "
                              "not found"),
            std::string::npos)
      << run.warnings;
  // Without the world's wheel_effort its wheels have no torque limit: the world key to set.
  const std::string none;
  try {
    DriveRobot(dir, d, 0.2, 0.0, 0.5, &none);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_EQ(std::string(e.what()), d.urdf + ":9: joint 'base_left_hub_joint': wheel joint has no effort limit "
                                              "(<limit effort=...>): set robots[0].drive.wheel_effort in " +
                                              (dir.path() / "world.yaml").string() + ":5 (N m per wheel)");
  }
}

TEST_F(BulletWorld, CastersNamedInTheWorldRollInsteadOfDragging) {
  // The primitive robot's ball is named neither caster nor wheel: as chassis
  // (friction 0.5) it holds the weak motors back; named a caster it rolls.
  testing::TempDir dir;
  const testing::Description d = testing::PrimitiveOnly(dir);
  const Drive rolling = DriveRobot(dir, d, 0.2, 0.0, 2.0);
  const std::string unnamed;
  const Drive dragging = DriveRobot(dir, d, 0.2, 0.0, 2.0, &unnamed);
  EXPECT_NEAR(rolling.end.pose.x, 0.4, 0.05);
  EXPECT_LT(dragging.end.pose.x, 0.5 * rolling.end.pose.x);
  // Named wheels and casters that are not in the URDF: the world key, and what there is.
  const std::string typo = "    drive: {casters: [bal]}\n";
  try {
    DriveRobot(dir, d, 0.2, 0.0, 0.1, &typo);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("world.yaml:8: robots[0].drive.casters: no link named 'bal' (links: chassis, "
                                         "drive_l, drive_r, ball) (in " + d.urdf + ")"),
              std::string::npos)
        << e.what();
  }
  const std::string wheels = "    drive: {left_wheels: [drive_l_joint], right_wheels: [drive_r]}\n";
  try {
    DriveRobot(dir, d, 0.2, 0.0, 0.1, &wheels);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("robots[0].drive.right_wheels: no joint named 'drive_r' (continuous and "
                                         "revolute joints: drive_l_joint, drive_r_joint)"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(BulletWorld, AllowedFoldersLetAUrdfReadMeshesFromAnotherFolder) {
  testing::TempDir dir;
  dir.Write("shared/meshes/wheel.stl", testing::CylinderStl(0.04, 0.02));
  testing::Description d;
  d.urdf = dir.Write("robot/r.urdf",
                     testing::Robot("r", "<link name=\"left_link\">" + testing::Inertial(0.05, 2e-5) +
                                             "<collision><geometry><mesh filename=\"../shared/meshes/wheel.stl\"/>"
                                             "</geometry></collision></link><joint name=\"left_joint\" "
                                             "type=\"continuous\"><parent link=\"base\"/><child link=\"left_link\"/>"
                                             "<origin xyz=\"0 0.1 0.04\"/><axis xyz=\"0 1 0\"/><limit effort=\"2\" "
                                             "velocity=\"20\"/></joint>" +
                                             testing::Wheel("right", 0, -0.1, 0.04, -1) + testing::BallCaster(-0.08)));
  try {
    DriveRobot(dir, d, 0.2, 0.0, 0.1);
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(d.urdf + ":4: link 'left_link': collision: mesh '../shared/meshes/wheel.stl' "
                                         "is " + (dir.path() / "shared/meshes/wheel.stl").string() +
                                         ", outside the folders a URDF may read from (" +
                                         (dir.path() / "robot").string()),
              std::string::npos)
        << e.what();
  }
  d.world_top = "allowed_folders: [shared]\n";
  const Drive run = DriveRobot(dir, d, 0.2, 0.0, 1.0);
  EXPECT_GT(run.end.pose.x, 0.15);
}

}  // namespace
}  // namespace formation
