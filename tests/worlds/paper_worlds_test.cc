// The shipped worlds do what their files claim: the paper's simulation 1
// converges under both first-order variants, its TurtleBot3-scale twin
// converges inside the burger's limits, the default scenario converges, and
// simulation 3 releases leader-obstacle mode when its target becomes
// infeasible.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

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
  Simulation sim(Shipped("worlds/default_kinematic.yaml"));
  ErrorEnvelope envelope(25.0);
  sim.Run({&envelope});
  ASSERT_EQ(sim.links().size(), 2u);
  // After 25 s: l-psi within 1 cm and 0.02 rad; l-l within 1 cm on both distances.
  EXPECT_LT(envelope.max_error[0](0), 0.01);
  EXPECT_LT(envelope.max_error[0](1), 0.02);
  EXPECT_LT(envelope.max_error[1](0), 0.01);
  EXPECT_LT(envelope.max_error[1](1), 0.01);
}

void SetSecondOrderVariant(WorldSpec& w, SecondOrderVariant variant) {
  for (LinkSpec& link : w.links) {
    link.controller = SecondOrderControllerSpec(variant, link.controller.As<SecondOrderConfig>()->gains);
    if (link.avoid)
      link.avoid->controller = SecondOrderControllerSpec(variant, link.avoid->controller.As<SecondOrderConfig>()->gains);
  }
}

TEST(PaperSim2, MappedSecondOrderLawConvergesOnTheSinusoidalPath) {
  WorldSpec w = Shipped("worlds/paper/sim2_second_order.yaml");
  w.duration = 20.0;
  Simulation sim(w);
  ErrorEnvelope envelope(6.0);
  sim.Run({&envelope});
  // From (-10, -0.05): inside 0.2 (2 %) and 1 mrad by 6 s, and theta_hat bounded.
  EXPECT_LT(envelope.max_error[0](0), 0.2);
  EXPECT_LT(envelope.max_error[0](1), 1e-3);
  EXPECT_LT(std::abs(sim.links()[0].primary.error_true(0)), 1e-3);
  EXPECT_LT(sim.links()[0].primary.state.adaptive.head<3>().maxCoeff(), 100.0);
}

TEST(PaperSim2, PublishedSecondOrderLawDivergesBehindTheLeader) {
  // psi_d = 2 pi / 3: the printed law's loop gain -G K is unstable (see
  // SecondOrderLaw.PrintedLoopGainIsUnstableBehindTheLeader). The error
  // grows past ten times its initial size within 10 s.
  WorldSpec w = Shipped("worlds/paper/sim2_second_order.yaml");
  SetSecondOrderVariant(w, SecondOrderVariant::kPublished);
  w.duration = 10.0;
  Simulation sim(w);
  ErrorEnvelope envelope(0.0);
  sim.Run({&envelope});
  const double initial = std::hypot(10.0, 0.05);
  const Eigen::Vector2d final_error = sim.links()[0].primary.error_true;
  EXPECT_TRUE(!std::isfinite(final_error.norm()) || envelope.max_error[0].norm() > 10.0 * initial);
}

// Mode switches and the avoidance error while avoiding; the follower's
// speed after its release; the leader-obstacle distance at each switch.
class AvoidanceRecorder final : public TickObserver {
 public:
  void Observe(const Simulation& sim) override {
    const LinkRuntime& link = sim.links()[0];
    const double t = sim.time();
    if (link.avoiding() && t >= settle_after) {
      max_avoid_error = max_avoid_error.cwiseMax(link.avoid->error_true.cwiseAbs());
      if (t <= settle_until) max_avoid_error_early = max_avoid_error_early.cwiseMax(link.avoid->error_true.cwiseAbs());
    }
    max_theta = std::max(max_theta, link.avoid->state.adaptive.head<3>().maxCoeff());
    if (link.status == ControlStatus::kNearSingular) ++near_singular_ticks;
    const Pose2 leader = sim.engine().State(link.leaders[0]).pose;
    const Pose2 obstacle = sim.engine().State(link.obstacles[0]).pose;
    const double distance = std::hypot(leader.x - obstacle.x, leader.y - obstacle.y);
    if (link.switches.size() > switches_seen) {
      switches_seen = link.switches.size();
      distance_at_switch.push_back(distance);
    }
    if (link.switches.size() == 2) {
      const BodyState f = sim.engine().State(link.follower);
      v_after = {std::min(v_after.first, f.v), std::max(v_after.second, f.v)};
      max_w_after = std::max(max_w_after, std::abs(f.w));
    }
  }
  double settle_after = 0.0, settle_until = 0.0;
  Eigen::Vector2d max_avoid_error = Eigen::Vector2d::Zero(), max_avoid_error_early = Eigen::Vector2d::Zero();
  double max_theta = 0.0;
  long long near_singular_ticks = 0;
  std::size_t switches_seen = 0;
  std::vector<double> distance_at_switch;  // ground truth |leader - obstacle| at each switch
  std::pair<double, double> v_after{1e300, -1e300};  // the follower's speed after the second switch
  double max_w_after = 0.0;
};

TEST(PaperSim3, ReleasesWhenTheTargetBecomesInfeasibleAndConvergesWhileAvoiding) {
  WorldSpec w = Shipped("worlds/paper/sim3_leader_obstacle.yaml");
  SetSecondOrderVariant(w, SecondOrderVariant::kMapped);
  ASSERT_DOUBLE_EQ(w.links[0].avoid->switching.feasibility_margin, 0.8);
  Simulation sim(w);
  AvoidanceRecorder rec;
  rec.settle_after = 4.33 + 4.0;  // 4 s after the switch (the paper's claim)
  rec.settle_until = 30.0;
  sim.Run({&rec});
  const LinkRuntime& link = sim.links()[0];
  const std::vector<SwitchEvent>& switches = link.switches;
  ASSERT_EQ(switches.size(), 2u);  // in when the obstacle comes within 410, out when the target becomes infeasible
  EXPECT_EQ(switches[0].to, FormationMode::kLeaderObstacle);
  EXPECT_EQ(switches[0].cause, SwitchCause::kTriggerRange);
  EXPECT_NEAR(switches[0].t, 4.33, 0.05);
  // The leader-obstacle distance passes l13 + l23 = 800 at 37.10 s; the
  // release waits for 800 + 0.8 (37.18 s), well before the obstacle would
  // have left the view (38.35 s without the feasibility test).
  EXPECT_EQ(switches[1].to, FormationMode::kLeaderFollower);
  EXPECT_EQ(switches[1].cause, SwitchCause::kInfeasibleTarget);
  EXPECT_EQ(switches[1].reason.rfind("infeasible_target: leader-obstacle distance 800.8", 0), 0u) << switches[1].reason;
  EXPECT_GT(switches[1].t, 37.15);
  EXPECT_LT(switches[1].t, 37.22);
  ASSERT_EQ(rec.distance_at_switch.size(), 2u);
  EXPECT_NEAR(rec.distance_at_switch[1], 800.8, 0.01);  // the ideal sensor's distance is the true one
  EXPECT_TRUE(link.refusals.empty());  // released while still within the trigger range: no refusal reported
  EXPECT_EQ(link.last_cause, SwitchCause::kInfeasibleTarget);
  // 4 s after the switch, both distances within 2 % of the initial error
  // (0.2 units) through 30 s; theta_hat bounded.
  EXPECT_LT(rec.max_avoid_error_early(0), 0.2);
  EXPECT_LT(rec.max_avoid_error_early(1), 0.2);
  EXPECT_LT(rec.max_theta, 1e4);
  // Near-singular for 53 ticks (5 ms) before the release, where holding the
  // infeasible target kept it there 1.1 s. After the release the follower's
  // speed falls from 131 units/s to the leader's 20 and never reverses
  // (measured: v in [19.95, 130.8], |w| <= 0.53), where it swung between
  // -671 and +533 units/s.
  EXPECT_LT(rec.near_singular_ticks, 100);
  EXPECT_GT(rec.v_after.first, 19.0);
  EXPECT_LT(rec.v_after.second, 135.0);
  EXPECT_LT(rec.max_w_after, 0.6);
  // Back in l-psi, the formation is regained by the end.
  EXPECT_LT(std::abs(link.primary.error_true(0)), 0.01);
}

// The twins of the paper's worlds (worlds/paper/twins/: the robust ones in
// the paper's units, the Bullet ones in metres) load as `formation check`
// loads them, without warnings; the kinematic ones also build their engine,
// sensors and laws (the Bullet ones do in bullet_world_test.cc, which links
// that engine).
TEST(PaperTwins, EveryTwinLoads) {
  for (const char* name : {"sim1_first_order_robust", "sim2_second_order_robust", "sim3_leader_obstacle_robust",
                           "sim1_first_order_bullet", "sim2_second_order_bullet", "sim3_leader_obstacle_bullet"}) {
    SCOPED_TRACE(name);
    WorldSpec w;
    ASSERT_NO_THROW(w = Shipped(std::string("worlds/paper/twins/") + name + ".yaml"));
    EXPECT_TRUE(WorldWarnings(w).empty());
    ASSERT_EQ(w.links.size(), 1u);
    if (w.engine == "kinematic") {
      EXPECT_NO_THROW(Simulation{w});
    }
  }
}

TEST(Formations, FiveRobotColumnAndWedgeConverge) {
  {
    Simulation sim(Shipped("worlds/formations/column5.yaml"));
    ErrorEnvelope envelope(80.0);
    sim.Run({&envelope});
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_LT(envelope.max_error[i](0), 0.005) << "column follower " << i;
      EXPECT_LT(envelope.max_error[i](1), 0.01) << "column follower " << i;
    }
  }
  {
    // A noisy 30 Hz sensor: the first rank holds within 1 cm and 0.01 rad
    // after 30 s; the second rank, which also sees its leader's noise-driven
    // motion, within 4 cm and 0.06 rad.
    Simulation sim(Shipped("worlds/formations/wedge5.yaml"));
    ErrorEnvelope envelope(30.0);
    sim.Run({&envelope});
    for (std::size_t i = 0; i < 4; ++i) {
      const double l_bound = i < 2 ? 0.01 : 0.04, psi_bound = i < 2 ? 0.01 : 0.06;
      EXPECT_LT(envelope.max_error[i](0), l_bound) << "wedge follower " << i;
      EXPECT_LT(envelope.max_error[i](1), psi_bound) << "wedge follower " << i;
    }
  }
}

TEST(Baseline, DesaiTracksTheColumnWithOracleData) {
  WorldSpec w = Shipped("worlds/formations/column5.yaml");
  DesaiGains gains;
  gains.lambda = {0.5, 0.5};
  for (LinkSpec& link : w.links) link.controller = DesaiControllerSpec(gains);
  w.duration = 40.0;
  Simulation sim(w);
  ErrorEnvelope envelope(30.0);
  sim.Run({&envelope});
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_TRUE(sim.links()[i].primary.controller->uses_oracle());
    EXPECT_LT(envelope.max_error[i](0), 1e-3) << i;
    EXPECT_LT(envelope.max_error[i](1), 1e-3) << i;
  }
}

}  // namespace
}  // namespace formation
