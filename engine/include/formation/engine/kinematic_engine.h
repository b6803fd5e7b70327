// The ideal kinematic engine: every body is a unicycle (paper eq. 1) driven
// by (v, w) or (v', w') commands, with optional velocity and acceleration
// limits, advanced by exact integration over each fixed step. A body's
// disturbance is added to the speeds it moves with (not to what its
// odometry, which reads the wheels, reports).
#pragma once

#include <vector>

#include "formation/core/geometry.h"
#include "formation/engine/engine.h"

namespace formation {

class KinematicEngine final : public Engine {
 public:
  // time_step in seconds, > 0. Throws std::invalid_argument on bad values.
  KinematicEngine(double time_step, const std::vector<BodySpec>& bodies);

  int num_bodies() const override { return static_cast<int>(state_.size()); }
  double time() const override { return static_cast<double>(steps_) * time_step_; }
  double time_step() const override { return time_step_; }
  void ApplyCommand(int body, const Command& command) override;
  void Step() override;
  BodyState State(int body) const override {
    BodyState s = state_[body];
    s.v += disturbed_[body].v;
    s.w += disturbed_[body].w;
    return s;
  }
  Odometry ReadOdometry(int body) const override { return {state_[body].v, state_[body].w}; }
  bool Saturated(int body) const override { return saturated_[body] != 0; }

 private:
  double time_step_;
  long long steps_ = 0;
  std::vector<BodyState> state_;
  std::vector<DriveLimits> limits_;
  std::vector<Disturbance> disturbance_;
  std::vector<char> disturbed_body_;  // the body's disturbance is active (Disturbance::active)
  std::vector<Odometry> disturbed_;  // the disturbance's share of each body's speeds over the last step
  std::vector<Command> command_;
  std::vector<char> saturated_;
};

// Advances a unicycle pose exactly over dt for constant (v, w): the arc of
// radius v / w, or a straight segment when w is (numerically) zero.
Pose2 IntegrateUnicycle(const Pose2& pose, double v, double w, double dt);

}  // namespace formation
