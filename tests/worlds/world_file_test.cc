// World files: the shipped ones load, and every kind of bad input is
// rejected with a message naming the file, the line and the key.
#include "formation/worlds/world_file.h"

#include <gtest/gtest.h>

#include <numbers>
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
  for (const char* path : {"worlds/default.yaml", "worlds/paper/sim1_first_order.yaml",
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

}  // namespace
}  // namespace formation
