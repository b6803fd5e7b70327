// World files: the shipped ones load, and every kind of bad input is
// rejected with a message naming the file, the line and the key.
#include "formation/worlds/world_file.h"

#include "formation/worlds/input.h"

#include <gtest/gtest.h>

#include <map>
#include <numbers>
#include <vector>
#include <string>

namespace formation {
namespace {

const char* kGood = R"(engine: kinematic
time_step: 0.001
duration: 5
seed: 3
robots:
  - name: a
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 0.1}
  - name: b
    pose: [-0.5, 0.2, 0]
    d: 0.05
    sensor: {rate: 50, noise: {range: 0.01}}
formation:
  - follower: b
    leader: a
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 2]}
)";

// Replaces the first occurrence of `from` in the good world with `to`.
std::string Mutated(const std::string& from, const std::string& to) {
  std::string text = kGood;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

// Parses and returns the error message (empty if it parsed).
std::string ErrorOf(const std::string& text) {
  try {
    ParseWorld(text, "bad.yaml");
  } catch (const WorldError& e) {
    return e.what();
  }
  return "";
}

TEST(WorldFile, ParsesAGoodWorld) {
  const WorldSpec w = ParseWorld(kGood, "good.yaml");
  EXPECT_EQ(w.robots.size(), 2u);
  EXPECT_EQ(w.seed, 3u);
  ASSERT_EQ(w.links.size(), 1u);
  EXPECT_EQ(w.links[0].kind, FormationKind::kLPsi);
  EXPECT_DOUBLE_EQ(w.links[0].desired(1), 2 * std::numbers::pi / 3);
  EXPECT_EQ(w.links[0].controller.variant(), "lyapunov");
  ASSERT_TRUE(w.robots[1].sensor.has_value());
  EXPECT_DOUBLE_EQ(w.robots[1].sensor->rate_hz, 50.0);
  EXPECT_DOUBLE_EQ(w.robots[1].sensor->noise_sigma.range, 0.01);
}

struct BadCase {
  const char* name;
  std::string text;
  std::vector<std::string> expected;  // substrings of the message
};

class BadWorld : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadWorld, IsRejectedWithFileLineAndKey) {
  const std::string message = ErrorOf(GetParam().text);
  ASSERT_FALSE(message.empty()) << "accepted a bad world";
  EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
  for (const std::string& part : GetParam().expected) EXPECT_NE(message.find(part), std::string::npos) << message;
}

INSTANTIATE_TEST_SUITE_P(
    Inputs, BadWorld,
    ::testing::Values(
        BadCase{"UnknownTopKey", Mutated("seed: 3", "seed: 3\nsed: 4"), {"bad.yaml:5:", "sed", "unknown key"}},
        BadCase{"UnknownNestedKey", Mutated("noise: {range: 0.01}", "noise: {rang: 0.01}"),
                {"bad.yaml:12:", "robots[1].sensor.noise.rang", "unknown key"}},
        BadCase{"WrongType", Mutated("duration: 5", "duration: five"), {"bad.yaml:3:", "duration", "'five'"}},
        BadCase{"WrongTypeList", Mutated("pose: [0, 0, 0]", "pose: [0, zero, 0]"), {"bad.yaml:7:", "robots[0].pose[1]"}},
        BadCase{"PoseTooShort", Mutated("pose: [0, 0, 0]", "pose: [0, 0]"), {"bad.yaml:7:", "pose", "3 numbers"}},
        BadCase{"MissingDuration", Mutated("duration: 5\n", ""), {"bad.yaml:", "duration", "missing"}},
        BadCase{"MissingPose", Mutated("    pose: [0, 0, 0]\n", ""), {"bad.yaml:6:", "robots[0].pose", "exactly one"}},
        BadCase{"MissingDesired", Mutated("    desired: {l: 0.5, psi: 2*pi/3}\n", ""), {"formation[0].desired", "missing"}},
        BadCase{"UnknownLeader", Mutated("leader: a", "leader: z"), {"bad.yaml:14:", "unknown leader 'z'", "a, b"}},
        BadCase{"UnknownFollower", Mutated("follower: b", "follower: q"), {"bad.yaml:14:", "unknown follower 'q'"}},
        BadCase{"NoSensor", Mutated("    sensor: {rate: 50, noise: {range: 0.01}}\n", ""), {"bad.yaml:", "no sensor", "'b'"}},
        BadCase{"NoOffset", Mutated("    d: 0.05\n", ""),
                {"bad.yaml:9:", "robots[1].d", "robot 'b' follows a formation link (line 13)", "needs d >= 1e-06 m, got 0"}},
        BadCase{"ZeroOffset", Mutated("d: 0.05", "d: 0"), {"bad.yaml:11:", "robots[1].d", "needs d >= 1e-06 m, got 0"}},
        BadCase{"SubnormalOffset", Mutated("d: 0.05", "d: 1e-320"),
                {"bad.yaml:11:", "robots[1].d", "expected a value in 0 or [1e-06, 100], got "}},
        BadCase{"TinyOffset", Mutated("d: 0.05", "d: 1e-7"), {"bad.yaml:11:", "robots[1].d", "0 or [1e-06, 100]"}},
        BadCase{"SubnormalLeaderOffset", Mutated("    trajectory:", "    d: 4e-310\n    trajectory:"),
                {"bad.yaml:8:", "robots[0].d", "0 or [1e-06, 100]"}},
        BadCase{"UnknownController", Mutated("type: first_order", "type: pid"), {"bad.yaml:17:", "unknown controller 'pid'", "first_order"}},
        BadCase{"UnknownVariant", Mutated("variant: lyapunov", "variant: magic"), {"bad.yaml:17:", "variant", "published, lyapunov"}},
        BadCase{"BadGain", Mutated("lambda: [1, 2]", "lambda: [-1, 2]"), {"bad.yaml:17:", "lambda[0]", "expected a value in [1e-06, 1000000], got -1"}},
        BadCase{"UnknownTrajectory", Mutated("type: constant", "type: spiral"), {"bad.yaml:8:", "unknown trajectory 'spiral'", "sinusoid"}},
        BadCase{"BadSensorValue", Mutated("rate: 50", "rate: -5"), {"bad.yaml:12:", "sensor", "rate"}},
        BadCase{"UnknownEngine", Mutated("engine: kinematic", "engine: warp"), {"bad.yaml:1:", "engine", "warp"}},
        BadCase{"UnknownPreset", Mutated("    d: 0.05\n", "    d: 0.05\n    limits: {preset: roomba}\n"), {"preset", "roomba", "turtlebot3_burger"}},
        BadCase{"DuplicateRobot", Mutated("name: b", "name: a"), {"declared twice"}},
        BadCase{"Cycle", Mutated("    trajectory: {type: constant, v: 0.1}\n", "    d: 0.05\n    sensor: {}\n") +
                             "  - follower: a\n    leader: b\n    desired: {l: 0.5, psi: 0}\n"
                             "    controller: {type: first_order}\n",
                {"cycle"}},
        BadCase{"SelfLeader", Mutated("leader: a", "leader: b"), {"cannot follow itself"}},
        BadCase{"UnknownObstacle",
                Mutated("controller: {type: first_order, variant: lyapunov, lambda: [1, 2]}",
                        "controller: {type: first_order}\n    avoid: {obstacles: [rock], trigger_range: 1, "
                        "release_range: 2, desired: {l13: 1, l23: 1}}"),
                {"unknown obstacle 'rock'"}},
        BadCase{"ReleaseInsideTrigger",
                Mutated("controller: {type: first_order, variant: lyapunov, lambda: [1, 2]}",
                        "controller: {type: first_order}\n    avoid: {obstacles: [a], trigger_range: 2, "
                        "release_range: 1, desired: {l13: 1, l23: 1}}"),
                {"bad.yaml:18:", "avoid", "release_range"}},
        BadCase{"FeasibilityMarginLeavesNoBand",
                Mutated("controller: {type: first_order, variant: lyapunov, lambda: [1, 2]}",
                        "controller: {type: first_order}\n    avoid: {obstacles: [a], trigger_range: 1, "
                        "release_range: 2, feasibility_margin: 1, desired: {l13: 1, l23: 2}}"),
                {"bad.yaml:18:", "avoid.feasibility_margin", "expected a value < min(l13, l23) = 1", "got 1"}},
        BadCase{"NegativeFeasibilityMargin",
                Mutated("controller: {type: first_order, variant: lyapunov, lambda: [1, 2]}",
                        "controller: {type: first_order}\n    avoid: {obstacles: [a], trigger_range: 1, "
                        "release_range: 2, feasibility_margin: -0.1, desired: {l13: 1, l23: 2}}"),
                {"bad.yaml:18:", "avoid.feasibility_margin", "expected a value in [0, 1000000]"}},
        BadCase{"UnknownSecondOrderVariant", Mutated("type: first_order, variant: lyapunov", "type: second_order, variant: literal"),
                {"bad.yaml:17:", "published, mapped"}},
        BadCase{"PlaceUnknownReference", Mutated("pose: [-0.5, 0.2, 0]", "place: {relative_to: zz, l: 1, psi: 0}"),
                {"bad.yaml:10:", "relative_to", "'zz'"}},
        BadCase{"PoseAndPlace", Mutated("pose: [-0.5, 0.2, 0]", "pose: [0, 0, 0]\n    place: {relative_to: a, l: 1, psi: 0}"),
                {"exactly one"}},
        BadCase{"ForceOnTheKinematicEngine",
                Mutated("    d: 0.05\n", "    d: 0.05\n    disturbance: {v: 0.01, force_y: 2}\n"),
                {"bad.yaml:12:", "robots[1].disturbance.force_y", "only available with engine: bullet",
                 "v, w, v_amplitude, w_amplitude", "a, alpha"}},
        BadCase{"NotYaml", "robots: [", {"bad.yaml:", "not valid YAML"}},
        BadCase{"Empty", "", {"bad.yaml", "empty"}}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

// Hostile input: what crashed, hung, exhausted memory or was silently
// taken for something else before every key had a range, every integer was
// parsed as one, and YAML was read strictly.
const std::string kLongNumber(30000, '7');

INSTANTIATE_TEST_SUITE_P(
    Hostile, BadWorld,
    ::testing::Values(
        BadCase{"LongNumberDuration", Mutated("duration: 5", "duration: " + kLongNumber),
                {"bad.yaml:3:", "duration", "a value of 30000 bytes is longer than the limit of 4096 bytes"}},
        BadCase{"LongNumberTimeStep", Mutated("time_step: 0.001", "time_step: 0." + kLongNumber),
                {"bad.yaml:2:", "time_step", "longer than the limit"}},
        BadCase{"LongPiExpression", Mutated("psi: 2*pi/3", "psi: " + std::string(15000, '2') + "*pi"),
                {"bad.yaml:16:", "formation[0].desired.psi", "longer than the limit"}},
        BadCase{"LongScalar", Mutated("name: a", "name: " + std::string(5000, 'a')),
                {"bad.yaml:6:", "robots[0].name", "5000 bytes", "limit of 4096 bytes"}},
        BadCase{"NewlineInAValue", Mutated("duration: 5", "duration: |\n  text"),
                {"bad.yaml:3:", "duration", "got 'text\\n'"}},
        BadCase{"NewlineInAName", Mutated("leader: a", "leader: \"a\\nz\""), {"bad.yaml:14:", "unknown leader 'a\\nz'"}},
        BadCase{"Function", Mutated("psi: 2*pi/3", "psi: sin(1)"), {"bad.yaml:16:", "psi", "'sin(1)'", "pi, + - * / ^"}},
        BadCase{"Variable", Mutated("psi: 2*pi/3", "psi: x*pi"), {"bad.yaml:16:", "psi", "'x'"}},
        BadCase{"Comparison", Mutated("psi: 2*pi/3", "psi: 1<2"), {"bad.yaml:16:", "psi", "'<'"}},
        BadCase{"NumberJustTooLong", Mutated("psi: 2*pi/3", "psi: " + std::string(300, '1')),
                {"bad.yaml:16:", "psi", "a number of 300 characters is longer than the limit of 256"}},
        BadCase{"DivisionByZero", Mutated("psi: 2*pi/3", "psi: pi/0"), {"bad.yaml:16:", "finite number", "'pi/0'"}},
        BadCase{"TimeStepTiny", Mutated("time_step: 0.001", "time_step: 1e-9"), {"bad.yaml:2:", "time_step", "[1e-06, 0.1]", "1e-09"}},
        BadCase{"TimeStepDenormal", Mutated("time_step: 0.001", "time_step: 5e-324"), {"bad.yaml:2:", "time_step", "[1e-06, 0.1]"}},
        BadCase{"TimeStepHuge", Mutated("time_step: 0.001", "time_step: 1e300"), {"bad.yaml:2:", "time_step", "[1e-06, 0.1]"}},
        BadCase{"TimeStepFarBelowRange", Mutated("time_step: 0.001", "time_step: 1e-300"), {"bad.yaml:2:", "time_step", "1e-300"}},
        BadCase{"NumberBeyondDouble", Mutated("duration: 5", "duration: 1e400"), {"bad.yaml:3:", "duration", "beyond the range of a double"}},
        BadCase{"LogRateAboveSteps", Mutated("seed: 3", "seed: 3\nlog_rate: 1e9"), {"bad.yaml:5:", "log_rate", "[0.001, 1000000]"}},
        BadCase{"LogRateFasterThanSteps", Mutated("seed: 3", "seed: 3\nlog_rate: 5000"),
                {"bad.yaml:5:", "log_rate", "5000 Hz is faster than the engine steps", "1000 Hz"}},
        BadCase{"ControlRateFasterThanSteps", Mutated("seed: 3", "seed: 3\ncontrol_rate: 2000"),
                {"bad.yaml:5:", "control_rate", "faster than the engine steps"}},
        BadCase{"SensorRateHuge", Mutated("rate: 50", "rate: 1e300"), {"bad.yaml:12:", "robots[1].sensor.rate", "[0.001, 1000000]"}},
        BadCase{"SensorRateFasterThanSteps", Mutated("rate: 50", "rate: 1e4"), {"bad.yaml:12:", "sensor.rate", "faster than the engine steps"}},
        BadCase{"PoseHuge", Mutated("pose: [0, 0, 0]", "pose: [1e308, 0, 0]"), {"bad.yaml:7:", "robots[0].pose[0]", "[-1000000, 1000000]", "1e+308"}},
        BadCase{"SpeedHuge", Mutated("v: 0.1", "v: 1e308"), {"bad.yaml:8:", "trajectory.v", "[-10000, 10000]"}},
        BadCase{"VelocityHuge", Mutated("pose: [-0.5, 0.2, 0]", "pose: [-0.5, 0.2, 0]\n    velocity: [1e308, 0]"),
                {"bad.yaml:11:", "robots[1].velocity[0]", "[-10000, 10000]"}},
        BadCase{"LatencyHuge", Mutated("rate: 50", "rate: 50, latency: 1e300"), {"bad.yaml:12:", "sensor.latency", "[0, 1000]"}},
        BadCase{"LatencyBeyondRun", Mutated("rate: 50", "rate: 50, latency: 6"),
                {"bad.yaml:12:", "sensor.latency", "not below the run's duration (5 s)"}},
        BadCase{"NoiseHuge", Mutated("noise: {range: 0.01}", "noise: {range: 1e300}"),
                {"bad.yaml:12:", "sensor.noise.range", "[0, 1000000]"}},
        BadCase{"NoiseBeyondSensorRange", Mutated("noise: {range: 0.01}", "noise: {range: 3}, range_max: 2"),
                {"bad.yaml:12:", "sensor.noise.range", "[0, 2]", "got 3"}},
        BadCase{"WaypointSpeedHuge", Mutated("trajectory: {type: constant, v: 0.1}",
                                             "trajectory: {type: waypoints, speed: 1e308, points: [{x: 1, y: 0}]}"),
                {"bad.yaml:8:", "trajectory.speed", "[1e-06, 10000]"}},
        BadCase{"SinusoidWavelengthDenormal", Mutated("trajectory: {type: constant, v: 0.1}",
                                                      "trajectory: {type: sinusoid, speed: 1, amplitude: 1, wavelength: 5e-324}"),
                {"bad.yaml:8:", "trajectory.wavelength", "[0.001, 10000000]"}},
        BadCase{"DuplicateKey", Mutated("duration: 5\n", "duration: 5\nduration: -1\n"),
                {"bad.yaml:4:", "duration", "given twice", "lines 3 and 4"}},
        BadCase{"DuplicateNestedKey", Mutated("noise: {range: 0.01}", "noise: {range: 0.01, range: 0.02}"),
                {"bad.yaml:12:", "robots[1].sensor.noise.range", "given twice", "lines 12 and 12"}},
        BadCase{"DuplicateRenderKey", Mutated("seed: 3", "seed: 3\nrender:\n  width: 640\n  width: 320"),
                {"bad.yaml:7:", "render.width", "lines 6 and 7"}},
        BadCase{"RenderWidthNotWhole", Mutated("seed: 3", "seed: 3\nrender: {width: 640.5}"),
                {"bad.yaml:5:", "render.width", "whole number in [16, 8192]", "'640.5'"}},
        BadCase{"RenderWidthHuge", Mutated("seed: 3", "seed: 3\nrender: {width: 4294967296}"),
                {"bad.yaml:5:", "render.width", "[16, 8192]", "4294967296"}},
        BadCase{"SnapshotLong", Mutated("seed: 3", "seed: 3\nrender: {snapshots: [1, " + kLongNumber + "]}"),
                {"bad.yaml:5:", "render.snapshots", "longer than the limit"}},
        BadCase{"SeedBeyond64Bits", Mutated("seed: 3", "seed: 18446744073709551616"),
                {"bad.yaml:4:", "seed", "[0, 18446744073709551615]"}},
        BadCase{"AliasBomb", "a: &a [x, x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                             "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
                             "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e, *e]\n",
                {"bad.yaml:6:", "alias '*e'", "anchor '&e' at line 5", "1000000 nodes"}},
        BadCase{"DeepNesting", "duration: " + std::string(5000, '[') + std::string(5000, ']') + "\n",
                {"bad.yaml:1:", "nested"}},
        BadCase{"TooManyRobots", [] {
                  std::string t = "duration: 1\nrobots:\n";
                  for (int i = 0; i < 1001; ++i) t += "  - {name: r" + std::to_string(i) + ", pose: [0, 0, 0]}\n";
                  return t;
                }(),
                {"bad.yaml:3:", "robots", "at most 1000 entries, got 1001"}},
        BadCase{"LargeRun", Mutated("duration: 5", "duration: 100000"),
                {"bad.yaml:3:", "duration: a large run: 100000000 engine steps", "--allow-large"}}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST(WorldFile, ExpressionsAreEvaluatedByAParser) {
  constexpr double kPi = std::numbers::pi;
  const WorldSpec w = ParseWorld(Mutated("psi: 2*pi/3", "psi: pi/180*30"), "good.yaml");
  EXPECT_DOUBLE_EQ(w.links[0].desired(1), kPi / 180 * 30);
  EXPECT_DOUBLE_EQ(*ParseNumberText("pi*0.5"), kPi * 0.5);
  EXPECT_DOUBLE_EQ(*ParseNumberText("1/3"), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(*ParseNumberText("(1 + 2) * pi / 2^2"), 3 * kPi / 4);
  std::string why;
  EXPECT_FALSE(ParseNumberText(std::string(257, '1'), &why));
  EXPECT_NE(why.find("257 characters"), std::string::npos) << why;
  EXPECT_FALSE(ParseNumberText("a=1", &why));
  EXPECT_FALSE(ParseNumberText("1,2", &why));
}

TEST(WorldFile, IntegersAreParsedAsIntegersAndRangeChecked) {
  const std::string physics = "engine: bullet\nphysics: {solver_iterations: ";
  for (const char* bad : {"4294967295", "1000000", "2147483648", "0", "-1", "4.5", "1e3"}) {
    SCOPED_TRACE(bad);
    const std::string message = ErrorOf(physics + bad + "}\nduration: 1\nrobots: [{name: a, pose: [0, 0, 0], urdf: x}]\n");
    EXPECT_NE(message.find("bad.yaml:2: physics.solver_iterations: expected a whole number in [1, 1000]"),
              std::string::npos) << message;
  }
  const WorldSpec w = ParseWorld(Mutated("seed: 3", "seed: 18446744073709551615"), "good.yaml");
  EXPECT_EQ(w.seed, 18446744073709551615u);
}

TEST(WorldFile, StepsAreCheckedBeforeTheyAreComputed) {
  WorldSpec w = ParseWorld(kGood, "good.yaml");
  EXPECT_EQ(RunSteps(w), 5000);
  // A large run is legal with allow_large, and its work is said.
  const WorldSpec large = ParseWorld(Mutated("duration: 5", "duration: 100000"), "good.yaml", LoadOptions{true});
  EXPECT_EQ(RunSteps(large), 100000000);
  EXPECT_NE(WorkText(large).find("100000000 engine steps"), std::string::npos) << WorkText(large);
  // --duration is checked as the file's duration is.
  EXPECT_THROW(SetDuration(w, 1e300, {}), WorldError);
  EXPECT_THROW(SetDuration(w, 1e5, {}), WorldError);
  EXPECT_NO_THROW(SetDuration(w, 1e5, LoadOptions{true}));
  EXPECT_EQ(RunSteps(w), 100000000);
}

// A ladder of l-l links (robot k keeps distances to k-1 and k-2): the paths
// up the leader graph number like Fibonacci's sequence (about 1e41 from the
// last of 200 robots), so a cycle check that walks every path never ends; the
// one walk that finishes each robot once validates it at once. Closed into a
// cycle, the error names the robots on it.
std::string Ladder(int n, bool close_cycle) {
  std::string text = "engine: kinematic\ntime_step: 0.01\nduration: 1\nrobots:\n";
  text += "  - {name: r0, pose: [0, 0, 0], trajectory: {type: constant, v: 0.1}}\n";
  for (int k = 1; k < n; ++k)
    text += "  - {name: r" + std::to_string(k) + ", pose: [" + std::to_string(-0.5 * k) +
            ", 0, 0], d: 0.05, sensor: {}}\n";
  text += "formation:\n";
  text += "  - {follower: r1, leader: r0, desired: {l: 0.5, psi: 3}, controller: {type: first_order}}\n";
  for (int k = 2; k < n; ++k)
    text += "  - {follower: r" + std::to_string(k) + ", leaders: [r" + std::to_string(k - 1) + ", r" +
            std::to_string(k - 2) + "], desired: {l13: 0.5, l23: 1.0}, controller: {type: first_order}}\n";
  if (close_cycle) {  // r0 follows the last robot instead of driving
    text.replace(text.find("trajectory: {type: constant, v: 0.1}"), 36, "d: 0.05, sensor: {}");
    text += "  - {follower: r0, leader: r" + std::to_string(n - 1) +
            ", desired: {l: 0.5, psi: 3}, controller: {type: first_order}}\n";
  }
  return text;
}

TEST(WorldFile, TheLeaderGraphIsCheckedInOneWalk) {
  EXPECT_NO_THROW(ParseWorld(Ladder(200, false), "ladder.yaml"));
  const std::string error = ErrorOf(Ladder(200, true));
  EXPECT_NE(error.find("the leader graph has a cycle"), std::string::npos) << error;
  EXPECT_NE(error.find("r0, r1,"), std::string::npos) << error;
  EXPECT_NE(error.find("r199"), std::string::npos) << error;
}

TEST(WorldFile, MissingFileIsAClearError) {
  try {
    LoadWorldFile("/nonexistent/world.yaml");
    FAIL();
  } catch (const WorldError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/world.yaml"), std::string::npos);
  }
}

TEST(WorldFile, ShippedWorldsLoad) {
  for (const char* path : {"worlds/default_kinematic.yaml", "worlds/paper/sim1_first_order.yaml",
                           "worlds/paper/sim1_first_order_turtlebot3.yaml"}) {
    SCOPED_TRACE(path);
    EXPECT_NO_THROW(LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/" + path));
  }
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

TEST(WorldFile, NumbersMayBeWrittenWithPi) {
  constexpr double kPi = std::numbers::pi;
  EXPECT_DOUBLE_EQ(*ParseNumberText("1.5e-3"), 1.5e-3);
  EXPECT_DOUBLE_EQ(*ParseNumberText("pi"), kPi);
  EXPECT_DOUBLE_EQ(*ParseNumberText("-pi/2"), -kPi / 2);
  EXPECT_DOUBLE_EQ(*ParseNumberText("2*pi/3"), 2 * kPi / 3);
  EXPECT_DOUBLE_EQ(*ParseNumberText("2pi/3"), 2 * kPi / 3);
  EXPECT_DOUBLE_EQ(*ParseNumberText("2*pi/3 - 0.05"), 2 * kPi / 3 - 0.05);
  EXPECT_DOUBLE_EQ(*ParseNumberText("pi + 1e-2"), kPi + 1e-2);
  for (const char* bad : {"", "pie", "2**pi", "1 -", "two"}) EXPECT_FALSE(ParseNumberText(bad)) << bad;
}

const char* kGraph = R"(duration: 5
robots:
  - {name: a, pose: [0, 0, 0], d: 0.05, sensor: {rate: 30}}
  - {name: b, pose: [1, 0, 0], d: 0.05, sensor: {rate: 30}}
  - {name: c, pose: [0, 1, 0], d: 0.05, sensor: {rate: 30}}
formation:
  - follower: a
    neighbours: [b, c]
    desired: {distances: [1, 1]}
    controller: {type: distance_gradient, k: 0.5}
  - {follower: b, neighbours: [a, c], desired: {distances: 1}, controller: {type: distance_gradient}}
)";

std::string GraphWith(const std::string& from, const std::string& to) {
  std::string text = kGraph;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(WorldFile, GraphLinksReadNeighboursAndDistances) {
  const WorldSpec w = ParseWorld(kGraph, "graph.yaml");
  ASSERT_EQ(w.links.size(), 2u);
  EXPECT_EQ(w.links[0].kind, FormationKind::kGraph);
  EXPECT_EQ(w.links[0].leaders, (std::vector<std::string>{"b", "c"}));
  EXPECT_EQ(w.links[1].distances, (std::vector<double>{1.0, 1.0}));  // one distance for all neighbours
  EXPECT_EQ(w.links[0].controller.type(), "distance_gradient");
}

TEST(WorldFile, BadGraphLinksNameFileLineAndKey) {
  std::string m = ErrorOf(GraphWith("distances: [1, 1]", "distances: [1, 1, 1]"));
  EXPECT_NE(m.find("bad.yaml:9:"), std::string::npos) << m;
  EXPECT_NE(m.find("formation[0].desired.distances"), std::string::npos) << m;
  m = ErrorOf(GraphWith("neighbours: [b, c]", "neighbours: [b, b]"));
  EXPECT_NE(m.find("listed twice"), std::string::npos) << m;
  m = ErrorOf(GraphWith("neighbours: [b, c]", "neighbours: [a, c]"));
  EXPECT_NE(m.find("its own neighbour"), std::string::npos) << m;
  m = ErrorOf(GraphWith("{type: distance_gradient, k: 0.5}", "{type: first_order}"));
  EXPECT_NE(m.find("bad.yaml:10:"), std::string::npos) << m;
  EXPECT_NE(m.find("not a graph link"), std::string::npos) << m;
  m = ErrorOf(GraphWith("k: 0.5", "k: 0"));
  EXPECT_NE(m.find("formation[0].controller.k"), std::string::npos) << m;
  m = ErrorOf(GraphWith("    neighbours: [b, c]\n", "    neighbours: [b, c]\n    leader: b\n"));
  EXPECT_NE(m.find("exactly one of"), std::string::npos) << m;
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

// `lateral_friction` (mu2, across a wheel's rolling direction) on the
// ground, its patches and bumps; a surface that gives `friction` without it
// is isotropic, one that gives neither inherits the ground's pair.
TEST(WorldFile, SurfacesTakeALateralFrictionCoefficient) {
  const WorldSpec w = ParseWorld(R"(engine: bullet
duration: 1
ground:
  friction: 0.9
  lateral_friction: 0.4
  patches:
    - {name: wet, x_min: 0, y_min: 0, x_max: 1, y_max: 1, friction: 0.2}
    - {name: grooved, x_min: 2, y_min: 0, x_max: 3, y_max: 1, lateral_friction: 0.1}
bumps:
  - {name: b, pose: [1, 0, 0], restitution: 0.5}
robots:
  - {name: a, urdf: turtlebot3_burger, pose: [0, 0, 0]}
)",
                                 "lateral.yaml");
  EXPECT_DOUBLE_EQ(w.ground.surface.friction, 0.9);
  EXPECT_EQ(w.ground.surface.lateral_friction, 0.4);
  ASSERT_EQ(w.ground.patches.size(), 2u);
  EXPECT_DOUBLE_EQ(w.ground.patches[0].surface.friction, 0.2);
  EXPECT_FALSE(w.ground.patches[0].surface.lateral_friction.has_value());
  EXPECT_DOUBLE_EQ(w.ground.patches[1].surface.friction, 0.9);
  EXPECT_EQ(w.ground.patches[1].surface.lateral_friction, 0.1);
  ASSERT_EQ(w.bumps.size(), 1u);
  EXPECT_EQ(w.bumps[0].surface.lateral_friction, 0.4);
  EXPECT_NE(ErrorOf("duration: 1\nground: {lateral_friction: 0.5}\nrobots: [{name: a, pose: [0, 0, 0]}]\n")
                .find("bad.yaml:2: ground: only with engine: bullet"),
            std::string::npos);
}


// `metrics:` holds the summary's settling and divergence settings, each
// range-checked at its line.
// avoid.feasibility_margin: 0.1 % of l13 + l23 unless given; a margin
// below the noise of the sensor's leader-obstacle distance is warned about.
TEST(WorldFile, AvoidReadsTheFeasibilityMargin) {
  const std::string avoiding = std::string(kGood) +
                               "    avoid: {obstacles: [rock], trigger_range: 1, release_range: 2, "
                               "desired: {l13: 1, l23: 3}MARGIN}\nobstacles:\n  - name: rock\n    pose: [2, 2, 0]\n";
  auto with = [&](const std::string& margin) {
    std::string text = avoiding;
    return ParseWorld(text.replace(text.find("MARGIN"), 6, margin), "good.yaml");
  };
  const WorldSpec defaults = with("");
  ASSERT_TRUE(defaults.links[0].avoid);
  EXPECT_DOUBLE_EQ(defaults.links[0].avoid->switching.feasibility_margin, 0.004);
  EXPECT_DOUBLE_EQ(defaults.links[0].avoid->target().l13, 1.0);
  EXPECT_DOUBLE_EQ(defaults.links[0].avoid->target().l23, 3.0);
  // The sensor's range noise, 0.01: 3 sqrt(2) 0.01 = 0.042 on the distance.
  const std::vector<std::string> warnings = WorldWarnings(defaults);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("good.yaml:14:"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("avoid.feasibility_margin 0.004 is below the noise"), std::string::npos) << warnings[0];
  const WorldSpec given = with(", feasibility_margin: 0.05");
  EXPECT_DOUBLE_EQ(given.links[0].avoid->switching.feasibility_margin, 0.05);
  EXPECT_TRUE(WorldWarnings(given).empty());
}

TEST(WorldFile, MetricsSettingsAreReadAndChecked) {
  const std::string good = std::string(kGood) +
                           "metrics:\n  settling_fraction: 0.05\n  settling_tolerance: {l: 0.01, psi: 0.02}\n"
                           "  max_error: {l: 5}\n  max_tilt: pi/4\n";
  const WorldSpec w = ParseWorld(good, "good.yaml");
  EXPECT_EQ(w.metrics.settling_fraction, 0.05);
  EXPECT_EQ(w.metrics.settling_tolerance, (std::map<std::string, double>{{"l", 0.01}, {"psi", 0.02}}));
  EXPECT_EQ(w.metrics.max_error, (std::map<std::string, double>{{"l", 5.0}}));
  EXPECT_DOUBLE_EQ(w.metrics.max_tilt, std::numbers::pi / 4);
  const WorldSpec defaults = ParseWorld(kGood, "good.yaml");
  EXPECT_EQ(defaults.metrics.settling_fraction, 0.02);
  EXPECT_TRUE(defaults.metrics.settling_tolerance.empty());
  EXPECT_TRUE(defaults.metrics.max_error.empty());
  EXPECT_DOUBLE_EQ(defaults.metrics.max_tilt, std::numbers::pi / 3);
  const int line = 18;  // the line after kGood's last
  struct Case {
    std::string metrics, expected;
  };
  for (const Case& c : std::vector<Case>{
           {"{settling_fraction: 1}", ":18: metrics.settling_fraction: expected a fraction in [0, 1), got 1"},
           {"{settling_fraction: -0.1}", "metrics.settling_fraction: expected a value in [0, 1], got -0.1"},
           {"{settling_tolerance: {l: 0}}", "metrics.settling_tolerance.l: expected a value in [1e-09, 1000000], got 0"},
           {"{settling_tolerance: {x: 1}}", "metrics.settling_tolerance.x: unknown key (known here: l, l13, l23, psi)"},
           {"{max_error: {psi: -1}}", "metrics.max_error.psi: expected a value in [1e-09, 1000000]"},
           {"{max_tilt: 4}", "metrics.max_tilt: expected a value in [1e-06, 3.141592653589793], got 4"},
           {"{settle: 1}", "metrics.settle: unknown key"},
       }) {
    const std::string e = ErrorOf(std::string(kGood) + "metrics: " + c.metrics + "\n");
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.metrics << ": " << e;
    EXPECT_EQ(e.rfind("bad.yaml:" + std::to_string(line) + ":", 0), 0u) << e;
  }
}

}  // namespace
}  // namespace formation
