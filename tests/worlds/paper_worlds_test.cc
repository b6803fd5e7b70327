// The shipped worlds do what their files claim: the paper's simulation 1
// converges under both first-order variants, its TurtleBot3-scale twin
// converges inside the burger's limits, and the default scenario converges.
#include <gtest/gtest.h>

#include <cmath>

#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

// The largest |true error| per component after `after` seconds, and the
// largest |command| and |speed| of each follower over the whole run.
class ErrorEnvelope final : public TickObserver {
 public:
  explicit ErrorEnvelope(double after) : after_(after) {}
  void Observe(const Simulation& sim) override {
    max_error.resize(sim.links().size(), Eigen::Vector2d::Zero());
    max_speed.resize(sim.links().size(), Eigen::Vector2d::Zero());
    for (std::size_t i = 0; i < sim.links().size(); ++i) {
      const LinkRuntime& link = sim.links()[i];
      const BodyState s = sim.engine().State(link.follower);
      max_speed[i] = max_speed[i].cwiseMax(Eigen::Vector2d{std::abs(s.v), std::abs(s.w)});
      if (link.saturated) saturated_ticks++;
      if (sim.time() >= after_ - 1e-9) max_error[i] = max_error[i].cwiseMax(link.primary.error_true.cwiseAbs());
      max_adaptive = std::max(max_adaptive, link.primary.state.adaptive.cwiseAbs().maxCoeff());
      if (i == 0 && std::abs(sim.time() - 20.0) < 1e-9) adaptive_at_20 = link.primary.state.adaptive.head<2>();
    }
  }
  std::vector<Eigen::Vector2d> max_error, max_speed;
  double max_adaptive = 0.0;
  Eigen::Vector2d adaptive_at_20 = Eigen::Vector2d::Zero();
  long long saturated_ticks = 0;

 private:
  double after_;
};

WorldSpec Shipped(const std::string& path) { return LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/" + path); }

void SetVariant(WorldSpec& w, FirstOrderVariant variant, const FirstOrderGains& gains) {
  for (LinkSpec& link : w.links) link.controller = FirstOrderControllerSpec(variant, gains);
}

class PaperSim1 : public ::testing::TestWithParam<FirstOrderVariant> {};

TEST_P(PaperSim1, ErrorsEnterTheTwoPercentBandWithinOneSecondAndStay) {
  WorldSpec w = Shipped("worlds/paper/sim1_first_order.yaml");
  FirstOrderGains gains;
  gains.lambda = {10.0, 10.0};
  SetVariant(w, GetParam(), gains);
  Simulation sim(w);
  ErrorEnvelope envelope(1.0);
  sim.Run({&envelope});
  // Initial error (-50, -pi/6): 2 % bands are 1.0 and 0.0105 rad.
  EXPECT_LT(envelope.max_error[0](0), 1.0);
  EXPECT_LT(envelope.max_error[0](1), 0.0105);
  EXPECT_LT(std::abs(sim.links()[0].primary.error_true(0)), 0.01);
  // gamma_bar stays bounded (its transient peak is about 14) and has
  // settled by 20 s: it moves by less than 0.05 over the last 10 s.
  EXPECT_LT(envelope.max_adaptive, 50.0);
  const Eigen::Vector2d gamma_end = sim.links()[0].primary.state.adaptive.head<2>();
  EXPECT_LT((gamma_end - envelope.adaptive_at_20).cwiseAbs().maxCoeff(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Variants, PaperSim1,
                         ::testing::Values(FirstOrderVariant::kPublished, FirstOrderVariant::kLyapunov));

class TurtleBot3Twin : public ::testing::TestWithParam<FirstOrderVariant> {};

TEST_P(TurtleBot3Twin, ConvergesInsideTheBurgersLimits) {
  WorldSpec w = Shipped("worlds/paper/sim1_first_order_turtlebot3.yaml");
  FirstOrderGains gains;
  gains.lambda = {1.0, 1.0};
  SetVariant(w, GetParam(), gains);
  Simulation sim(w);
  ErrorEnvelope envelope(15.0);
  sim.Run({&envelope});
  // After 15 s: within 5 mm and 0.01 rad of the desired (0.5 m, 2 pi/3).
  EXPECT_LT(envelope.max_error[0](0), 0.005);
  EXPECT_LT(envelope.max_error[0](1), 0.01);
  // The limits are real: the follower was clipped, and never exceeded them.
  EXPECT_GT(envelope.saturated_ticks, 0);
  EXPECT_LE(envelope.max_speed[0](0), 0.22 + 1e-12);
  EXPECT_LE(envelope.max_speed[0](1), 2.84 + 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Variants, TurtleBot3Twin,
                         ::testing::Values(FirstOrderVariant::kPublished, FirstOrderVariant::kLyapunov));

TEST(DefaultWorld, ThreeRobotFormationConvergesDespiteSensorNoiseAndDropouts) {
  Simulation sim(Shipped("worlds/default.yaml"));
  ErrorEnvelope envelope(25.0);
  sim.Run({&envelope});
  ASSERT_EQ(sim.links().size(), 2u);
  // After 25 s: l-psi within 1 cm and 0.02 rad; l-l within 1 cm on both distances.
  EXPECT_LT(envelope.max_error[0](0), 0.01);
  EXPECT_LT(envelope.max_error[0](1), 0.02);
  EXPECT_LT(envelope.max_error[1](0), 0.01);
  EXPECT_LT(envelope.max_error[1](1), 0.01);
}

}  // namespace
}  // namespace formation
