#include "formation/controllers/second_order_law.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>

#include "formation/core/geometry.h"

namespace formation {
namespace {

constexpr double kPi = std::numbers::pi;

TargetObservation LeaderAt(double l, double psi, double gamma1, double l_rate = 0.0, double psi_rate = 0.0) {
  TargetObservation o;
  o.status = SampleStatus::kOk;
  o.range = l;
  o.bearing = WrapAngle(gamma1 - kPi);
  o.rel_heading = WrapAngle(gamma1 - psi);
  o.range_rate = l_rate;
  o.bearing_rate = psi_rate;  // with rel_heading_rate = 0, psi' = bearing'
  o.rates_valid = true;
  return o;
}

ControlInput InputWith(double t, const TargetObservation& o) {
  ControlInput in;
  in.t = t;
  in.measurement.fresh = true;
  in.measurement.num_targets = 1;
  in.measurement.targets[0] = o;
  return in;
}

TEST(SecondOrderLaw, PublishedCommandIsEquations22To28) {
  SecondOrderGains g;  // the paper's: K = diag(1, 2), gamma = 4, theta(0) = (1, 2, 3), eps(0) = 1
  const Eigen::Vector2d q_d{1.0, 2 * kPi / 3};
  auto law = MakeSecondOrderLaw(FormationKind::kLPsi, SecondOrderVariant::kPublished, g, q_d, 0.1);
  ControllerState state = law->InitialState();
  const double l = 0.9, psi = 2.0, l_rate = 0.05, psi_rate = -0.1;
  const ControlOutput out = law->Update(InputWith(0.0, LeaderAt(l, psi, 2.5, l_rate, psi_rate)), state);
  const Eigen::Vector2d e = q_d - Eigen::Vector2d{l, psi};
  const Eigen::Vector2d r = -Eigen::Vector2d{l_rate, psi_rate} + e;
  const double rho = 1.0 + 2.0 * e.norm() + 3.0 * e.squaredNorm();
  const Eigen::Vector2d u = g.k.cwiseProduct(r) + r * rho * rho / (rho * r.norm() + 1.0);
  EXPECT_EQ(out.command.mode, Command::Mode::kAcceleration);
  EXPECT_NEAR(out.command.a, u(0), 1e-12);
  EXPECT_NEAR(out.command.b, u(1), 1e-12);
  EXPECT_NEAR(state.adaptive(4), rho, 1e-12);  // rho_hat logged
}

TEST(SecondOrderLaw, AdaptationAndEpsFollowTheirLaws) {
  SecondOrderGains g;
  g.sigma = 0.0;
  auto law = MakeSecondOrderLaw(FormationKind::kLPsi, SecondOrderVariant::kMapped, g, Eigen::Vector2d{1, 2}, 0.1);
  ControllerState state = law->InitialState();
  const TargetObservation o = LeaderAt(0.8, 1.8, 2.3, 0.0, 0.0);
  law->Update(InputWith(0.0, o), state);
  const Eigen::Vector3d theta0 = state.adaptive.head<3>();
  const double dt = 1e-3;
  law->Update(InputWith(dt, o), state);
  const Eigen::Vector2d e = Eigen::Vector2d{1, 2} - Eigen::Vector2d{0.8, 1.8};
  const double r_norm = e.norm();  // e' = 0
  const Eigen::Vector3d s{1.0, e.norm(), e.squaredNorm()};
  EXPECT_TRUE(state.adaptive.head<3>().isApprox(theta0 + dt * g.gamma * s * r_norm, 1e-12));
  EXPECT_NEAR(state.adaptive(3), std::exp(-g.k_eps * dt), 1e-12);
  // theta_hat never decreases without leakage.
  EXPECT_TRUE((state.adaptive.head<3>().array() >= theta0.array()).all());
}

TEST(SecondOrderLaw, LeakagePullsThetaHatBack) {
  SecondOrderGains g;
  g.sigma = 10.0;
  auto law = MakeSecondOrderLaw(FormationKind::kLPsi, SecondOrderVariant::kMapped, g, Eigen::Vector2d{1, 2}, 0.1);
  ControllerState state = law->InitialState();
  const TargetObservation at_rest = LeaderAt(1.0, 2.0, 2.3);  // e = 0, r = 0
  for (int k = 0; k <= 100; ++k) law->Update(InputWith(k * 1e-3, at_rest), state);
  EXPECT_LT(state.adaptive(2), 3.0);  // decays from theta_hat0 = (1, 2, 3)
}

TEST(SecondOrderLaw, PrintedLoopGainIsUnstableBehindTheLeader) {
  // At psi_d = 2 pi / 3 the follower is behind (cos g1 < 0 near the
  // formation) and -G K has an eigenvalue with positive real part; mapped
  // through G^-1 the loop gain is -K.
  const double d = 0.05, l = 0.5;
  const Eigen::Matrix2d K = Eigen::Vector2d{1.0, 2.0}.asDiagonal();
  for (double th12 : {0.0, 0.3, -0.3}) {
    const LPsiGeometry g{l, 2 * kPi / 3, 2 * kPi / 3 + th12};
    const Eigen::Matrix2d loop = -LPsiG(g, d) * K;
    const double max_real = loop.eigenvalues().real().maxCoeff();
    EXPECT_GT(max_real, 0.0) << "th12 = " << th12;
  }
  // In front of the leader (psi_d = pi / 3, cos g1 > 0) the printed form is stable.
  const LPsiGeometry ahead{l, kPi / 3, kPi / 3};
  EXPECT_LT((-LPsiG(ahead, d) * K).eigenvalues().real().maxCoeff(), 0.0);
}

TEST(SecondOrderLaw, WaitsForRatesAndRejectsBadGains) {
  auto law = MakeSecondOrderLaw(FormationKind::kLPsi, SecondOrderVariant::kMapped, SecondOrderGains{},
                                Eigen::Vector2d{1, 2}, 0.1);
  ControllerState state = law->InitialState();
  TargetObservation first = LeaderAt(0.8, 1.8, 2.3);
  first.rates_valid = false;
  const ControlOutput out = law->Update(InputWith(0.0, first), state);
  EXPECT_EQ(out.status, ControlStatus::kHoldNoSample);
  EXPECT_EQ(out.command.a, 0.0);
  SecondOrderGains bad;
  bad.gamma = -1.0;
  try {
    MakeSecondOrderLaw(FormationKind::kLPsi, SecondOrderVariant::kMapped, bad, Eigen::Vector2d{1, 2}, 0.1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gamma"), std::string::npos);
  }
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

// A rate estimate that overflowed (a diverging run) makes the command
// infinite: the status says non_finite, never ok, for both variants; a
// finite input stays ok. The sensor's q' comes out with the command.
TEST(SecondOrderLaw, NonFiniteOutputsAreNeverOk) {
  for (SecondOrderVariant v : {SecondOrderVariant::kPublished, SecondOrderVariant::kMapped}) {
    auto law = MakeSecondOrderLaw(FormationKind::kLPsi, v, SecondOrderGains{}, {400.0, kPi}, 20.0);
    ControllerState s = law->InitialState();
    const ControlOutput fine = law->Update(InputWith(0.0, LeaderAt(390.0, kPi, 0.0, 1.5, -0.25)), s);
    EXPECT_EQ(fine.status, ControlStatus::kOk);
    EXPECT_TRUE(fine.q_rate_valid);
    EXPECT_DOUBLE_EQ(fine.q_rate(0), 1.5);
    EXPECT_DOUBLE_EQ(fine.q_rate(1), -0.25);
    for (double bad : {1e308, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
      const ControlOutput out = law->Update(InputWith(0.001, LeaderAt(390.0, kPi, 0.0, bad, 0.0)), s);
      EXPECT_FALSE(std::isfinite(out.command.a) && std::isfinite(out.command.b)) << bad;
      EXPECT_EQ(out.status, ControlStatus::kNonFinite) << bad;
      EXPECT_EQ(ToString(out.status), "non_finite");
    }
  }
}

}  // namespace
}  // namespace formation
