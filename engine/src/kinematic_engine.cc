#include "formation/controllers/format.h"
#include "formation/engine/kinematic_engine.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace formation {
namespace {

// Below this |w dt| the arc is replaced by its second-order series, which is
// exact to rounding there and avoids dividing by a vanishing w.
constexpr double kSmallTurn = 1e-6;

bool Clamp(double& value, double bound) {
  if (value > bound) { value = bound; return true; }
  if (value < -bound) { value = -bound; return true; }
  return false;
}

void CheckLimit(double value, const std::string& body, const char* field) {
  if (!(value > 0.0))
    throw std::invalid_argument("body '" + body + "': limit " + field + " = " + FormatNumber(value) +
                                ": expected a value > 0");
}

}  // namespace

Pose2 IntegrateUnicycle(const Pose2& pose, double v, double w, double dt) {
  const double turn = w * dt;
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  double along, across;  // displacement in the body frame at the start of the step
  if (std::abs(turn) < kSmallTurn) {
    along = v * dt * (1.0 - turn * turn / 6.0);
    across = v * dt * turn / 2.0;
  } else {
    along = v / w * std::sin(turn);
    across = v / w * (1.0 - std::cos(turn));
  }
  return {pose.x + c * along - s * across, pose.y + s * along + c * across,
          WrapAngle(pose.theta + turn)};
}

KinematicEngine::KinematicEngine(double time_step, const std::vector<BodySpec>& bodies)
    : time_step_(time_step) {
  if (!(time_step > 0.0) || !std::isfinite(time_step))
    throw std::invalid_argument("time step " + FormatNumber(time_step) + ": expected a finite value > 0");
  state_.reserve(bodies.size());
  for (const BodySpec& b : bodies) {
    CheckLimit(b.limits.v_max, b.name, "v_max");
    CheckLimit(b.limits.w_max, b.name, "w_max");
    CheckLimit(b.limits.a_max, b.name, "a_max");
    CheckLimit(b.limits.alpha_max, b.name, "alpha_max");
    BodyState s;
    s.pose = b.initial;
    s.pose.theta = WrapAngle(b.initial.theta);
    s.v = b.v0;
    s.w = b.w0;
    state_.push_back(s);
    limits_.push_back(b.limits);
    command_.push_back(Command{Command::Mode::kVelocity, b.v0, b.w0});
  }
  saturated_.assign(state_.size(), 0);
}

void KinematicEngine::ApplyCommand(int body, const Command& command) { command_[body] = command; }

void KinematicEngine::Step() {
  const double dt = time_step_;
  for (std::size_t i = 0; i < state_.size(); ++i) {
    BodyState& s = state_[i];
    const DriveLimits& lim = limits_[i];
    const Command& cmd = command_[i];
    bool clipped = false;
    // The acceleration over this step, from the command and the limits.
    double dv, dw;
    if (cmd.mode == Command::Mode::kVelocity) {
      double v_target = cmd.a, w_target = cmd.b;
      clipped |= Clamp(v_target, lim.v_max);
      clipped |= Clamp(w_target, lim.w_max);
      dv = v_target - s.v;
      dw = w_target - s.w;
      clipped |= Clamp(dv, lim.a_max * dt);
      clipped |= Clamp(dw, lim.alpha_max * dt);
    } else {
      double a = cmd.a, alpha = cmd.b;
      clipped |= Clamp(a, lim.a_max);
      clipped |= Clamp(alpha, lim.alpha_max);
      dv = a * dt;
      dw = alpha * dt;
    }
    double v_next = s.v + dv, w_next = s.w + dw;
    clipped |= Clamp(v_next, lim.v_max);
    clipped |= Clamp(w_next, lim.w_max);
    // Velocity commands take effect at the start of the step (exact arc);
    // accelerations ramp the speeds linearly over it, integrated with the
    // step's mean speeds (the arc of the mean is exact to second order).
    if (cmd.mode == Command::Mode::kVelocity) {
      s.pose = IntegrateUnicycle(s.pose, v_next, w_next, dt);
    } else {
      s.pose = IntegrateUnicycle(s.pose, 0.5 * (s.v + v_next), 0.5 * (s.w + w_next), dt);
    }
    s.v = v_next;
    s.w = w_next;
    saturated_[i] = clipped ? 1 : 0;
  }
  ++steps_;
}

}  // namespace formation
