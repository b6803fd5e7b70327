// The physics-engine interface every backend implements (kinematic now,
// Bullet later): apply commands, step, read ground truth and odometry.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "formation/core/types.h"

namespace formation {

// Ground truth of one body: axle-centre pose and its forward/turning speed.
struct BodyState {
  Pose2 pose;
  double v = 0.0;  // m/s, along the body heading
  double w = 0.0;  // rad/s
};

// Per-robot actuation limits. Infinite means unlimited.
struct DriveLimits {
  double v_max = std::numeric_limits<double>::infinity();      // m/s, |v| <= v_max
  double w_max = std::numeric_limits<double>::infinity();      // rad/s
  double a_max = std::numeric_limits<double>::infinity();      // m/s^2, |v'| <= a_max
  double alpha_max = std::numeric_limits<double>::infinity();  // rad/s^2, |w'| <= alpha_max
};

// An external disturbance acting on a body, a constant part plus a
// sinusoidal part, c + amplitude sin(2 pi frequency t). The kinematic engine
// takes speed terms, (v, w) += ..., on the speeds the body moves with, and
// acceleration terms, (v', w') += ..., added to the body's accelerations
// after the command and its limits: under an acceleration command they add
// to it; under a speed command the servo takes the drift out again at the
// next step (as far as a_max and alpha_max let it). A
// physics engine (Bullet) takes forces: a horizontal force in the body frame
// (x forward, y to the left) at the base's centre of mass and a torque about
// the vertical. Each engine rejects the other's terms.
struct Disturbance {
  double v = 0.0;            // m/s, constant part on v
  double w = 0.0;            // rad/s, constant part on w
  double v_amplitude = 0.0;  // m/s
  double w_amplitude = 0.0;  // rad/s
  double a = 0.0;                // m/s^2, constant part on v'
  double alpha = 0.0;            // rad/s^2, constant part on w'
  double a_amplitude = 0.0;      // m/s^2
  double alpha_amplitude = 0.0;  // rad/s^2
  double force_x = 0.0;      // N, constant part along the body's heading
  double force_y = 0.0;      // N, constant part across it (to the left)
  double torque = 0.0;       // N m, constant part about the vertical (counter-clockwise)
  double force_x_amplitude = 0.0;  // N
  double force_y_amplitude = 0.0;  // N
  double torque_amplitude = 0.0;   // N m
  double frequency = 0.0;    // Hz of every sinusoidal part
  bool has_speed_terms() const { return v != 0.0 || w != 0.0 || v_amplitude != 0.0 || w_amplitude != 0.0; }
  bool has_acceleration_terms() const {
    return a != 0.0 || alpha != 0.0 || a_amplitude != 0.0 || alpha_amplitude != 0.0;
  }
  bool has_forces() const {
    return force_x != 0.0 || force_y != 0.0 || torque != 0.0 || force_x_amplitude != 0.0 ||
           force_y_amplitude != 0.0 || torque_amplitude != 0.0;
  }
  bool active() const { return has_speed_terms() || has_acceleration_terms() || has_forces(); }
};

// What an engine needs to create one body.
struct BodySpec {
  std::string name;
  Pose2 initial;
  double v0 = 0.0;  // initial forward speed, m/s
  double w0 = 0.0;  // initial turning speed, rad/s
  DriveLimits limits;
  Disturbance disturbance;
};

// A named scalar signal an engine measures beyond the common state.
struct EngineChannel {
  std::string name;         // log column, e.g. "r2.wheel0.slip_ratio"
  std::string unit;         // "1" (dimensionless), "m/s", "N", "N m", ...
  std::string description;  // one line
};

class Engine {
 public:
  virtual ~Engine() = default;
  virtual int num_bodies() const = 0;
  virtual double time() const = 0;
  virtual double time_step() const = 0;
  // Sets the command the body follows from now on (held until replaced).
  virtual void ApplyCommand(int body, const Command& command) = 0;
  // Advances every body by one fixed time step.
  virtual void Step() = 0;
  // Ground truth, for sensing, logging and metrics; never handed to a controller.
  virtual BodyState State(int body) const = 0;
  // What the body's own wheel odometry reports.
  virtual Odometry ReadOdometry(int body) const = 0;
  // True while the body's last command was clipped by a velocity or acceleration limit.
  virtual bool Saturated(int body) const = 0;
  // Named scalar signals the engine measures beyond the common state (such
  // as each wheel's slip on a physics engine), logged as columns and
  // summarised in the run's summary. ReadChannels fills one value per channel.
  virtual std::vector<EngineChannel> Channels() const { return {}; }
  virtual void ReadChannels(std::vector<double>& values) const { values.clear(); }
  std::vector<std::string> ChannelNames() const {
    std::vector<std::string> names;
    for (const EngineChannel& c : Channels()) names.push_back(c.name);
    return names;
  }
  // The angle between the body's up axis and the vertical, rad: 0 on a
  // planar engine; on a physics engine, how far the robot leans (roll and
  // pitch together), pi when it lies upside down.
  virtual double Tilt(int /*body*/) const { return 0.0; }
};

}  // namespace formation
