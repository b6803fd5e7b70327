// Motion generators for leaders and moving obstacles: each turns time (and,
// for waypoints, the body's own pose) into a (v, w) command for one step.
// World files name them: constant, circle, sinusoid, piecewise, waypoints.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formation/engine/engine.h"

namespace formation {

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  // The velocity command to hold over the step [t, t + dt].
  virtual Command Next(double t, double dt, const BodyState& state) = 0;
};

// Straight line or constant turn: v, w fixed.
struct ConstantVelocitySpec {
  double v = 0.0;
  double w = 0.0;
};
// A circle of the given radius at speed v; radius > 0 turns left, < 0 right.
struct CircleSpec {
  double v = 0.0;
  double radius = 1.0;
};
// The path y = amplitude sin(2 pi x / wavelength) in a frame whose x axis is
// the path's mean direction, travelled at speed `speed` along x (as in the
// paper's figure 9). The path starts at the body's initial pose, tangent to
// its heading, so that heading is the axis heading plus atan(2 pi A / wavelength).
struct SinusoidSpec {
  double speed = 1.0;
  double amplitude = 1.0;
  double wavelength = 10.0;
};
// Piecewise-constant accelerations from initial speeds (v0, w0); after the
// last segment the speeds stay constant.
struct PiecewiseSegment {
  double duration = 0.0;
  double a = 0.0;      // m/s^2
  double alpha = 0.0;  // rad/s^2
};
struct PiecewiseSpec {
  double v0 = 0.0;
  double w0 = 0.0;
  std::vector<PiecewiseSegment> segments;
};
// Drive through points at `speed`, turning toward the next one with a
// proportional heading gain; a point counts as reached within `tolerance`.
// With loop, start again at the first point; otherwise stop at the last.
struct WaypointsSpec {
  std::vector<Pose2> points;  // theta unused
  double speed = 1.0;
  double heading_gain = 2.0;
  double tolerance = 0.1;
  bool loop = false;
};

// Each throws std::invalid_argument naming the field on a bad value.
std::unique_ptr<Trajectory> MakeTrajectory(const ConstantVelocitySpec& spec);
std::unique_ptr<Trajectory> MakeTrajectory(const CircleSpec& spec);
std::unique_ptr<Trajectory> MakeTrajectory(const SinusoidSpec& spec);
std::unique_ptr<Trajectory> MakeTrajectory(const PiecewiseSpec& spec);
std::unique_ptr<Trajectory> MakeTrajectory(const WaypointsSpec& spec);

}  // namespace formation
