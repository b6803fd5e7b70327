// A plugin for the trust tests: the moment it is loaded, before any entry
// point is called, its constructor writes the file FORMATION_TEST_PLUGIN_MARK
// names. Registers `plugin_mark`, a law that stands still.
#include <cstdio>
#include <cstdlib>

#include "formation/controllers/law_api.h"

namespace {

__attribute__((constructor)) void MarkLoaded() {
  if (const char* path = std::getenv("FORMATION_TEST_PLUGIN_MARK")) {
    if (std::FILE* f = std::fopen(path, "w")) {
      std::fputs("loaded\n", f);
      std::fclose(f);
    }
  }
}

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
  std::unique_ptr<formation::Controller> Make(const formation::LinkContext& link) const override {
    return std::make_unique<Still>(link);
  }
};

void RegisterLaws(formation::LawRegistry& registry) {
  registry.Add({"plugin_mark", "stands still (a trust test)", [](formation::LawKeys&) {
                  return std::shared_ptr<const formation::LawConfig>(std::make_shared<StillConfig>());
                }});
}

}  // namespace

FORMATION_LAW_PLUGIN(RegisterLaws)
