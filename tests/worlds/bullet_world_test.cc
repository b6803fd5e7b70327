// engine: bullet from world files: the shipped Bullet world converges and
// logs wheel slip; physics-only keys and Bullet-only needs are checked.
#include "formation/worlds/bullet_world.h"

#include <gtest/gtest.h>

#include <cmath>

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
  WorldSpec w = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/bullet/default_turtlebot3.yaml");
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
  const std::string kinematic_ground = "duration: 1\nground: {friction: 0.5}\nrobots: [{name: a, pose: [0, 0, 0]}]\n";
  const std::string message = ErrorOf(kinematic_ground);
  EXPECT_NE(message.find("bad.yaml:2:"), std::string::npos) << message;
  EXPECT_NE(message.find("only with engine: bullet"), std::string::npos) << message;
}

}  // namespace
}  // namespace formation
