#include "formation/controllers/switching.h"

#include <gtest/gtest.h>

#include <vector>

namespace formation {
namespace {

TargetObservation Seen(double range, SampleStatus status = SampleStatus::kOk) {
  TargetObservation o;
  o.status = status;
  o.range = range;
  return o;
}

TEST(Switching, EntersOnTriggerAndLeavesOnReleaseWithHysteresis) {
  SwitchingConfig c{1.0, 1.5, 0.5};
  SwitchingState s;
  std::vector<TargetObservation> o = {Seen(1.2)};
  EXPECT_FALSE(UpdateSwitching(c, 0.0, o, s));  // outside the trigger range
  o[0] = Seen(0.9);
  auto in = UpdateSwitching(c, 0.1, o, s);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->to, FormationMode::kLeaderObstacle);
  EXPECT_NE(in->reason.find("trigger"), std::string::npos);
  o[0] = Seen(1.3);  // between the thresholds: stay
  EXPECT_FALSE(UpdateSwitching(c, 1.0, o, s));
  o[0] = Seen(1.6);
  auto out = UpdateSwitching(c, 1.1, o, s);
  ASSERT_TRUE(out);
  EXPECT_EQ(out->to, FormationMode::kLeaderFollower);
  EXPECT_NE(out->reason.find("release"), std::string::npos);
}

TEST(Switching, NeverChattersAroundAThreshold) {
  // A range jittering across the trigger every tick switches at most once per dwell.
  SwitchingConfig c{1.0, 1.5, 0.5};
  SwitchingState s;
  int switches = 0;
  for (int k = 0; k < 1000; ++k) {
    const std::vector<TargetObservation> o = {Seen(k % 2 ? 0.99 : 1.01)};
    if (UpdateSwitching(c, k * 1e-3, o, s)) ++switches;
  }
  EXPECT_EQ(switches, 1);  // in, and never out: it never went past the release range
}

TEST(Switching, LeavesWhenTheObstacleLeavesTheViewButNotOnADropout) {
  SwitchingConfig c{1.0, 1.5, 0.0};
  SwitchingState s;
  std::vector<TargetObservation> o = {Seen(0.8)};
  ASSERT_TRUE(UpdateSwitching(c, 0.0, o, s));
  o[0] = Seen(0.0, SampleStatus::kDropout);
  EXPECT_FALSE(UpdateSwitching(c, 0.1, o, s));
  o[0] = Seen(0.0, SampleStatus::kOutOfView);
  auto out = UpdateSwitching(c, 0.2, o, s);
  ASSERT_TRUE(out);
  EXPECT_NE(out->reason.find("out_of_view"), std::string::npos);
}

TEST(Switching, PicksTheNearestObstacleAndValidatesItsConfig) {
  SwitchingConfig c{1.0, 1.5, 0.0};
  SwitchingState s;
  const std::vector<TargetObservation> o = {Seen(0.9), Seen(0.5), Seen(0.7, SampleStatus::kOutOfView)};
  auto in = UpdateSwitching(c, 0.0, o, s);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->obstacle, 1);
  EXPECT_THROW(ValidateSwitchingConfig({1.0, 0.9, 0.0}), std::invalid_argument);
  EXPECT_THROW(ValidateSwitchingConfig({-1.0, 2.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(ValidateSwitchingConfig({1.0, 2.0, -1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace formation
