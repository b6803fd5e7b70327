#include "formation/controllers/second_order_law.h"

#include <cmath>
#include <stdexcept>

#include "formation/core/geometry.h"
#include "formation/controllers/law_api.h"

namespace formation {
namespace {

// Layout of ControllerState::adaptive for this law.
constexpr int kTheta = 0;  // theta_hat, 3 entries
constexpr int kEps = 3;
constexpr int kRho = 4;    // rho_hat at the last update (for logs)

class SecondOrderLaw final : public Controller {
 public:
  SecondOrderLaw(FormationKind kind, SecondOrderVariant variant, const SecondOrderGains& gains,
                 const Eigen::Vector2d& q_desired, double d)
      : kind_(kind), variant_(variant), gains_(gains), q_desired_(q_desired), d_(d) {}

  FormationKind kind() const override { return kind_; }
  Command::Mode command_mode() const override { return Command::Mode::kAcceleration; }
  ControllerState InitialState() const override {
    ControllerState s;
    s.adaptive.segment<3>(kTheta) = gains_.theta_hat0;
    s.adaptive(kEps) = gains_.eps0;
    s.adaptive(kRho) = gains_.theta_hat0(0);
    s.last_command = {Command::Mode::kAcceleration, 0.0, 0.0};
    return s;
  }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override {
    return {{"theta_hat0", "mixed", "theta_hat[0], weight of 1 in rho_hat = s theta_hat (eqs. 25, 28)"},
            {"theta_hat1", "mixed", "theta_hat[1], weight of |e| in rho_hat (eqs. 25, 28)"},
            {"theta_hat2", "mixed", "theta_hat[2], weight of |e|^2 in rho_hat (eqs. 25, 28)"},
            {"eps", "mixed", "eps of the robust term V_R, eps' = -k_eps eps (eq. 24)"},
            {"rho_hat", "mixed", "rho_hat = s theta_hat at the last update (eq. 25)"}};
  }

  ControlOutput Update(const ControlInput& in, ControllerState& state) const override {
    ControlOutput out;
    if (HoldIfNoFreshSample(in, kind_, state, out)) return out;
    const MeasuredModel m = Measure(in.measurement, kind_, d_);
    out.q = m.q;
    out.q_rate = m.q_rate;
    out.q_rate_valid = m.rates_valid;
    if (!m.rates_valid) {  // e' needs two samples
      out.status = ControlStatus::kHoldNoSample;
      out.command = {Command::Mode::kAcceleration, 0.0, 0.0};
      state.last_command = out.command;
      return out;
    }
    const double dt = std::isnan(state.last_update) ? 0.0 : in.t - state.last_update;
    state.last_update = in.t;
    if (m.range_min < gains_.min_range) {
      out.status = ControlStatus::kTooClose;
      out.command = {Command::Mode::kAcceleration, 0.0, 0.0};
      state.last_command = out.command;
      return out;
    }

    Eigen::Vector2d e = q_desired_ - m.q;  // eq. (22): e = q_d - q
    if (kind_ == FormationKind::kLPsi) e(1) = WrapAngle(e(1));
    const Eigen::Vector2d e_rate = -m.q_rate;  // q_d constant
    const Eigen::Vector2d r = e_rate + gains_.lambda_r.cwiseProduct(e);
    const double e_norm = e.norm(), r_norm = r.norm();
    const Eigen::Vector3d s{1.0, e_norm, e_norm * e_norm};                // eq. (26)
    Eigen::Vector3d theta_hat = state.adaptive.segment<3>(kTheta);
    double eps = state.adaptive(kEps);
    const double rho = s.dot(theta_hat);                                   // eq. (25)
    const Eigen::Vector2d v_r = r * rho * rho / (rho * r_norm + eps);      // eq. (23)
    Eigen::Vector2d u = gains_.k.cwiseProduct(r) + v_r;                    // eq. (22)

    out.status = ControlStatus::kOk;
    if (variant_ == SecondOrderVariant::kMapped) {
      const Inverse inv = InvertG(m, kind_, d_, gains_.singular_sine);
      if (inv.near_singular) out.status = ControlStatus::kNearSingular;
      u = inv.G_inv * u;
    }

    // Adaptation (28), with optional leakage, and eps (24), over dt.
    theta_hat += dt * gains_.gamma * (s * r_norm - gains_.sigma * theta_hat);
    eps *= std::exp(-gains_.k_eps * dt);
    state.adaptive.segment<3>(kTheta) = theta_hat;
    state.adaptive(kEps) = eps;
    state.adaptive(kRho) = rho;

    out.command = {Command::Mode::kAcceleration, u(0), u(1)};
    FlagNonFinite(out);
    state.last_command = out.command;
    return out;
  }

 private:
  FormationKind kind_;
  SecondOrderVariant variant_;
  SecondOrderGains gains_;
  Eigen::Vector2d q_desired_;
  double d_;
};

}  // namespace

std::unique_ptr<Controller> MakeSecondOrderLaw(FormationKind kind, SecondOrderVariant variant,
                                               const SecondOrderGains& g, const Eigen::Vector2d& q_desired,
                                               double d) {
  RequirePositive("k[0]", g.k(0));
  RequirePositive("k[1]", g.k(1));
  RequirePositive("lambda_r[0]", g.lambda_r(0));
  RequirePositive("lambda_r[1]", g.lambda_r(1));
  RequirePositive("k_eps", g.k_eps);
  RequirePositive("eps0", g.eps0);
  RequirePositive("gamma", g.gamma);
  for (int i = 0; i < 3; ++i) {
    RequireFinite("theta_hat0", g.theta_hat0(i));
    if (g.theta_hat0(i) < 0.0) throw std::invalid_argument("theta_hat0 entries must be >= 0");
  }
  RequireFinite("sigma", g.sigma);
  if (g.sigma < 0.0) throw std::invalid_argument("sigma = " + FormatNumber(g.sigma) + ": expected a value >= 0");
  RequireLinkGeometry(kind, g.min_range, g.singular_sine, q_desired, d);
  return std::make_unique<SecondOrderLaw>(kind, variant, g, q_desired, d);
}

std::string SecondOrderConfig::variant() const {
  return form == SecondOrderVariant::kPublished ? "published" : "mapped";
}

std::unique_ptr<Controller> SecondOrderConfig::Make(const LinkContext& link) const {
  return MakeSecondOrderLaw(link.kind, form, gains, DesiredPair(link), link.d);
}

LawInfo SecondOrderLawInfo() {
  return {"second_order", "the paper's second-order robust adaptive law, eqs. (22)-(28) (variants published, mapped)",
          [](LawKeys& r) -> std::shared_ptr<const LawConfig> {
            using namespace law_ranges;
            const std::string variant = r.String("variant", "mapped");
            SecondOrderVariant v{};
            if (variant == "published") v = SecondOrderVariant::kPublished;
            else if (variant == "mapped") v = SecondOrderVariant::kMapped;
            else r.Fail("variant", "unknown second_order variant '" + variant + "' (known: published, mapped)");
            SecondOrderGains g;
            g.k = r.Pair("k", g.k, kGain);
            g.lambda_r = r.Pair("lambda_r", g.lambda_r, kGain);
            g.k_eps = r.Number("k_eps", g.k_eps, kGain);
            g.eps0 = r.Number("eps0", g.eps0, kGain);
            g.gamma = r.Number("gamma", g.gamma, kGain);
            if (r.Has("theta_hat0")) {
              const std::vector<double> t = r.Numbers("theta_hat0", 3, kNonNegativeGain);
              g.theta_hat0 = {t[0], t[1], t[2]};
            }
            g.sigma = r.Number("sigma", g.sigma, kNonNegativeGain);
            g.min_range = r.Number("min_range", g.min_range, kMinRange);
            g.singular_sine = r.Number("singular_sine", g.singular_sine, kFraction);
            return std::make_shared<SecondOrderConfig>(v, g);
          }};
}

}  // namespace formation
