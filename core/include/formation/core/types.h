// The vocabulary every module passes around: poses, commands, odometry, and
// what crosses the boundary between a follower's on-board sensing and its
// formation controller. Plain data, no dependencies: the engine produces the
// measurements, the controllers consume them, and neither sees the other's
// internals.
#pragma once

#include <cstdint>
#include <string_view>

namespace formation {

// A planar pose: axle-centre position (m) and heading (rad, counter-clockwise
// from the world x axis).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

// A command to a differential-drive robot. In kVelocity mode (a, b) = (v, w)
// in m/s and rad/s; in kAcceleration mode (a, b) = (v', w') in m/s^2, rad/s^2.
struct Command {
  enum class Mode : std::uint8_t { kVelocity, kAcceleration };
  Mode mode = Mode::kVelocity;
  double a = 0.0;
  double b = 0.0;
};

// The follower's own odometry: its forward and turning speed, as its wheel
// encoders report them. Never the leader's.
struct Odometry {
  double v = 0.0;  // m/s
  double w = 0.0;  // rad/s
};

// Why a sensor sample is or is not usable.
enum class SampleStatus : std::uint8_t {
  kOk,          // fresh, valid sample
  kNone,        // nothing delivered yet (start-up, or latency not yet elapsed)
  kDropout,     // the sensor lost the sample (random dropout)
  kOutOfRange,  // target beyond the sensor's range limit
  kOutOfView,   // target outside the sensor's field of view
};
inline std::string_view ToString(SampleStatus status) {
  switch (status) {
    case SampleStatus::kOk: return "ok";
    case SampleStatus::kNone: return "none";
    case SampleStatus::kDropout: return "dropout";
    case SampleStatus::kOutOfRange: return "out_of_range";
    case SampleStatus::kOutOfView: return "out_of_view";
  }
  return "unknown";
}

// One target as seen from the follower's sensor point C: range and bearing of
// the target's axle centre, measured in the follower's body frame, and the
// target's heading relative to the follower's. Rates are the sensor's own
// estimates from its successive samples (filtered differences), never ground
// truth; they are valid once two samples have been seen (rates_valid).
struct TargetObservation {
  SampleStatus status = SampleStatus::kNone;
  double range = 0.0;             // |P_target - C_self|, m
  double bearing = 0.0;           // angle of P_target - C_self in the body frame, rad
  double rel_heading = 0.0;       // theta_target - theta_self, rad, wrapped to (-pi, pi]
  double range_rate = 0.0;        // m/s
  double bearing_rate = 0.0;      // rad/s
  double rel_heading_rate = 0.0;  // rad/s
  bool rates_valid = false;
  bool ok() const { return status == SampleStatus::kOk; }
};

// A full delivery from one sensor: its targets (the leader or leaders, or a
// graph link's neighbours, first; then any obstacles it watches), the time the sample was taken and whether
// it is new since the previous control tick.
struct RelativeMeasurement {
  static constexpr int kMaxTargets = 16;
  double stamp = 0.0;  // s, time the sample was taken (delivery time minus latency)
  bool fresh = false;  // a new sample was delivered since the last control tick
  int num_targets = 0;
  TargetObservation targets[kMaxTargets];
  bool all_ok() const {
    for (int i = 0; i < num_targets; ++i)
      if (!targets[i].ok()) return false;
    return num_targets > 0;
  }
};

}  // namespace formation
