// The first-order models against finite differences of simulated geometry:
// over many random poses and inputs, q' from the model equals the central
// difference of q along the exact unicycle motion, to 1e-6 relative.
#include "formation/controllers/formation_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "formation/core/geometry.h"

namespace formation {
namespace {

// Exact unicycle motion over dt (the test's own, independent of the engine).
Pose2 Move(const Pose2& p, double v, double w, double dt) {
  if (w == 0.0) return {p.x + v * dt * std::cos(p.theta), p.y + v * dt * std::sin(p.theta), p.theta};
  return {p.x + v / w * (std::sin(p.theta + w * dt) - std::sin(p.theta)),
          p.y - v / w * (std::cos(p.theta + w * dt) - std::cos(p.theta)), p.theta + w * dt};
}

struct Scenario {
  Pose2 a, b, f;
  Eigen::Vector2d u_a, u_b, u_f;
  double d;
};

Scenario RandomScenario(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pos(-5.0, 5.0), ang(-M_PI, M_PI), vel(-2.0, 2.0), off(0.02, 0.5);
  Scenario s;
  for (;;) {
    s.a = {pos(rng), pos(rng), ang(rng)};
    s.b = {pos(rng), pos(rng), ang(rng)};
    s.f = {pos(rng), pos(rng), ang(rng)};
    s.d = off(rng);
    const Pose2 c = ReferencePoint(s.f, s.d);
    // Keep clear of l -> 0, where psi is undefined.
    if (std::hypot(c.x - s.a.x, c.y - s.a.y) > 0.3 && std::hypot(c.x - s.b.x, c.y - s.b.y) > 0.3) break;
  }
  s.u_a = {vel(rng), vel(rng)};
  s.u_b = {vel(rng), vel(rng)};
  s.u_f = {vel(rng), vel(rng)};
  return s;
}

void ExpectClose(const Eigen::Vector2d& model, const Eigen::Vector2d& fd) {
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(model(k), fd(k), 1e-6 * std::max(1.0, std::abs(fd(k)))) << "component " << k;
}

TEST(FormationModel, LPsiRateMatchesFiniteDifferences) {
  std::mt19937_64 rng(7);
  const double h = 1e-5;
  for (int trial = 0; trial < 2000; ++trial) {
    const Scenario s = RandomScenario(rng);
    auto q_at = [&](double t) {
      const LPsiGeometry g = LPsiFromPoses(Move(s.a, s.u_a(0), s.u_a(1), t), Move(s.f, s.u_f(0), s.u_f(1), t), s.d);
      return Eigen::Vector2d{g.l, g.psi};
    };
    Eigen::Vector2d diff = q_at(h) - q_at(-h);
    diff(1) = WrapAngle(diff(1));
    const Eigen::Vector2d fd = diff / (2 * h);
    const LPsiGeometry g = LPsiFromPoses(s.a, s.f, s.d);
    SCOPED_TRACE(trial);
    ExpectClose(LPsiRate(g, s.d, s.u_f, s.u_a), fd);
  }
}

TEST(FormationModel, LLRateMatchesFiniteDifferences) {
  std::mt19937_64 rng(11);
  const double h = 1e-5;
  for (int trial = 0; trial < 2000; ++trial) {
    const Scenario s = RandomScenario(rng);
    auto q_at = [&](double t) {
      const LLGeometry g = LLFromPoses(Move(s.a, s.u_a(0), s.u_a(1), t), Move(s.b, s.u_b(0), s.u_b(1), t),
                                       Move(s.f, s.u_f(0), s.u_f(1), t), s.d);
      return Eigen::Vector2d{g.l13, g.l23};
    };
    const Eigen::Vector2d fd = (q_at(h) - q_at(-h)) / (2 * h);
    const LLGeometry g = LLFromPoses(s.a, s.b, s.f, s.d);
    SCOPED_TRACE(trial);
    ExpectClose(LLRate(g, s.d, s.u_f, Eigen::Vector2d{s.u_a(0), s.u_b(0)}), fd);
  }
}

TEST(FormationModel, PaperFormMAndNReproduceTheRate) {
  // M q' - N (v1, w1) = u (paper eq. 4) with the verified M = G^-1, N = M F.
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const Scenario s = RandomScenario(rng);
    const LPsiGeometry g = LPsiFromPoses(s.a, s.f, s.d);
    const Eigen::Vector2d q_rate = LPsiRate(g, s.d, s.u_f, s.u_a);
    const Eigen::Vector2d u = LPsiM(g, s.d) * q_rate - LPsiN(g, s.d) * s.u_a;
    EXPECT_NEAR(u(0), s.u_f(0), 1e-9 * std::max(1.0, std::abs(s.u_f(0))));
    EXPECT_NEAR(u(1), s.u_f(1), 1e-9 * std::max(1.0, std::abs(s.u_f(1))));
    EXPECT_NEAR(LPsiG(g, s.d).determinant(), s.d / g.l, 1e-12 * std::max(1.0, s.d / g.l));
    EXPECT_TRUE((LPsiM(g, s.d) * LPsiG(g, s.d)).isIdentity(1e-9));
  }
}

TEST(FormationModel, LLDeterminantVanishesWhenAligned) {
  // Follower C on the line through both leaders: gamma1 = gamma2 (mod pi).
  const Pose2 a{0, 0, 0.3}, b{2, 0, -1.0};
  const double d = 0.1;
  const Pose2 f{-1.0 - d, 0.0, 0.0};  // C = (-1, 0)
  const LLGeometry g = LLFromPoses(a, b, f, d);
  EXPECT_NEAR(std::sin(g.gamma2 - g.gamma1), 0.0, 1e-12);
  EXPECT_NEAR(LLG(g, d).determinant(), 0.0, 1e-12);
}

TEST(FormationModel, ObservationGivesTheSameGeometryAsPoses) {
  // A noiseless sensor at C sees the leader at bearing beta in the body frame.
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const Scenario s = RandomScenario(rng);
    const Pose2 c = ReferencePoint(s.f, s.d);
    TargetObservation obs;
    obs.status = SampleStatus::kOk;
    obs.range = std::hypot(s.a.x - c.x, s.a.y - c.y);
    obs.bearing = WrapAngle(std::atan2(s.a.y - c.y, s.a.x - c.x) - s.f.theta);
    obs.rel_heading = WrapAngle(s.a.theta - s.f.theta);
    const LPsiGeometry from_obs = LPsiFromObservation(obs);
    const LPsiGeometry from_poses = LPsiFromPoses(s.a, s.f, s.d);
    EXPECT_NEAR(from_obs.l, from_poses.l, 1e-12);
    EXPECT_NEAR(WrapAngle(from_obs.psi - from_poses.psi), 0.0, 1e-12);
    EXPECT_NEAR(WrapAngle(from_obs.gamma1 - from_poses.gamma1), 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace formation
