// Internal to formation_engine_bullet: the friction of one contact point as
// a 2-D block, limited to the Coulomb disc (or ellipse). Used by the
// engine's constraint solver (internal/contact_solver.cc) for each contact's
// two friction rows; free of Bullet so that it can be tested on its own.
#pragma once

#include <Eigen/Core>

namespace formation::internal {

// The friction impulse of one contact when every other row is held: the
// lambda minimising 1/2 lambda^T K lambda + b^T lambda over the ellipse
// (lambda_1 / a1)^2 + (lambda_2 / a2)^2 <= 1, where K (symmetric positive
// definite) is the contact's 2x2 inverse effective mass J M^-1 J^T and
// K lambda + b the slip velocity the impulse leaves. Inside the ellipse it
// stops the slip (K lambda + b = 0: sticking); on its boundary the slip left
// points against the ellipse's outward normal (Kuhn-Tucker: K lambda + b =
// -g grad, g >= 0), which is the principle of maximal dissipation: on the
// disc (a1 = a2) friction opposes the sliding, whatever the basis. A limit
// of 0 frees that direction (the impulse along it is 0, the other clamped).
// Solved exactly: outside, the boundary point by Newton's method on the
// multiplier (as for a trust-region step, More and Sorensen 1983), a few
// iterations.
Eigen::Vector2d CoulombImpulse(const Eigen::Matrix2d& K, const Eigen::Vector2d& b, double a1, double a2);

// `lambda` scaled down onto the ellipse (lambda_1 / a1)^2 + (lambda_2 / a2)^2
// <= 1 if it lies outside (a limit of 0: that component 0). For warm starts.
Eigen::Vector2d ScaleIntoEllipse(const Eigen::Vector2d& lambda, double a1, double a2);

}  // namespace formation::internal
