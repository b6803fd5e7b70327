#include "formation/controllers/switching.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace formation {
namespace {

TargetObservation Seen(double range, SampleStatus status = SampleStatus::kOk, double bearing = 0.0) {
  TargetObservation o;
  o.status = status;
  o.range = range;
  o.bearing = bearing;
  return o;
}

// A target the feasibility test never objects to here: feasible up to 20
// apart, while the leader, on the follower's other side at 1, and an
// obstacle within 2 are at most 3 apart.
const LeaderObstacleTarget kWide{10.0, 10.0};
TargetObservation FarSideLeader() { return Seen(1.0, SampleStatus::kOk, std::numbers::pi); }

TEST(Switching, EntersOnTriggerAndLeavesOnReleaseWithHysteresis) {
  SwitchingConfig c{1.0, 1.5, 0.5};
  const LeaderObstacleTarget target{1.0, 2.0};  // |leader - obstacle| = 1 + range stays within [1, 3] here
  SwitchingState s;
  const TargetObservation leader = FarSideLeader();
  std::vector<TargetObservation> o = {Seen(1.2)};
  EXPECT_FALSE(UpdateSwitching(c, target, 0.0, leader, o, s));  // outside the trigger range
  o[0] = Seen(0.9);
  auto in = UpdateSwitching(c, target, 0.1, leader, o, s);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->to, FormationMode::kLeaderObstacle);
  EXPECT_EQ(in->cause, SwitchCause::kTriggerRange);
  EXPECT_FALSE(in->refused);
  EXPECT_NE(in->reason.find("trigger"), std::string::npos);
  o[0] = Seen(1.3);  // between the thresholds: stay
  EXPECT_FALSE(UpdateSwitching(c, target, 1.0, leader, o, s));
  o[0] = Seen(1.6);
  auto out = UpdateSwitching(c, target, 1.1, leader, o, s);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->to, FormationMode::kLeaderFollower);
  EXPECT_EQ(out->cause, SwitchCause::kReleaseRange);
  EXPECT_NE(out->reason.find("release"), std::string::npos);
}

TEST(Switching, NeverChattersAroundAThreshold) {
  // A range jittering across the trigger every tick switches at most once per dwell.
  SwitchingConfig c{1.0, 1.5, 0.5};
  SwitchingState s;
  int switches = 0;
  for (int k = 0; k < 1000; ++k) {
    const std::vector<TargetObservation> o = {Seen(k % 2 ? 0.99 : 1.01)};
    if (UpdateSwitching(c, kWide, k * 1e-3, FarSideLeader(), o, s)) ++switches;
  }
  EXPECT_EQ(switches, 1);  // in, and never out: it never went past the release range
}

TEST(Switching, LeavesWhenTheObstacleLeavesTheViewButNotOnADropout) {
  SwitchingConfig c{1.0, 1.5, 0.0};
  SwitchingState s;
  std::vector<TargetObservation> o = {Seen(0.8)};
  ASSERT_TRUE(UpdateSwitching(c, kWide, 0.0, FarSideLeader(), o, s));
  o[0] = Seen(0.0, SampleStatus::kDropout);
  EXPECT_FALSE(UpdateSwitching(c, kWide, 0.1, FarSideLeader(), o, s));
  o[0] = Seen(0.0, SampleStatus::kOutOfView);
  auto out = UpdateSwitching(c, kWide, 0.2, FarSideLeader(), o, s);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->cause, SwitchCause::kOutOfView);
  EXPECT_NE(out->reason.find("out_of_view"), std::string::npos);
}

TEST(Switching, PicksTheNearestObstacleAndValidatesItsConfig) {
  SwitchingConfig c{1.0, 1.5, 0.0};
  SwitchingState s;
  const std::vector<TargetObservation> o = {Seen(0.9), Seen(0.5), Seen(0.7, SampleStatus::kOutOfView)};
  auto in = UpdateSwitching(c, kWide, 0.0, FarSideLeader(), o, s);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->obstacle, 1);
  EXPECT_THROW(ValidateSwitchingConfig({1.0, 0.9, 0.0}, kWide), std::invalid_argument);
  EXPECT_THROW(ValidateSwitchingConfig({-1.0, 2.0, 0.0}, kWide), std::invalid_argument);
  EXPECT_THROW(ValidateSwitchingConfig({1.0, 2.0, -1.0}, kWide), std::invalid_argument);
  EXPECT_THROW(ValidateSwitchingConfig({1.0, 2.0, 0.0, -0.1}, kWide), std::invalid_argument);
  // The margin must leave a band: below min(l13, l23).
  EXPECT_NO_THROW(ValidateSwitchingConfig({1.0, 2.0, 0.0, 0.99}, {1.0, 3.0}));
  EXPECT_THROW(ValidateSwitchingConfig({1.0, 2.0, 0.0, 1.0}, {1.0, 3.0}), std::invalid_argument);
  EXPECT_THROW(ValidateSwitchingConfig({1.0, 2.0, 0.0, 0.0}, {0.0, 3.0}), std::invalid_argument);
}

// The leader-obstacle distance is the sensor's: law of cosines on two
// ranges and bearings from C.
TEST(Switching, LeaderObstacleDistanceAndMarginFromOneSample) {
  EXPECT_NEAR(LeaderObstacleDistance(Seen(3.0, SampleStatus::kOk, 0.0), Seen(4.0, SampleStatus::kOk, std::numbers::pi / 2)),
              5.0, 1e-12);
  EXPECT_NEAR(LeaderObstacleDistance(Seen(2.0, SampleStatus::kOk, 0.3), Seen(2.0, SampleStatus::kOk, 0.3)), 0.0, 1e-12);
  EXPECT_NEAR(LeaderObstacleDistance(Seen(1.0, SampleStatus::kOk, -1.0), Seen(2.0, SampleStatus::kOk, -1.0 + std::numbers::pi)),
              3.0, 1e-12);
  // [|l13 - l23|, l13 + l23] = [1, 5]: signed distance to the nearer end.
  const LeaderObstacleTarget t{2.0, 3.0};
  EXPECT_DOUBLE_EQ(FeasibilityMargin(3.0, t), 2.0);
  EXPECT_DOUBLE_EQ(FeasibilityMargin(4.5, t), 0.5);
  EXPECT_DOUBLE_EQ(FeasibilityMargin(5.5, t), -0.5);
  EXPECT_DOUBLE_EQ(FeasibilityMargin(1.25, t), 0.25);
  EXPECT_DOUBLE_EQ(FeasibilityMargin(0.5, t), -0.5);
}

// The leader ahead of the follower's point C at range 1, the obstacle at
// `distance` from the leader, `range` from C: both on the follower's body
// frame, the obstacle's bearing solved from the law of cosines.
struct Scene {
  TargetObservation leader, obstacle;
};
Scene Placed(double leader_range, double obstacle_range, double distance) {
  const double c = (leader_range * leader_range + obstacle_range * obstacle_range - distance * distance) /
                   (2.0 * leader_range * obstacle_range);
  return {Seen(leader_range, SampleStatus::kOk, 0.0), Seen(obstacle_range, SampleStatus::kOk, std::acos(c))};
}

// Target (l13, l23) = (2, 2): feasible for |leader - obstacle| in [0, 4];
// margin 0.2, trigger 2.5, release 5.
const LeaderObstacleTarget kTarget{2.0, 2.0};
const SwitchingConfig kConfig{2.5, 5.0, 0.0, 0.2};

TEST(Switching, RefusesToEnterWhenTheTargetCannotExist) {
  SwitchingState s;
  // The leader 2 ahead, the obstacle 2.4 away on its far side: 4.3 apart, past 4 + 0.2.
  Scene a = Placed(2.0, 2.4, 4.3);
  std::vector<TargetObservation> o = {a.obstacle};
  auto refused = UpdateSwitching(kConfig, kTarget, 0.0, a.leader, o, s);
  ASSERT_TRUE(refused);
  EXPECT_TRUE(refused->refused);
  EXPECT_EQ(refused->cause, SwitchCause::kInfeasibleTarget);
  EXPECT_EQ(refused->to, FormationMode::kLeaderObstacle);
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
  EXPECT_EQ(refused->reason.rfind("infeasible_target: ", 0), 0u) << refused->reason;
  EXPECT_NE(refused->reason.find("> l13 + l23 = 4"), std::string::npos) << refused->reason;
  EXPECT_NE(refused->reason.find("not entered"), std::string::npos) << refused->reason;
  // Said once: the next samples, still within the trigger range and infeasible, say nothing.
  for (int k = 1; k < 100; ++k) EXPECT_FALSE(UpdateSwitching(kConfig, kTarget, 0.01 * k, a.leader, o, s));
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
  // 3.9 apart: inside [0, 4], but not by the margin (4 - 0.2 = 3.8): still refused, silently.
  a = Placed(2.0, 2.4, 3.9);
  o[0] = a.obstacle;
  EXPECT_FALSE(UpdateSwitching(kConfig, kTarget, 1.0, a.leader, o, s));
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
  // 3.7 apart: inside by more than the margin: entered.
  a = Placed(2.0, 2.4, 3.7);
  o[0] = a.obstacle;
  auto in = UpdateSwitching(kConfig, kTarget, 1.1, a.leader, o, s);
  ASSERT_TRUE(in);
  EXPECT_FALSE(in->refused);
  EXPECT_EQ(in->cause, SwitchCause::kTriggerRange);
  EXPECT_EQ(s.mode, FormationMode::kLeaderObstacle);
}

TEST(Switching, ReleasesWhenTheDistancePassesL13PlusL23PlusTheMargin) {
  SwitchingState s;
  Scene a = Placed(2.2, 2.2, 3.0);
  std::vector<TargetObservation> o = {a.obstacle};
  ASSERT_TRUE(UpdateSwitching(kConfig, kTarget, 0.0, a.leader, o, s));
  ASSERT_EQ(s.mode, FormationMode::kLeaderObstacle);
  // The leader drifts away: up to 4 + 0.2 the mode holds (the hysteresis band).
  for (double d : {3.5, 3.9, 4.0, 4.1, 4.19}) {
    a = Placed(2.2, 2.2, d);
    o[0] = a.obstacle;
    EXPECT_FALSE(UpdateSwitching(kConfig, kTarget, 1.0 + d, a.leader, o, s)) << d;
    EXPECT_EQ(s.mode, FormationMode::kLeaderObstacle) << d;
  }
  a = Placed(2.2, 2.2, 4.21);
  o[0] = a.obstacle;
  auto out = UpdateSwitching(kConfig, kTarget, 6.0, a.leader, o, s);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->to, FormationMode::kLeaderFollower);
  EXPECT_EQ(out->cause, SwitchCause::kInfeasibleTarget);
  EXPECT_FALSE(out->refused);
  EXPECT_EQ(out->reason.rfind("infeasible_target: leader-obstacle distance 4.21 > l13 + l23 = 4", 0), 0u)
      << out->reason;
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
  // Still within the trigger range and infeasible: not re-entered, and no refusal reported after the release.
  for (int k = 1; k <= 50; ++k) EXPECT_FALSE(UpdateSwitching(kConfig, kTarget, 6.0 + 0.1 * k, a.leader, o, s));
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
}

TEST(Switching, NoChatterInsideTheHysteresisBand) {
  // The distance jitters across l13 + l23 = 4 every tick by less than the
  // margin, with no dwell to hide chatter: one entry, no release.
  SwitchingState s;
  int switches = 0;
  for (int k = 0; k < 2000; ++k) {
    const Scene a = Placed(2.2, 2.2, k == 0 ? 3.0 : (k % 2 ? 4.15 : 3.85));
    const std::vector<TargetObservation> o = {a.obstacle};
    if (auto e = UpdateSwitching(kConfig, kTarget, k * 1e-3, a.leader, o, s)) {
      ++switches;
      EXPECT_FALSE(e->refused);
    }
  }
  EXPECT_EQ(switches, 1);
  EXPECT_EQ(s.mode, FormationMode::kLeaderObstacle);
  // The same jitter once released: never re-entered (3.85 is not inside by the margin), never reported twice.
  Scene a = Placed(2.2, 2.2, 4.3);
  std::vector<TargetObservation> o = {a.obstacle};
  ASSERT_TRUE(UpdateSwitching(kConfig, kTarget, 3.0, a.leader, o, s));
  ASSERT_EQ(s.mode, FormationMode::kLeaderFollower);
  int events = 0;
  for (int k = 0; k < 2000; ++k) {
    a = Placed(2.2, 2.2, k % 2 ? 4.15 : 3.85);
    o[0] = a.obstacle;
    if (UpdateSwitching(kConfig, kTarget, 3.001 + k * 1e-3, a.leader, o, s)) ++events;
  }
  EXPECT_EQ(events, 0);
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
}

TEST(Switching, ShortSideOfTheInterval) {
  // (l13, l23) = (1, 3): feasible for |leader - obstacle| in [2, 4]; margin 0.2.
  const LeaderObstacleTarget target{1.0, 3.0};
  const SwitchingConfig c{3.5, 6.0, 0.0, 0.2};
  SwitchingState s;
  // 1.7 apart (the leader at 1 and the obstacle at 2.5 from C, on nearly the same side): refused.
  Scene a = Placed(1.0, 2.5, 1.7);
  std::vector<TargetObservation> o = {a.obstacle};
  auto refused = UpdateSwitching(c, target, 0.0, a.leader, o, s);
  ASSERT_TRUE(refused);
  EXPECT_TRUE(refused->refused);
  EXPECT_NE(refused->reason.find("< |l13 - l23| = 2"), std::string::npos) << refused->reason;
  // 2.1: inside, but not by the margin: still refused.
  a = Placed(1.0, 2.5, 2.1);
  o[0] = a.obstacle;
  EXPECT_FALSE(UpdateSwitching(c, target, 0.1, a.leader, o, s));
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
  // 2.3: entered.
  a = Placed(1.0, 2.5, 2.3);
  o[0] = a.obstacle;
  ASSERT_TRUE(UpdateSwitching(c, target, 0.2, a.leader, o, s));
  EXPECT_EQ(s.mode, FormationMode::kLeaderObstacle);
  // Down to 1.85 (within the margin below 2): kept; 1.75: released.
  a = Placed(1.0, 2.5, 1.85);
  o[0] = a.obstacle;
  EXPECT_FALSE(UpdateSwitching(c, target, 0.3, a.leader, o, s));
  a = Placed(1.0, 2.5, 1.75);
  o[0] = a.obstacle;
  auto out = UpdateSwitching(c, target, 0.4, a.leader, o, s);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->cause, SwitchCause::kInfeasibleTarget);
  EXPECT_NE(out->reason.find("1.75 < |l13 - l23| = 2"), std::string::npos) << out->reason;
}

TEST(Switching, NoReleaseWithoutASampleOfBoth) {
  // Infeasible during the dwell after entering; then a sample without the
  // leader is no evidence: the release waits for one that shows both.
  const SwitchingConfig c{2.5, 5.0, 1.0, 0.2};
  SwitchingState s;
  Scene a = Placed(2.2, 2.2, 3.0);
  std::vector<TargetObservation> o = {a.obstacle};
  ASSERT_TRUE(UpdateSwitching(c, kTarget, 0.0, a.leader, o, s));
  a = Placed(2.2, 2.2, 4.3);
  o[0] = a.obstacle;
  EXPECT_FALSE(UpdateSwitching(c, kTarget, 0.5, a.leader, o, s));  // within the dwell
  EXPECT_EQ(s.feasibility[0], TargetFeasibility::kInfeasible);
  EXPECT_FALSE(UpdateSwitching(c, kTarget, 1.5, Seen(0.0, SampleStatus::kDropout), o, s));
  EXPECT_EQ(s.mode, FormationMode::kLeaderObstacle);
  auto out = UpdateSwitching(c, kTarget, 1.6, a.leader, o, s);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->cause, SwitchCause::kInfeasibleTarget);
}

TEST(Switching, ARefusalIsReportedOncePerSpellOfInfeasibility) {
  // Infeasible (4.3 apart), while the obstacle comes and goes from the
  // trigger range and the view: one refusal. Feasible again (3.7) and
  // infeasible again: a second one.
  SwitchingState s;
  std::vector<TargetObservation> o(1);
  int refusals = 0;
  for (int k = 0; k < 300; ++k) {
    const Scene a = Placed(2.0, k % 3 == 1 ? 2.6 : 2.4, k % 3 == 1 ? 4.5 : 4.3);  // 2.6: beyond the trigger
    o[0] = k % 3 == 2 ? Seen(0.0, SampleStatus::kOutOfView) : a.obstacle;
    if (auto e = UpdateSwitching(kConfig, kTarget, 0.01 * k, a.leader, o, s)) {
      EXPECT_TRUE(e->refused);
      ++refusals;
    }
  }
  EXPECT_EQ(refusals, 1);
  EXPECT_EQ(s.mode, FormationMode::kLeaderFollower);
  Scene a = Placed(2.0, 2.6, 3.7);  // feasible, beyond the trigger: not entered, and the spell is over
  o[0] = a.obstacle;
  EXPECT_FALSE(UpdateSwitching(kConfig, kTarget, 4.0, a.leader, o, s));
  EXPECT_EQ(s.feasibility[0], TargetFeasibility::kFeasible);
  a = Placed(2.0, 2.4, 4.3);
  o[0] = a.obstacle;
  auto again = UpdateSwitching(kConfig, kTarget, 4.1, a.leader, o, s);
  ASSERT_TRUE(again);
  EXPECT_TRUE(again->refused);
  EXPECT_EQ(ToString(again->cause), "infeasible_target");
}

}  // namespace
}  // namespace formation
