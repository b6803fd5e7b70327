#include "formation/core/format.h"
#include "formation/engine/kinematic_engine.h"

#include <algorithm>
#include <cmath>
#include <numbers>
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
    const double half = std::sin(0.5 * turn);
    across = v / w * 2.0 * half * half;  // 1 - cos(turn), without cancellation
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
    if (b.disturbance.has_forces())
      throw std::invalid_argument("body '" + b.name +
                                  "': disturbance: forces and torques need a physics engine (engine: bullet); "
                                  "the kinematic engine takes speed terms (v, w, v_amplitude, w_amplitude) and acceleration terms (a, alpha, "
                                  "a_amplitude, alpha_amplitude)");
    BodyState s;
    s.pose = b.initial;
    s.pose.theta = WrapAngle(b.initial.theta);
    s.v = b.v0;
    s.w = b.w0;
    state_.push_back(s);
    limits_.push_back(b.limits);
    disturbance_.push_back(b.disturbance);
    disturbed_body_.push_back(b.disturbance.active() ? 1 : 0);
    command_.push_back(Command{Command::Mode::kVelocity, b.v0, b.w0});
  }
  saturated_.assign(state_.size(), 0);
  disturbed_.assign(state_.size(), Odometry{});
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
    // The speeds at the end of the step, and the mean speeds the step is
    // integrated with. Under an acceleration limit a speed change dv takes
    // |dv| / limit seconds of ramp and then holds, so the mean over the step
    // is v_next - dv * min(1, |dv| / (limit dt)) / 2; unlimited, the command
    // takes effect at the start of the step (the exact arc).
    double v_next, w_next, v_step, w_step;
    if (cmd.mode == Command::Mode::kVelocity) {
      double v_target = cmd.a, w_target = cmd.b;
      clipped |= Clamp(v_target, lim.v_max);
      clipped |= Clamp(w_target, lim.w_max);
      double dv = v_target - s.v, dw = w_target - s.w;
      const bool v_ramped = Clamp(dv, lim.a_max * dt), w_ramped = Clamp(dw, lim.alpha_max * dt);
      clipped |= v_ramped || w_ramped;
      v_next = v_ramped ? s.v + dv : v_target;
      w_next = w_ramped ? s.w + dw : w_target;
      v_step = v_next - 0.5 * dv * std::min(1.0, std::abs(dv) / (lim.a_max * dt));
      w_step = w_next - 0.5 * dw * std::min(1.0, std::abs(dw) / (lim.alpha_max * dt));
    } else {
      double a = cmd.a, alpha = cmd.b;
      clipped |= Clamp(a, lim.a_max);
      clipped |= Clamp(alpha, lim.alpha_max);
      v_next = s.v + a * dt;
      w_next = s.w + alpha * dt;
      clipped |= Clamp(v_next, lim.v_max);
      clipped |= Clamp(w_next, lim.w_max);
      v_step = 0.5 * (s.v + v_next);
      w_step = 0.5 * (s.w + w_next);
    }
    if (disturbed_body_[i]) {
      const Disturbance& dist = disturbance_[i];
      const double phase =
          std::sin(2.0 * std::numbers::pi * dist.frequency * (static_cast<double>(steps_) + 0.5) * dt);
      if (dist.has_acceleration_terms()) {  // on the body's speeds, after the command and its limits
        const double dv = (dist.a + dist.a_amplitude * phase) * dt;
        const double dw = (dist.alpha + dist.alpha_amplitude * phase) * dt;
        v_next += dv;
        w_next += dw;
        v_step += 0.5 * dv;
        w_step += 0.5 * dw;
      }
      if (dist.has_speed_terms()) {
        disturbed_[i] = {dist.v + dist.v_amplitude * phase, dist.w + dist.w_amplitude * phase};
        v_step += disturbed_[i].v;
        w_step += disturbed_[i].w;
      }
    }
    s.pose = IntegrateUnicycle(s.pose, v_step, w_step, dt);
    s.v = v_next;
    s.w = w_next;
    saturated_[i] = clipped ? 1 : 0;
  }
  ++steps_;
}

}  // namespace formation
