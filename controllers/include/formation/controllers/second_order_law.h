// The second-order robust adaptive formation law, paper eqs. (22)-(28), for
// l-psi and l-l, with follower inputs u = (v', w'):
//   e = q_d - q,  r = e' + Lambda_r e,  u_R = K r + V_R,
//   V_R = r rho^2 / (rho |r| + eps),  eps' = -k_eps eps,
//   rho = s theta_hat,  s = (1, |e|, |e|^2),  theta_hat' = gamma s^T |r|.
// e' comes from the sensor's own rate estimates. Variants:
//   published: u = u_R, fed straight to the follower's accelerations, as printed;
//   mapped:    u = G^-1 u_R, with G measured by the sensor.
// Why mapped: near the formation q'' = G u + (leader and curvature terms),
// so r' = -G u + ... and the printed law's loop gain is -G K. For l-psi,
// G K has an eigenvalue with negative real part whenever cos g1 < 0 (the
// follower behind the leader, as at psi_d = 2 pi / 3 in the paper's own
// examples), and the printed law diverges there. Through G^-1 the loop gain
// becomes -K, which the Lyapunov argument of the paper (eqs. 35-44) needs.
// Optional leakage (sigma-modification): theta_hat' = gamma (s^T |r| - sigma theta_hat),
// off by default, for long or noisy runs where theta_hat would only grow.
// Reads: the sensor's range/bearing/heading and their rates. Writes: (v', w').
#pragma once

#include <Eigen/Core>
#include <memory>

#include "formation/controllers/controller.h"
#include "formation/controllers/law_registry.h"

namespace formation {

enum class SecondOrderVariant { kPublished, kMapped };

struct SecondOrderGains {
  Eigen::Vector2d k{1.0, 2.0};          // diagonal of K, > 0 (paper: diag(1, 2))
  Eigen::Vector2d lambda_r{1.0, 1.0};   // diagonal of Lambda_r, > 0 (paper: I)
  double k_eps = 1.0;                    // eps' = -k_eps eps, > 0
  double eps0 = 1.0;                     // eps(0), > 0
  double gamma = 4.0;                    // adaptation gain, > 0
  Eigen::Vector3d theta_hat0{1.0, 2.0, 3.0};  // initial theta_hat, >= 0
  double sigma = 0.0;                    // leakage, >= 0 (0: the paper's law)
  double min_range = 1e-3;               // m; below it: zero acceleration, adaptation frozen
  double singular_sine = 0.05;           // l-l damped inverse threshold (mapped form)
};

// Throws std::invalid_argument naming the field and value on a bad gain.
std::unique_ptr<Controller> MakeSecondOrderLaw(FormationKind kind, SecondOrderVariant variant,
                                               const SecondOrderGains& gains, const Eigen::Vector2d& q_desired,
                                               double d);

// `controller: {type: second_order, variant, k, lambda_r, k_eps, eps0, gamma, theta_hat0, sigma, ...}`.
class SecondOrderConfig final : public LawConfig {
 public:
  SecondOrderConfig(SecondOrderVariant form, const SecondOrderGains& gains) : form(form), gains(gains) {}
  std::string variant() const override;
  std::vector<std::string> AdaptiveNames() const override {
    return {"theta_hat0", "theta_hat1", "theta_hat2", "eps", "rho_hat"};
  }
  std::unique_ptr<Controller> Make(const LinkContext& link) const override;

  SecondOrderVariant form;
  SecondOrderGains gains;
};
LawInfo SecondOrderLawInfo();

}  // namespace formation
