// The first-order formation models (DESIGN.md section 3; paper eqs. 4-7 with
// the sign conventions verified there): q' = G u + f, where u = (v, w) is
// the follower's input and f collects the leaders' motion, which the
// follower cannot measure.
#pragma once

#include <Eigen/Dense>

#include "formation/core/types.h"

namespace formation {

// What a follower keeps: distance and bearing to one leader (l-psi), two
// distances to two leaders (l-l), or a set of neighbours (graph), each seen
// by its relative sensor, with a law that uses them all.
enum class FormationKind { kLPsi, kLL, kGraph };

// A formation state or error: 2 entries for l-psi and l-l, one per neighbour
// for a graph link. Fixed capacity, no heap.
using FormationVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, RelativeMeasurement::kMaxTargets, 1>;

// l-psi: q = (l, psi). C_2 = P_1 + l (cos(th_1 + psi), sin(th_1 + psi));
// gamma1 = th_1 + psi - th_2.
struct LPsiGeometry {
  double l = 0.0;
  double psi = 0.0;
  double gamma1 = 0.0;
};
// l-l: q = (l13, l23) from follower 3's point C_3 to the leaders' axle
// centres; gamma_i = th_i + psi_i3 - th_3.
struct LLGeometry {
  double l13 = 0.0, l23 = 0.0;
  double psi13 = 0.0, psi23 = 0.0;
  double gamma1 = 0.0, gamma2 = 0.0;
};

// Ground-truth geometry from poses (for tests, logs and metrics).
LPsiGeometry LPsiFromPoses(const Pose2& leader, const Pose2& follower, double d);
LLGeometry LLFromPoses(const Pose2& leader1, const Pose2& leader2, const Pose2& follower, double d);

// The same quantities from what the follower's sensor reports. For a target
// seen at bearing beta from C, the direction from the target to C is
// th_follower + beta + pi, so gamma = beta + pi and psi = gamma - th_12.
LPsiGeometry LPsiFromObservation(const TargetObservation& leader);
LLGeometry LLFromObservations(const TargetObservation& leader1, const TargetObservation& leader2);

// l-psi: G = [[cos g1, d sin g1], [-sin g1 / l, d cos g1 / l]], det G = d / l.
Eigen::Matrix2d LPsiG(const LPsiGeometry& g, double d);
// l-psi leader term f = F (v1, w1), F = [[-cos psi, 0], [sin psi / l, -1]].
Eigen::Matrix2d LPsiLeaderMatrix(const LPsiGeometry& g);
// The paper's form (eq. 4): M q' - N (v1, w1) = u, with M = G^-1, N = M F.
Eigen::Matrix2d LPsiM(const LPsiGeometry& g, double d);
Eigen::Matrix2d LPsiN(const LPsiGeometry& g, double d);
// q' for follower input (v2, w2) and leader motion (v1, w1).
Eigen::Vector2d LPsiRate(const LPsiGeometry& g, double d, const Eigen::Vector2d& follower_vw,
                         const Eigen::Vector2d& leader_vw);

// l-l: G = [[cos g1, d sin g1], [cos g2, d sin g2]], det G = d sin(g2 - g1),
// singular when the follower and both leaders are aligned.
Eigen::Matrix2d LLG(const LLGeometry& g, double d);
// l-l leader term f = F (v1, v2), F = diag(-cos psi13, -cos psi23).
Eigen::Matrix2d LLLeaderMatrix(const LLGeometry& g);
Eigen::Matrix2d LLM(const LLGeometry& g, double d);
Eigen::Matrix2d LLN(const LLGeometry& g, double d);
Eigen::Vector2d LLRate(const LLGeometry& g, double d, const Eigen::Vector2d& follower_vw,
                       const Eigen::Vector2d& leaders_v);

}  // namespace formation
