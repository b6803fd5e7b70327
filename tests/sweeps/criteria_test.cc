// Pass/fail criteria at every engine step: the band after a time, collision
// by axle-centre separation, divergence by the error's size.
#include "formation/sweeps/criteria.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "formation/worlds/world_file.h"

namespace formation {
namespace {

// A leader standing at the origin; b follows it (l-psi), starting
// `offset` m further than the desired 0.5 m straight behind it.
WorldSpec Pair(double offset, double duration = 4.0) {
  const std::string x = std::to_string(-0.5 - offset - 0.05);  // C = axle + d ahead
  return ParseWorld("duration: " + std::to_string(duration) +
                        "\n"
                        "robots:\n"
                        "  - {name: a, pose: [0, 0, 0]}\n"
                        "  - {name: b, pose: [" + x + ", 0, 0], d: 0.05, sensor: {}}\n"
                        "formation:\n"
                        "  - {follower: b, leader: a, desired: {l: 0.5, psi: pi}, controller: {type: desai, lambda: 2}}\n",
                    "pair.yaml");
}

RunVerdict Judge(const WorldSpec& world, const SweepCriteria& c) {
  Simulation sim(world);
  CriteriaObserver criteria(sim, c);
  sim.Run({&criteria});
  return criteria.Verdict();
}

TEST(Criteria, ConvergingRunPassesAndReportsWhenItSettled) {
  SweepCriteria c;
  c.after = 3.0;
  c.band = {{"l", 0.01}, {"psi", 0.01}};
  const RunVerdict v = Judge(Pair(0.3), c);
  EXPECT_TRUE(v.pass) << v.detail;
  EXPECT_EQ(v.failure, "");
  EXPECT_GT(v.band_settling_time, 0.5);  // 0.3 m at a rate of 2/s takes ~1.5 s into 1 cm
  EXPECT_LT(v.band_settling_time, 3.0);
  ASSERT_EQ(v.max_error_after.size(), 2u);
  EXPECT_EQ(v.max_error_after[0].first, "b.l");
  EXPECT_LT(v.max_error_after[0].second, 0.01);
  EXPECT_NEAR(v.min_separation, 0.55, 1e-3);  // axle centres: 0.5 m + d
}

TEST(Criteria, ErrorOutsideTheBandAfterTheTimeFails) {
  SweepCriteria c;
  c.after = 0.5;
  c.band = {{"l", 0.01}};
  const RunVerdict v = Judge(Pair(0.3), c);
  EXPECT_FALSE(v.pass);
  EXPECT_EQ(v.failure, "band");
  EXPECT_NE(v.detail.find("b.l: max |error| after 0.5 s is"), std::string::npos) << v.detail;
  EXPECT_NEAR(v.failure_time, 0.5, 1e-9);
  // Never inside the band before the end: settling is infinite.
  c.band = {{"l", 1e-9}};
  EXPECT_TRUE(std::isinf(Judge(Pair(0.3), c).band_settling_time));
}

TEST(Criteria, BodiesCloserThanTheMinimumSeparationCollide) {
  SweepCriteria c;
  c.min_separation = 0.2;
  const RunVerdict v = Judge(Pair(-0.4), c);  // b's axle 0.15 m behind a's
  EXPECT_FALSE(v.pass);
  EXPECT_EQ(v.failure, "collision");
  EXPECT_NE(v.detail.find("a and b 0.15 m apart"), std::string::npos) << v.detail;
  EXPECT_DOUBLE_EQ(v.failure_time, 0.0);
}

TEST(Criteria, ErrorAboveTheMaximumDivergesAndTheObserverSaysSoAtOnce) {
  SweepCriteria c;
  c.max_error = 0.1;
  Simulation sim(Pair(0.3));
  CriteriaObserver criteria(sim, c);
  sim.Tick({&criteria});
  EXPECT_TRUE(criteria.diverged());
  const RunVerdict v = criteria.Verdict();
  EXPECT_EQ(v.failure, "diverged");
  EXPECT_NE(v.detail.find("b.l: |error| 0.3 > max_error 0.1 at t = 0 s"), std::string::npos) << v.detail;
}

TEST(Criteria, MinimumSeparationMatchesBruteForceAmongManyBodies) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::string text = "duration: 0.01\nrobots:\n";
  std::vector<std::pair<double, double>> xy;
  for (int i = 0; i < 40; ++i) {
    xy.emplace_back(u(rng), u(rng));
    text += "  - {name: r" + std::to_string(i) + ", pose: [" + std::to_string(xy.back().first) + ", " +
            std::to_string(xy.back().second) + ", 0]}\n";
  }
  double best = 1e9;
  const WorldSpec world = ParseWorld(text, "many.yaml");
  for (std::size_t i = 0; i < world.robots.size(); ++i)
    for (std::size_t j = i + 1; j < world.robots.size(); ++j)
      best = std::min(best, std::hypot(world.robots[i].body.initial.x - world.robots[j].body.initial.x,
                                       world.robots[i].body.initial.y - world.robots[j].body.initial.y));
  EXPECT_DOUBLE_EQ(Judge(world, SweepCriteria{}).min_separation, best);
}

}  // namespace
}  // namespace formation
