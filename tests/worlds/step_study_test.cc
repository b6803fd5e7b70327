#include "formation/worlds/step_study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

std::vector<ClaimResult> One(const std::string& verdict) { return {{"claim", "criterion", "measured", verdict}}; }

TEST(StepStudy, ConvergedStepIsTheFirstFromWhichEveryVerdictAgrees) {
  const auto at = [](const std::vector<std::string>& v) { return ConvergedStep(v); };
  EXPECT_TRUE(at({"holds", "holds"}).converged);
  EXPECT_EQ(at({"holds", "holds"}).step, 0u);
  EXPECT_TRUE(at({"fails", "holds", "holds"}).converged);
  EXPECT_EQ(at({"fails", "holds", "holds"}).step, 1u);
  EXPECT_EQ(at({"a", "a", "b", "b"}).step, 2u);
  EXPECT_EQ(at({"a", "b", "b", "b"}).step, 1u);
  // The last two differ: still changing, reported at the last step.
  EXPECT_FALSE(at({"holds", "fails"}).converged);
  EXPECT_EQ(at({"holds", "fails"}).step, 1u);
  EXPECT_FALSE(at({"fails", "holds", "fails"}).converged);
  EXPECT_EQ(at({"fails", "holds", "fails"}).step, 2u);
  // One step is never converged: nothing confirms it.
  EXPECT_FALSE(at({"holds"}).converged);
  EXPECT_EQ(at({"holds"}).step, 0u);
  EXPECT_FALSE(at({}).converged);
}

TEST(StepStudy, ASmallerStepIsNeededUntilTheLastTwoAgreeOnEveryClaim) {
  EXPECT_TRUE(NeedsSmallerStep({}));
  EXPECT_TRUE(NeedsSmallerStep({One("holds")}));
  EXPECT_FALSE(NeedsSmallerStep({One("holds"), One("holds")}));
  EXPECT_FALSE(NeedsSmallerStep({One("fails"), One("holds"), One("holds")}));
  EXPECT_TRUE(NeedsSmallerStep({One("holds"), One("fails")}));
  // Any one claim changing is enough; measured figures may change freely.
  std::vector<ClaimResult> a = {{"x", "c", "1.0", "holds"}, {"y", "c", "2.0", "holds"}};
  std::vector<ClaimResult> b = {{"x", "c", "1.1", "holds"}, {"y", "c", "2.1", "holds"}};
  EXPECT_FALSE(NeedsSmallerStep({a, b}));
  b[1].verdict = "fails";
  EXPECT_TRUE(NeedsSmallerStep({a, b}));
  // Another claim list is a broken judge, not a verdict.
  b[1].claim = "z";
  EXPECT_THROW(NeedsSmallerStep({a, b}), std::logic_error);
  EXPECT_THROW(NeedsSmallerStep({a, One("holds")}), std::logic_error);
}

TEST(StepStudy, StepsAndConvergenceReadAsTheReportNeedsThem) {
  EXPECT_EQ(StepText(1e-4), "1e-4 s");
  EXPECT_EQ(StepText(1e-6), "1e-6 s");
  EXPECT_EQ(StepText(2.5e-4), "2.5e-4 s");
  EXPECT_EQ(StepText(0.001), "1e-3 s");
  EXPECT_EQ(StepText(1.0), "1 s");
  const std::vector<double> steps = {1e-3, 1e-4, 1e-5};
  EXPECT_EQ(ConvergenceText(steps, {"holds", "holds", "holds"}), "1e-3 s (same at 1e-4, 1e-5)");
  EXPECT_EQ(ConvergenceText({1e-4, 1e-5}, {"holds", "holds"}), "1e-4 s (same at 1e-5)");
  EXPECT_EQ(ConvergenceText(steps, {"fails: diverges", "holds", "holds"}),
            "1e-4 s (same at 1e-5; fails: diverges at 1e-3)");
  EXPECT_EQ(ConvergenceText(steps, {"holds", "fails", "holds"}),
            "still changing: holds at 1e-3, fails at 1e-4, holds at 1e-5");
  EXPECT_EQ(ConvergenceText({1e-4, 1e-5}, {"holds", "fails"}), "still changing: holds at 1e-4, fails at 1e-5");
  EXPECT_THROW(ConvergenceText(steps, {"holds"}), std::logic_error);
}

TEST(StepStudy, StudyRefinesOnlyWhileAVerdictChangesUpToTheCap) {
  std::vector<double> asked;
  // The same verdict at dt and dt/10: two runs, converged at dt.
  StepStudy s = StudySteps(1e-4, [&](double dt) { asked.push_back(dt); return One("holds"); });
  EXPECT_EQ(asked, (std::vector<double>{1e-4, 1e-5}));  // exactly these doubles: steps are rounded
  std::vector<ConvergedClaim> c = Converge(s);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_TRUE(c[0].converged);
  EXPECT_EQ(c[0].step, 1e-4);
  EXPECT_EQ(c[0].converged_at, "1e-4 s (same at 1e-5)");

  // A verdict that flips at every step: stopped at the cap, still changing,
  // reported at the last step.
  asked.clear();
  s = StudySteps(1e-4, [&](double dt) {
    asked.push_back(dt);
    return One(asked.size() % 2 ? "holds" : "fails");
  });
  EXPECT_EQ(asked, (std::vector<double>{1e-4, 1e-5, 1e-6}));
  c = Converge(s);
  EXPECT_FALSE(c[0].converged);
  EXPECT_EQ(c[0].step, 1e-6);
  EXPECT_EQ(c[0].result.verdict, "holds");
  EXPECT_EQ(c[0].converged_at, "still changing: holds at 1e-4, fails at 1e-5, holds at 1e-6");

  // A larger cap goes on until two steps agree.
  asked.clear();
  StepStudyOptions five;
  five.max_steps = 5;
  s = StudySteps(1e-2, [&](double dt) {
    asked.push_back(dt);
    return One(dt > 5e-3 ? "holds" : dt > 5e-4 ? "fails" : "holds");
  }, five);
  EXPECT_EQ(asked, (std::vector<double>{1e-2, 1e-3, 1e-4, 1e-5}));
  EXPECT_EQ(Converge(s)[0].converged_at, "1e-4 s (same at 1e-5; fails at 1e-3, holds at 1e-2)");

  EXPECT_THROW(StudySteps(1e-4, [](double) { return One("x"); }, StepStudyOptions{10.0, 1}), std::invalid_argument);
  EXPECT_THROW(StudySteps(0.0, [](double) { return One("x"); }), std::invalid_argument);
  int n = 0;
  EXPECT_THROW(StudySteps(1e-4, [&](double) { return ++n == 1 ? One("x") : std::vector<ClaimResult>{}; }),
               std::logic_error);
}

// A Desai follower with a stiff gain (Lambda = 300 / s) behind a leader: its
// speed command, held over a step, gives the error e_{k+1} ~ (1 - 300 dt) e_k,
// which grows at dt = 10 ms and decays at 1 ms and below.
WorldSpec StiffWorld(double dt) {
  return ParseWorld(R"(engine: kinematic
time_step: )" + std::to_string(dt) + R"(
duration: 1
robots:
  - name: leader
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 1}
  - name: f
    place: {relative_to: leader, l: 1.9, psi: 2*pi/3 - 0.05}
    d: 0.1
    sensor: {}
formation:
  - follower: f
    leader: leader
    desired: {l: 2, psi: 2*pi/3}
    controller: {type: desai, lambda: [300, 300]}
)",
                    "stiff.yaml");
}

TEST(StepStudy, ARunsVerdictIsJudgedOnRunsAtTheSmallerSteps) {
  struct Seen {
    double time_step;
    long long ticks;
  };
  std::vector<Seen> runs;
  const StepStudy s = StudySteps(1e-2, [&](double dt) {
    Simulation sim(StiffWorld(dt));
    sim.Run({});
    runs.push_back({sim.world().time_step, sim.tick_index()});
    const Eigen::Vector2d e = sim.links()[0].primary.error_true.head<2>();
    const bool at_zero = std::isfinite(e.norm()) && std::abs(e(0)) < 1e-3 && std::abs(e(1)) < 1e-3;
    return std::vector<ClaimResult>{{"errors -> 0", "final |l~|, |psi~| < 1e-3",
                                     "|l~| " + std::to_string(std::abs(e(0))), at_zero ? "holds" : "fails"}};
  });
  // Judged at 10 ms (fails), so again at 1 ms (holds), so again at 0.1 ms (holds): converged at 1 ms.
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_DOUBLE_EQ(runs[0].time_step, 1e-2);
  EXPECT_DOUBLE_EQ(runs[1].time_step, 1e-3);
  EXPECT_DOUBLE_EQ(runs[2].time_step, 1e-4);
  EXPECT_EQ(runs[0].ticks, 100);
  EXPECT_EQ(runs[1].ticks, 1000);
  EXPECT_EQ(runs[2].ticks, 10000);
  const std::vector<ConvergedClaim> c = Converge(s);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(s.claims[0][0].verdict, "fails");
  EXPECT_TRUE(c[0].converged);
  EXPECT_EQ(c[0].step, 1e-3);
  EXPECT_EQ(c[0].result.verdict, "holds");
  EXPECT_EQ(c[0].converged_at, "1e-3 s (same at 1e-4; fails at 1e-2)");
}

}  // namespace
}  // namespace formation
