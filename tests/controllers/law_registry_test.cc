// The law registry: a law registered here, in a test, with no core file
// changed, is read from world files with the strict reader's errors, runs,
// and appears in the log and the summary; unknown names list the known ones.
#include "formation/controllers/law_registry.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "formation/controllers/law_api.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

// A proportional l-psi law, u = G^-1 (-k q~), written against law_api.h
// alone. Its one adaptive-state entry integrates |q~| (for the log).
class ProportionalConfig final : public LawConfig {
 public:
  explicit ProportionalConfig(double k) : k_(k) {}
  std::string variant() const override { return "plain"; }
  std::vector<std::string> AdaptiveNames() const override { return {"error_integral"}; }
  std::unique_ptr<Controller> Make(const LinkContext& link) const override;

 private:
  double k_;
};

class Proportional final : public Controller {
 public:
  Proportional(double k, const LinkContext& link) : k_(k), link_(link) {}
  FormationKind kind() const override { return link_.kind; }
  Command::Mode command_mode() const override { return Command::Mode::kVelocity; }
  ControllerState InitialState() const override { return {}; }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override {
    return {{"error_integral", "mixed", "integral of |q~| over time"}};
  }
  ControlOutput Update(const ControlInput& in, ControllerState& state) const override {
    ControlOutput out;
    if (HoldIfNoFreshSample(in, link_.kind, state, out)) return out;
    const MeasuredModel m = Measure(in.measurement, link_.kind, link_.d);
    Eigen::Vector2d e = m.q - DesiredPair(link_);
    e(1) = WrapAngle(e(1));
    const double dt = std::isnan(state.last_update) ? 0.0 : in.t - state.last_update;
    state.last_update = in.t;
    state.adaptive(0) += dt * e.norm();
    const Eigen::Vector2d u = InvertG(m, link_.kind, link_.d, 0.05).G_inv * (-k_ * e);
    out.q = m.q;
    out.command = {Command::Mode::kVelocity, u(0), u(1)};
    state.last_command = out.command;
    return out;
  }

 private:
  double k_;
  LinkContext link_;
};

std::unique_ptr<Controller> ProportionalConfig::Make(const LinkContext& link) const {
  if (link.kind != FormationKind::kLPsi) throw std::invalid_argument("test_proportional keeps l-psi links only");
  RequireLinkGeometry(link.kind, 1e-3, 0.05, DesiredPair(link), link.d);
  return std::make_unique<Proportional>(k_, link);
}

// Registered once for the whole test program.
const bool kRegistered = [] {
  RegisterLaw({"test_proportional", "a proportional law registered by a test",
               [](LawKeys& keys) -> std::shared_ptr<const LawConfig> {
                 return std::make_shared<ProportionalConfig>(keys.Number("gain", 1.0, KeyRange{1e-6, 100.0}));
               }});
  return true;
}();

const char* kWorld = R"(duration: 4
log_rate: 50
robots:
  - name: a
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 0.1}
  - name: b
    pose: [-0.8, 0.3, 0]
    d: 0.05
    sensor: {rate: 50}
formation:
  - follower: b
    leader: a
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: test_proportional, gain: 2}
)";

std::string Replaced(const std::string& from, const std::string& to) {
  std::string text = kWorld;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseWorld(text, "law.yaml");
  } catch (const WorldError& e) {
    return e.what();
  }
  return "";
}

TEST(LawRegistry, ShippedLawsAreRegistered) {
  ASSERT_TRUE(kRegistered);
  for (const char* name : {"first_order", "second_order", "desai"}) EXPECT_NE(FindLaw(name), nullptr) << name;
  EXPECT_EQ(FindLaw("no_such_law"), nullptr);
}

TEST(LawRegistry, ATestLawRunsAndAppearsInTheLogAndSummary) {
  const WorldSpec world = ParseWorld(kWorld, "law.yaml");
  EXPECT_EQ(world.links[0].controller.type(), "test_proportional");
  const std::string out = (std::filesystem::path(::testing::TempDir()) / "law_registry_run").string();
  RunOptions options;
  options.out_dir = out;
  const RunResult result = RunWorld(world, options);
  const auto& link = result.summary["links"][0];
  EXPECT_EQ(link["controller"], "test_proportional");
  EXPECT_EQ(link["variant"], "plain");
  // The law holds the formation: the distance error ends well below its start (0.8 m away).
  EXPECT_LT(std::abs(link["errors"]["l"]["final"].get<double>()), 0.05);
  std::ifstream log(out + "/log.csv");
  std::string header;
  std::getline(log, header);
  EXPECT_NE(header.find(",b.error_integral,"), std::string::npos) << header;
  std::string row, last;
  while (std::getline(log, row)) last = row;
  EXPECT_FALSE(last.empty());
}

TEST(LawRegistry, AnUnknownLawListsTheRegisteredOnes) {
  const std::string message = ErrorOf(Replaced("type: test_proportional", "type: proportionl"));
  EXPECT_NE(message.find("law.yaml:15:"), std::string::npos) << message;
  EXPECT_NE(message.find("unknown controller 'proportionl'"), std::string::npos) << message;
  for (const char* name : {"desai", "first_order", "second_order", "test_proportional"})
    EXPECT_NE(message.find(name), std::string::npos) << message;
}

TEST(LawRegistry, ALawsBadValueAndUnknownKeyNameFileLineAndKey) {
  std::string message = ErrorOf(Replaced("gain: 2", "gain: -2"));
  EXPECT_NE(message.find("law.yaml:15:"), std::string::npos) << message;
  EXPECT_NE(message.find("formation[0].controller.gain"), std::string::npos) << message;
  message = ErrorOf(Replaced("gain: 2", "gian: 2"));
  EXPECT_NE(message.find("law.yaml:15:"), std::string::npos) << message;
  EXPECT_NE(message.find("gian"), std::string::npos) << message;
}

TEST(LawRegistry, ANameRegisteredTwiceIsRefused) {
  EXPECT_THROW(RegisterLaw({"first_order", "again", [](LawKeys&) { return std::shared_ptr<const LawConfig>(); }}),
               std::invalid_argument);
  EXPECT_THROW(RegisterLaw({"", "nameless", [](LawKeys&) { return std::shared_ptr<const LawConfig>(); }}),
               std::invalid_argument);
}

TEST(LawRegistry, AnLlLinkIsRefusedByALawThatKeepsLPsiOnly) {
  std::string text = Replaced("  - name: b\n", "  - name: a2\n    pose: [0, 1, 0]\n  - name: b\n");
  const auto at = text.find("leader: a\n    desired: {l: 0.5, psi: 2*pi/3}");
  text.replace(at, std::string("leader: a\n    desired: {l: 0.5, psi: 2*pi/3}").size(),
               "leaders: [a, a2]\n    desired: {l13: 0.5, l23: 0.5}");
  const std::string message = ErrorOf(text);
  EXPECT_NE(message.find("test_proportional keeps l-psi links only"), std::string::npos) << message;
  EXPECT_NE(message.find("law.yaml:17:"), std::string::npos) << message;
}

}  // namespace
}  // namespace formation
