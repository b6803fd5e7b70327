#include "formation/controllers/first_order_law.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "formation/core/geometry.h"
#include "formation/controllers/law_api.h"

namespace formation {
namespace {

class FirstOrderLaw final : public Controller {
 public:
  FirstOrderLaw(FormationKind kind, FirstOrderVariant variant, const FirstOrderGains& gains,
                const Eigen::Vector2d& q_desired, double d)
      : kind_(kind), variant_(variant), gains_(gains), q_desired_(q_desired), d_(d) {}

  FormationKind kind() const override { return kind_; }
  Command::Mode command_mode() const override { return Command::Mode::kVelocity; }
  ControllerState InitialState() const override {
    ControllerState s;
    s.adaptive.head<2>() = gains_.gamma_bar0;
    return s;
  }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override {
    return {{"gamma_bar0", "m/s", "gamma_bar[0], the adaptive estimate subtracted from v (eqs. 17, 18)"},
            {"gamma_bar1", "rad/s", "gamma_bar[1], the adaptive estimate subtracted from w (eqs. 17, 18)"}};
  }

  ControlOutput Update(const ControlInput& in, ControllerState& state) const override {
    ControlOutput out;
    if (HoldIfNoFreshSample(in, kind_, state, out)) return out;
    const MeasuredModel m = Measure(in.measurement, kind_, d_);
    out.q = m.q;
    out.q_rate = m.q_rate;
    out.q_rate_valid = m.rates_valid;
    const double dt = std::isnan(state.last_update) ? 0.0 : in.t - state.last_update;
    state.last_update = in.t;

    if (m.range_min < gains_.min_range) {
      out.status = ControlStatus::kTooClose;
      out.command = {Command::Mode::kVelocity, 0.0, 0.0};
      state.last_command = out.command;
      return out;
    }
    const Inverse inv = InvertG(m, kind_, d_, gains_.singular_sine);
    out.status = inv.near_singular ? ControlStatus::kNearSingular : ControlStatus::kOk;

    Eigen::Vector2d q_err = m.q - q_desired_;
    if (kind_ == FormationKind::kLPsi) q_err(1) = WrapAngle(q_err(1));
    Eigen::Vector2d gamma_bar = state.adaptive.head<2>();
    // Eq. (17), with q_d' = 0 (a constant desired formation).
    const Eigen::Vector2d u = -(inv.G_inv * (gains_.lambda.asDiagonal() * q_err)) - gamma_bar;
    // Eq. (18), integrated over the time since the previous update.
    Eigen::Vector2d rate = m.G.transpose() * q_err;
    if (variant_ == FirstOrderVariant::kPublished) rate -= q_err;
    gamma_bar += gains_.adaptation_rate * dt * rate;
    gamma_bar = gamma_bar.cwiseMax(-gains_.gamma_bar_max).cwiseMin(gains_.gamma_bar_max);
    state.adaptive.head<2>() = gamma_bar;

    out.command = {Command::Mode::kVelocity, u(0), u(1)};
    FlagNonFinite(out);
    state.last_command = out.command;
    return out;
  }

 private:
  FormationKind kind_;
  FirstOrderVariant variant_;
  FirstOrderGains gains_;
  Eigen::Vector2d q_desired_;
  double d_;
};

}  // namespace

std::unique_ptr<Controller> MakeFirstOrderLaw(FormationKind kind, FirstOrderVariant variant,
                                              const FirstOrderGains& gains, const Eigen::Vector2d& q_desired,
                                              double d) {
  RequirePositive("lambda[0]", gains.lambda(0));
  RequirePositive("lambda[1]", gains.lambda(1));
  RequireFinite("gamma_bar0[0]", gains.gamma_bar0(0));
  RequireFinite("gamma_bar0[1]", gains.gamma_bar0(1));
  RequirePositive("adaptation_rate", gains.adaptation_rate);
  if (!(gains.gamma_bar_max > 0.0))
    throw std::invalid_argument("gamma_bar_max = " + FormatNumber(gains.gamma_bar_max) + ": expected a value > 0");
  RequireLinkGeometry(kind, gains.min_range, gains.singular_sine, q_desired, d);
  return std::make_unique<FirstOrderLaw>(kind, variant, gains, q_desired, d);
}

std::string FirstOrderConfig::variant() const {
  return form == FirstOrderVariant::kPublished ? "published" : "lyapunov";
}

std::unique_ptr<Controller> FirstOrderConfig::Make(const LinkContext& link) const {
  return MakeFirstOrderLaw(link.kind, form, gains, DesiredPair(link), link.d);
}

LawInfo FirstOrderLawInfo() {
  return {"first_order", "the paper's first-order robust adaptive law, eqs. (17)-(18) (variants published, lyapunov)",
          [](LawKeys& r) -> std::shared_ptr<const LawConfig> {
            using namespace law_ranges;
            const std::string variant = r.String("variant", "lyapunov");
            FirstOrderVariant v{};
            if (variant == "published") v = FirstOrderVariant::kPublished;
            else if (variant == "lyapunov") v = FirstOrderVariant::kLyapunov;
            else r.Fail("variant", "unknown first_order variant '" + variant + "' (known: published, lyapunov)");
            FirstOrderGains g;
            g.lambda = r.Pair("lambda", g.lambda, kGain);
            g.gamma_bar0 = r.Pair("gamma_bar0", g.gamma_bar0, kSignedGain);
            g.adaptation_rate = r.Number("adaptation_rate", g.adaptation_rate, kGain);
            g.min_range = r.Number("min_range", g.min_range, kMinRange);
            g.singular_sine = r.Number("singular_sine", g.singular_sine, kFraction);
            g.gamma_bar_max = r.Number("gamma_bar_max", g.gamma_bar_max, kGain);
            return std::make_shared<FirstOrderConfig>(v, g);
          }};
}

}  // namespace formation
