#include "formation/controllers/formation_model.h"

#include <cmath>
#include <numbers>

#include "formation/core/geometry.h"

namespace formation {

LPsiGeometry LPsiFromPoses(const Pose2& leader, const Pose2& follower, double d) {
  const Pose2 c = ReferencePoint(follower, d);
  LPsiGeometry g;
  g.l = std::hypot(c.x - leader.x, c.y - leader.y);
  const double direction = std::atan2(c.y - leader.y, c.x - leader.x);
  g.psi = WrapAngle(direction - leader.theta);
  g.gamma1 = WrapAngle(direction - follower.theta);
  return g;
}

LLGeometry LLFromPoses(const Pose2& leader1, const Pose2& leader2, const Pose2& follower, double d) {
  const LPsiGeometry a = LPsiFromPoses(leader1, follower, d);
  const LPsiGeometry b = LPsiFromPoses(leader2, follower, d);
  return {a.l, b.l, a.psi, b.psi, a.gamma1, b.gamma1};
}

LPsiGeometry LPsiFromObservation(const TargetObservation& leader) {
  LPsiGeometry g;
  g.l = leader.range;
  g.gamma1 = WrapAngle(leader.bearing + std::numbers::pi);
  g.psi = WrapAngle(g.gamma1 - leader.rel_heading);
  return g;
}

LLGeometry LLFromObservations(const TargetObservation& leader1, const TargetObservation& leader2) {
  const LPsiGeometry a = LPsiFromObservation(leader1);
  const LPsiGeometry b = LPsiFromObservation(leader2);
  return {a.l, b.l, a.psi, b.psi, a.gamma1, b.gamma1};
}

Eigen::Matrix2d LPsiG(const LPsiGeometry& g, double d) {
  const double c = std::cos(g.gamma1), s = std::sin(g.gamma1);
  Eigen::Matrix2d G;
  G << c, d * s, -s / g.l, d * c / g.l;
  return G;
}

Eigen::Matrix2d LPsiLeaderMatrix(const LPsiGeometry& g) {
  Eigen::Matrix2d F;
  F << -std::cos(g.psi), 0.0, std::sin(g.psi) / g.l, -1.0;
  return F;
}

Eigen::Matrix2d LPsiM(const LPsiGeometry& g, double d) {
  // G^-1 in closed form: (l / d) [[d cos g1 / l, -d sin g1], [sin g1 / l, cos g1]].
  const double c = std::cos(g.gamma1), s = std::sin(g.gamma1);
  Eigen::Matrix2d M;
  M << c, -g.l * s, s / d, g.l * c / d;
  return M;
}

Eigen::Matrix2d LPsiN(const LPsiGeometry& g, double d) { return LPsiM(g, d) * LPsiLeaderMatrix(g); }

Eigen::Vector2d LPsiRate(const LPsiGeometry& g, double d, const Eigen::Vector2d& follower_vw,
                         const Eigen::Vector2d& leader_vw) {
  return LPsiG(g, d) * follower_vw + LPsiLeaderMatrix(g) * leader_vw;
}

Eigen::Matrix2d LLG(const LLGeometry& g, double d) {
  Eigen::Matrix2d G;
  G << std::cos(g.gamma1), d * std::sin(g.gamma1), std::cos(g.gamma2), d * std::sin(g.gamma2);
  return G;
}

Eigen::Matrix2d LLLeaderMatrix(const LLGeometry& g) {
  Eigen::Matrix2d F = Eigen::Matrix2d::Zero();
  F(0, 0) = -std::cos(g.psi13);
  F(1, 1) = -std::cos(g.psi23);
  return F;
}

Eigen::Matrix2d LLM(const LLGeometry& g, double d) { return LLG(g, d).inverse(); }
Eigen::Matrix2d LLN(const LLGeometry& g, double d) { return LLM(g, d) * LLLeaderMatrix(g); }

Eigen::Vector2d LLRate(const LLGeometry& g, double d, const Eigen::Vector2d& follower_vw,
                       const Eigen::Vector2d& leaders_v) {
  return LLG(g, d) * follower_vw + LLLeaderMatrix(g) * leaders_v;
}

}  // namespace formation
