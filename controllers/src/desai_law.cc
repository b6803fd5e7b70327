#include "formation/controllers/desai_law.h"

#include <cmath>
#include <stdexcept>

#include "formation/core/geometry.h"
#include "formation/controllers/law_api.h"

namespace formation {
namespace {

class DesaiLaw final : public Controller {
 public:
  DesaiLaw(FormationKind kind, const DesaiGains& gains, const Eigen::Vector2d& q_desired, double d)
      : kind_(kind), gains_(gains), q_desired_(q_desired), d_(d) {}

  FormationKind kind() const override { return kind_; }
  Command::Mode command_mode() const override { return Command::Mode::kVelocity; }
  ControllerState InitialState() const override { return {}; }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override { return {}; }
  bool uses_oracle() const override { return true; }

  ControlOutput Update(const ControlInput& in, ControllerState& state) const override {
    ControlOutput out;
    if (HoldIfNoFreshSample(in, kind_, state, out)) return out;
    if (!in.oracle.valid) throw std::logic_error("the Desai baseline needs the leaders' true speeds");
    const MeasuredModel m = Measure(in.measurement, kind_, d_);
    out.q = m.q;
    out.q_rate = m.q_rate;
    out.q_rate_valid = m.rates_valid;
    state.last_update = in.t;
    if (m.range_min < gains_.min_range) {
      out.status = ControlStatus::kTooClose;
      out.command = {Command::Mode::kVelocity, 0.0, 0.0};
      state.last_command = out.command;
      return out;
    }
    Eigen::Vector2d q_err = m.q - q_desired_;
    Eigen::Vector2d leader_term;
    const Odometry* leaders = in.oracle.leaders;
    if (kind_ == FormationKind::kLPsi) {
      q_err(1) = WrapAngle(q_err(1));
      const LPsiGeometry g = LPsiFromObservation(in.measurement.targets[0]);
      leader_term = LPsiLeaderMatrix(g) * Eigen::Vector2d{leaders[0].v, leaders[0].w};
    } else {
      const LLGeometry g = LLFromObservations(in.measurement.targets[0], in.measurement.targets[1]);
      leader_term = LLLeaderMatrix(g) * Eigen::Vector2d{leaders[0].v, leaders[1].v};
    }
    const Inverse inv = InvertG(m, kind_, d_, gains_.singular_sine);
    out.status = inv.near_singular ? ControlStatus::kNearSingular : ControlStatus::kOk;
    const Eigen::Vector2d u = inv.G_inv * (-(gains_.lambda.asDiagonal() * q_err) - leader_term);
    out.command = {Command::Mode::kVelocity, u(0), u(1)};
    FlagNonFinite(out);
    state.last_command = out.command;
    return out;
  }

 private:
  FormationKind kind_;
  DesaiGains gains_;
  Eigen::Vector2d q_desired_;
  double d_;
};

}  // namespace

std::unique_ptr<Controller> MakeDesaiLaw(FormationKind kind, const DesaiGains& gains,
                                         const Eigen::Vector2d& q_desired, double d) {
  RequirePositive("lambda[0]", gains.lambda(0));
  RequirePositive("lambda[1]", gains.lambda(1));
  RequireLinkGeometry(kind, gains.min_range, gains.singular_sine, q_desired, d);
  return std::make_unique<DesaiLaw>(kind, gains, q_desired, d);
}

std::unique_ptr<Controller> DesaiConfig::Make(const LinkContext& link) const {
  return MakeDesaiLaw(link.kind, gains, DesiredPair(link), link.d);
}

LawInfo DesaiLawInfo() {
  return {"desai", "baseline: Desai, Ostrowski and Kumar's feedback-linearising law, given the leaders' true speeds",
          [](LawKeys& r) -> std::shared_ptr<const LawConfig> {
            using namespace law_ranges;
            DesaiGains g;
            g.lambda = r.Pair("lambda", g.lambda, kGain);
            g.min_range = r.Number("min_range", g.min_range, kMinRange);
            g.singular_sine = r.Number("singular_sine", g.singular_sine, kFraction);
            return std::make_shared<DesaiConfig>(g);
          }};
}

}  // namespace formation
