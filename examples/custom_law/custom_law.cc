// A proportional-integral formation law, as a plugin:
//   u = G^-1 (-k_p q~ - k_i z),  z' = q~,
// for l-psi and l-l links, with G measured by the follower's sensor and the
// damped inverse near the l-l singularity. The integral z takes up what a
// moving leader adds to q' (the paper's laws estimate it adaptively instead).
// Reads: the sensor's range, bearing and heading of the leader(s). Writes: (v, w).
// Everything it uses comes from formation/controllers/law_api.h.
#include <formation/controllers/law_api.h>

#include <cmath>
#include <memory>
#include <string>

namespace {

using namespace formation;

struct PiGains {
  Eigen::Vector2d k_p{1.0, 1.0};
  Eigen::Vector2d k_i{0.2, 0.2};
  double z_max = 10.0;          // |z_i| <= z_max (anti-wind-up)
  double singular_sine = 0.05;  // l-l: damped inverse below this |sin(g2 - g1)|
};

class PiLaw final : public Controller {
 public:
  PiLaw(const PiGains& gains, const LinkContext& link) : gains_(gains), link_(link) {}

  FormationKind kind() const override { return link_.kind; }
  Command::Mode command_mode() const override { return Command::Mode::kVelocity; }
  ControllerState InitialState() const override { return {}; }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override {
    return {{"z0", "mixed", "integral of the first error component (anti-wind-up at z_max)"},
            {"z1", "mixed", "integral of the second error component (anti-wind-up at z_max)"}};
  }

  ControlOutput Update(const ControlInput& in, ControllerState& state) const override {
    ControlOutput out;
    if (HoldIfNoFreshSample(in, link_.kind, state, out)) return out;
    const MeasuredModel m = Measure(in.measurement, link_.kind, link_.d);
    out.q = m.q;
    const double dt = std::isnan(state.last_update) ? 0.0 : in.t - state.last_update;
    state.last_update = in.t;
    Eigen::Vector2d e = m.q - DesiredPair(link_);
    if (link_.kind == FormationKind::kLPsi) e(1) = WrapAngle(e(1));
    Eigen::Vector2d z = state.adaptive.head<2>() + dt * e;
    z = z.cwiseMax(-gains_.z_max).cwiseMin(gains_.z_max);
    state.adaptive.head<2>() = z;
    const Inverse inv = InvertG(m, link_.kind, link_.d, gains_.singular_sine);
    out.status = inv.near_singular ? ControlStatus::kNearSingular : ControlStatus::kOk;
    const Eigen::Vector2d u =
        inv.G_inv * (-(gains_.k_p.asDiagonal() * e) - gains_.k_i.asDiagonal() * z);
    out.command = {Command::Mode::kVelocity, u(0), u(1)};
    state.last_command = out.command;
    return out;
  }

 private:
  PiGains gains_;
  LinkContext link_;
};

class PiConfig final : public LawConfig {
 public:
  explicit PiConfig(const PiGains& gains) : gains_(gains) {}
  std::vector<std::string> AdaptiveNames() const override { return {"z0", "z1"}; }
  std::unique_ptr<Controller> Make(const LinkContext& link) const override {
    RequireLinkGeometry(link.kind, 1e-3, gains_.singular_sine, DesiredPair(link), link.d);
    return std::make_unique<PiLaw>(gains_, link);
  }

 private:
  PiGains gains_;
};

void RegisterLaws(LawRegistry& registry) {
  registry.Add({"formation_pi", "a proportional-integral formation law (examples/custom_law)",
                [](LawKeys& keys) -> std::shared_ptr<const LawConfig> {
                  PiGains g;
                  g.k_p = keys.Pair("k_p", g.k_p, KeyRange{1e-6, 1e3});
                  g.k_i = keys.Pair("k_i", g.k_i, KeyRange{0.0, 1e3});
                  g.z_max = keys.Number("z_max", g.z_max, KeyRange{1e-6, 1e6});
                  g.singular_sine = keys.Number("singular_sine", g.singular_sine, KeyRange{1e-6, 1.0});
                  return std::make_shared<PiConfig>(g);
                }});
}

}  // namespace

FORMATION_LAW_PLUGIN(RegisterLaws)
