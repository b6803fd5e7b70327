#include "formation/controllers/distance_gradient_law.h"

#include <cmath>
#include <stdexcept>

#include "formation/controllers/law_api.h"

namespace formation {
namespace {

class DistanceGradientLaw final : public Controller {
 public:
  DistanceGradientLaw(const DistanceGradientGains& gains, const LinkContext& link) : gains_(gains), link_(link) {}

  FormationKind kind() const override { return FormationKind::kGraph; }
  Command::Mode command_mode() const override { return Command::Mode::kVelocity; }
  ControllerState InitialState() const override { return {}; }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override {
    return {};
  }

  ControlOutput Update(const ControlInput& in, ControllerState& state) const override {
    ControlOutput out;
    const int n = link_.num_targets();
    if (HoldIfNoFreshSample(in, n, state, out)) return out;
    state.last_update = in.t;
    out.q.resize(n);
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    bool too_close = false;
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d z = RelativePoint(in.measurement.targets[j], link_.neighbour_d[static_cast<std::size_t>(j)]);
      const double dist = z.norm();
      out.q(j) = dist;
      too_close = too_close || dist < gains_.min_range;
      u += gains_.k * (z.squaredNorm() - link_.desired(j) * link_.desired(j)) * z;
    }
    if (too_close) {
      out.status = ControlStatus::kTooClose;
      out.command = {Command::Mode::kVelocity, 0.0, 0.0};
    } else {
      if (u.norm() > gains_.max_speed) u *= gains_.max_speed / u.norm();
      out.command = PointVelocityCommand(u, link_.d);
    }
    state.last_command = out.command;
    return out;
  }

 private:
  DistanceGradientGains gains_;
  LinkContext link_;
};

}  // namespace

std::unique_ptr<Controller> DistanceGradientConfig::Make(const LinkContext& link) const {
  if (link.kind != FormationKind::kGraph)
    throw std::invalid_argument("distance_gradient keeps a graph link (neighbours: with desired: {distances: ...}), "
                                "not an l-psi or l-l link");
  RequirePositive("k", gains.k);
  if (!(gains.max_speed > 0.0)) throw std::invalid_argument("max_speed: expected a value > 0");
  RequirePositive("min_range", gains.min_range);
  RequirePositive("d", link.d);
  if (link.num_targets() < 1 || link.desired.size() != link.num_targets())
    throw std::invalid_argument("a graph link needs one desired distance per neighbour");
  for (Eigen::Index j = 0; j < link.desired.size(); ++j) RequirePositive("desired.distances", link.desired(j));
  return std::make_unique<DistanceGradientLaw>(gains, link);
}

LawInfo DistanceGradientLawInfo() {
  return {"distance_gradient", "gradient distance-based formation control on a graph link (Oh, Park and Ahn 2015)",
          [](LawKeys& r) -> std::shared_ptr<const LawConfig> {
            using namespace law_ranges;
            DistanceGradientGains g;
            g.k = r.Number("k", g.k, kGain);
            g.max_speed = r.Number("max_speed", g.max_speed, kGain);
            g.min_range = r.Number("min_range", g.min_range, kMinRange);
            return std::make_shared<DistanceGradientConfig>(g);
          }};
}

}  // namespace formation
