// Baseline: the feedback-linearising formation controller of Desai,
// Ostrowski and Kumar (2001), for l-psi and l-l. It cancels the leaders'
// motion exactly, so it is GIVEN THE LEADERS' TRUE SPEEDS (oracle
// information the paper's laws do without):
//   u = G^-1 (-Lambda q~ - F v_leaders),  so that  q~' = -Lambda q~.
// Reads: the sensor's measurement and the oracle's leader speeds. Writes: (v, w).
#pragma once

#include <Eigen/Core>
#include <memory>

#include "formation/controllers/controller.h"
#include "formation/controllers/law_registry.h"

namespace formation {

struct DesaiGains {
  Eigen::Vector2d lambda{1.0, 1.0};  // diagonal of Lambda, > 0
  double min_range = 1e-3;
  double singular_sine = 0.05;
};

std::unique_ptr<Controller> MakeDesaiLaw(FormationKind kind, const DesaiGains& gains,
                                         const Eigen::Vector2d& q_desired, double d);

// `controller: {type: desai, lambda, min_range, singular_sine}`.
class DesaiConfig final : public LawConfig {
 public:
  explicit DesaiConfig(const DesaiGains& gains) : gains(gains) {}
  std::string variant() const override { return "oracle"; }
  std::unique_ptr<Controller> Make(const LinkContext& link) const override;

  DesaiGains gains;
};
LawInfo DesaiLawInfo();

}  // namespace formation
