// A plugin for the loader's tests: registers `plugin_hold`, a law that
// stands still (zero command) and reports q, with one key, `tag`.
#include "formation/controllers/law_api.h"

namespace {

class Still final : public formation::Controller {
 public:
  explicit Still(const formation::LinkContext& link) : link_(link) {}
  formation::FormationKind kind() const override { return link_.kind; }
  formation::Command::Mode command_mode() const override { return formation::Command::Mode::kVelocity; }
  formation::ControllerState InitialState() const override { return {}; }
  std::vector<formation::AdaptiveParameter> AdaptiveParameters() const override { return {}; }
  formation::ControlOutput Update(const formation::ControlInput& in, formation::ControllerState& state) const override {
    formation::ControlOutput out;
    if (formation::HoldIfNoFreshSample(in, link_.kind, state, out)) return out;
    out.q = formation::Measure(in.measurement, link_.kind, link_.d).q;
    return out;
  }

 private:
  formation::LinkContext link_;
};

class StillConfig final : public formation::LawConfig {
 public:
  explicit StillConfig(std::string tag) : tag_(std::move(tag)) {}
  std::string variant() const override { return tag_; }
  std::unique_ptr<formation::Controller> Make(const formation::LinkContext& link) const override {
    formation::RequireLinkGeometry(link.kind, 1e-3, 0.05, formation::DesiredPair(link), link.d);
    return std::make_unique<Still>(link);
  }

 private:
  std::string tag_;
};

void RegisterLaws(formation::LawRegistry& registry) {
  registry.Add({"plugin_hold", "stands still (a plugin test)", [](formation::LawKeys& keys) {
                  return std::shared_ptr<const formation::LawConfig>(
                      std::make_shared<StillConfig>(keys.String("tag", "still")));
                }});
}

}  // namespace

FORMATION_LAW_PLUGIN(RegisterLaws)
