// The first-order robust adaptive formation law, paper eqs. (17)-(18):
//   u = G^-1 (-Lambda q~ + q_d') - gamma_bar,  q~ = q - q_d,
// for l-psi (u = (v2, w2)) and l-l (u = (v3, w3)), with two adaptive laws:
//   published: gamma_bar' = G^T q~ - q~   (eq. 18 as printed)
//   lyapunov:  gamma_bar' = G^T q~        (the form the proof of eq. 20 needs)
// Why two: with V = |q~|^2/2 + |gamma~|^2/2 and q~' = -Lambda q~ + G (delta -
// gamma_bar), the law gamma_bar' = G^T q~ gives V' = -q~^T Lambda q~ for a
// constant delta. The printed -q~ term adds -gamma~^T q~ to V', a cross term
// of either sign, so the printed proof does not close.
// Reads: the sensor's range/bearing/heading of the leader(s). Writes: (v, w).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>

#include "formation/controllers/controller.h"
#include "formation/controllers/law_registry.h"

namespace formation {

enum class FirstOrderVariant { kPublished, kLyapunov };

struct FirstOrderGains {
  Eigen::Vector2d lambda{1.0, 1.0};      // diagonal of Lambda, > 0
  Eigen::Vector2d gamma_bar0{0.0, 0.0};  // initial gamma_bar
  double adaptation_rate = 1.0;          // scales gamma_bar', > 0 (the paper: 1)
  double min_range = 1e-3;               // m; below it the follower stops (l-psi undefined at l = 0)
  // l-l: |sin(g2 - g1)| below this uses the damped inverse
  // G^T (G G^T + mu^2 I)^-1 with mu = d * singular_sine instead of G^-1.
  double singular_sine = 0.05;
  // Optional projection of gamma_bar onto the box |gamma_bar_i| <= gamma_bar_max
  // (off: infinity). Without it gamma_bar winds up while the wheels saturate
  // and the error cannot shrink, as in long chains of speed-limited robots.
  double gamma_bar_max = std::numeric_limits<double>::infinity();
};

// Throws std::invalid_argument naming the field and value when a gain is
// non-finite or out of range, or d <= 0.
std::unique_ptr<Controller> MakeFirstOrderLaw(FormationKind kind, FirstOrderVariant variant,
                                              const FirstOrderGains& gains, const Eigen::Vector2d& q_desired,
                                              double d);

// `controller: {type: first_order, variant, lambda, gamma_bar0, ...}`.
class FirstOrderConfig final : public LawConfig {
 public:
  FirstOrderConfig(FirstOrderVariant form, const FirstOrderGains& gains) : form(form), gains(gains) {}
  std::string variant() const override;
  std::vector<std::string> AdaptiveNames() const override { return {"gamma_bar0", "gamma_bar1"}; }
  std::unique_ptr<Controller> Make(const LinkContext& link) const override;

  FirstOrderVariant form;
  FirstOrderGains gains;
};
// The registry's entry for `first_order` (reads the keys above).
LawInfo FirstOrderLawInfo();

}  // namespace formation
