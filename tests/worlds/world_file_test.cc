// World files: the shipped ones load, and every kind of bad input is
// rejected with a message naming the file, the line and the key.
#include "formation/worlds/world_file.h"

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
        BadCase{"NoOffset", Mutated("    d: 0.05\n", ""), {"d > 0", "'b'"}},
        BadCase{"UnknownController", Mutated("type: first_order", "type: pid"), {"bad.yaml:17:", "unknown controller 'pid'", "first_order"}},
        BadCase{"UnknownVariant", Mutated("variant: lyapunov", "variant: magic"), {"bad.yaml:17:", "variant", "published, lyapunov"}},
        BadCase{"BadGain", Mutated("lambda: [1, 2]", "lambda: [-1, 2]"), {"bad.yaml:17:", "lambda[0]", "> 0"}},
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

namespace formation::internal {
std::optional<double> ParseNumberOrPi(const std::string& text);
}

namespace formation {
namespace {

TEST(WorldFile, NumbersMayBeWrittenWithPi) {
  using internal::ParseNumberOrPi;
  constexpr double kPi = std::numbers::pi;
  EXPECT_DOUBLE_EQ(*ParseNumberOrPi("1.5e-3"), 1.5e-3);
  EXPECT_DOUBLE_EQ(*ParseNumberOrPi("pi"), kPi);
  EXPECT_DOUBLE_EQ(*ParseNumberOrPi("-pi/2"), -kPi / 2);
  EXPECT_DOUBLE_EQ(*ParseNumberOrPi("2*pi/3"), 2 * kPi / 3);
  EXPECT_DOUBLE_EQ(*ParseNumberOrPi("2pi/3"), 2 * kPi / 3);
  EXPECT_DOUBLE_EQ(*ParseNumberOrPi("2*pi/3 - 0.05"), 2 * kPi / 3 - 0.05);
  EXPECT_DOUBLE_EQ(*ParseNumberOrPi("pi + 1e-2"), kPi + 1e-2);
  for (const char* bad : {"", "pie", "2**pi", "pi/0", "1 -", "two"}) EXPECT_FALSE(ParseNumberOrPi(bad)) << bad;
}


// `metrics:` holds the summary's settling and divergence settings, each
// range-checked at its line.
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
           {"{settling_fraction: -0.1}", "metrics.settling_fraction: expected a fraction in [0, 1)"},
           {"{settling_tolerance: {l: 0}}", "metrics.settling_tolerance.l: expected a value > 0, got 0"},
           {"{settling_tolerance: {x: 1}}", "metrics.settling_tolerance.x: unknown key (known here: l, l13, l23, psi)"},
           {"{max_error: {psi: -1}}", "metrics.max_error.psi: expected a value > 0"},
           {"{max_tilt: 4}", "metrics.max_tilt: expected an angle in (0, pi] rad, got 4"},
           {"{settle: 1}", "metrics.settle: unknown key"},
       }) {
    const std::string e = ErrorOf(std::string(kGood) + "metrics: " + c.metrics + "\n");
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.metrics << ": " << e;
    EXPECT_EQ(e.rfind("bad.yaml:" + std::to_string(line) + ":", 0), 0u) << e;
  }
}

}  // namespace
}  // namespace formation
