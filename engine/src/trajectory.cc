#include "formation/engine/trajectory.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "formation/core/geometry.h"

namespace formation {
namespace {

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}
bool Finite(double x) { return std::isfinite(x); }

class ConstantVelocity final : public Trajectory {
 public:
  explicit ConstantVelocity(ConstantVelocitySpec s) : s_(s) {}
  Command Next(double, double, const BodyState&) override { return {Command::Mode::kVelocity, s_.v, s_.w}; }

 private:
  ConstantVelocitySpec s_;
};

class Sinusoid final : public Trajectory {
 public:
  explicit Sinusoid(SinusoidSpec s) : s_(s), k_(2.0 * std::numbers::pi / s.wavelength) {}
  // With x = speed t and y = A sin(k x): slope y' = A k cos(k x), heading
  // phi = atan(slope) relative to the axis, v = speed sqrt(1 + slope^2),
  // w = phi' = -A k^2 speed sin(k x) / (1 + slope^2). Evaluated at the step's
  // midpoint, which makes the open-loop path second-order accurate.
  Command Next(double t, double dt, const BodyState&) override {
    const double x = s_.speed * (t + 0.5 * dt);
    const double slope = s_.amplitude * k_ * std::cos(k_ * x);
    const double curvature_rate = -s_.amplitude * k_ * k_ * s_.speed * std::sin(k_ * x);
    return {Command::Mode::kVelocity, s_.speed * std::sqrt(1.0 + slope * slope),
            curvature_rate / (1.0 + slope * slope)};
  }

 private:
  SinusoidSpec s_;
  double k_;
};

class Piecewise final : public Trajectory {
 public:
  explicit Piecewise(PiecewiseSpec s) : s_(std::move(s)) {}
  // Speeds at the midpoint of the step, integrated exactly through the segments.
  Command Next(double t, double dt, const BodyState&) override {
    const double tm = t + 0.5 * dt;
    double v = s_.v0, w = s_.w0, start = 0.0;
    for (const PiecewiseSegment& seg : s_.segments) {
      const double span = std::min(std::max(tm - start, 0.0), seg.duration);
      v += seg.a * span;
      w += seg.alpha * span;
      start += seg.duration;
      if (tm <= start) break;
    }
    return {Command::Mode::kVelocity, v, w};
  }

 private:
  PiecewiseSpec s_;
};

class Waypoints final : public Trajectory {
 public:
  explicit Waypoints(WaypointsSpec s) : s_(std::move(s)) {}
  Command Next(double, double, const BodyState& state) override {
    // At most one pass over the points per call: with `loop` and every point
    // already within tolerance, there is nowhere to go.
    for (std::size_t checked = 0; index_ < s_.points.size() && checked <= s_.points.size(); ++checked) {
      const Pose2& target = s_.points[index_];
      const double dx = target.x - state.pose.x, dy = target.y - state.pose.y;
      if (std::hypot(dx, dy) > s_.tolerance) {
        const double heading_error = WrapAngle(std::atan2(dy, dx) - state.pose.theta);
        // Slow down while facing away, so the turn radius stays small.
        const double v = s_.speed * std::max(0.0, std::cos(heading_error));
        return {Command::Mode::kVelocity, v, s_.heading_gain * heading_error};
      }
      ++index_;
      if (index_ == s_.points.size() && s_.loop) index_ = 0;
    }
    return {Command::Mode::kVelocity, 0.0, 0.0};
  }

 private:
  WaypointsSpec s_;
  std::size_t index_ = 0;
};

}  // namespace

std::unique_ptr<Trajectory> MakeTrajectory(const ConstantVelocitySpec& spec) {
  Require(Finite(spec.v) && Finite(spec.w), "constant: v and w must be finite");
  return std::make_unique<ConstantVelocity>(spec);
}

std::unique_ptr<Trajectory> MakeTrajectory(const CircleSpec& spec) {
  Require(Finite(spec.v), "circle: v must be finite");
  Require(Finite(spec.radius) && spec.radius != 0.0, "circle: radius must be finite and non-zero");
  return std::make_unique<ConstantVelocity>(ConstantVelocitySpec{spec.v, spec.v / spec.radius});
}

std::unique_ptr<Trajectory> MakeTrajectory(const SinusoidSpec& spec) {
  Require(Finite(spec.speed), "sinusoid: speed must be finite");
  Require(Finite(spec.amplitude), "sinusoid: amplitude must be finite");
  Require(Finite(spec.wavelength) && spec.wavelength > 0.0, "sinusoid: wavelength must be > 0");
  return std::make_unique<Sinusoid>(spec);
}

std::unique_ptr<Trajectory> MakeTrajectory(const PiecewiseSpec& spec) {
  Require(Finite(spec.v0) && Finite(spec.w0), "piecewise: v0 and w0 must be finite");
  for (std::size_t i = 0; i < spec.segments.size(); ++i) {
    const PiecewiseSegment& s = spec.segments[i];
    Require(Finite(s.duration) && s.duration > 0.0,
            "piecewise: segment " + std::to_string(i) + " duration must be > 0");
    Require(Finite(s.a) && Finite(s.alpha), "piecewise: segment " + std::to_string(i) + " a and alpha must be finite");
  }
  return std::make_unique<Piecewise>(spec);
}

std::unique_ptr<Trajectory> MakeTrajectory(const WaypointsSpec& spec) {
  Require(!spec.points.empty(), "waypoints: at least one point is needed");
  Require(Finite(spec.speed) && spec.speed > 0.0, "waypoints: speed must be > 0");
  Require(Finite(spec.heading_gain) && spec.heading_gain > 0.0, "waypoints: heading_gain must be > 0");
  Require(Finite(spec.tolerance) && spec.tolerance > 0.0, "waypoints: tolerance must be > 0");
  return std::make_unique<Waypoints>(spec);
}

}  // namespace formation
