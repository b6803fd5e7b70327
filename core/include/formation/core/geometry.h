// Planar geometry shared by sensing, control and logging.
#pragma once

#include <cmath>
#include <numbers>

#include "formation/core/types.h"

namespace formation {

// Wraps an angle to (-pi, pi].
inline double WrapAngle(double angle) {
  constexpr double kPi = std::numbers::pi;
  if (angle > -kPi && angle <= kPi) return angle;
  double wrapped = std::remainder(angle, 2.0 * kPi);
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

// The sensor/reference point C = P + d (cos theta, sin theta) (paper eq. 1).
inline Pose2 ReferencePoint(const Pose2& pose, double d) {
  return {pose.x + d * std::cos(pose.theta), pose.y + d * std::sin(pose.theta), pose.theta};
}

}  // namespace formation
