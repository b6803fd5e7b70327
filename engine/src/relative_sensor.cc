#include "formation/core/format.h"
#include "formation/engine/relative_sensor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "formation/core/geometry.h"

namespace formation {
namespace {

// Tolerance on sample and delivery times, so that a latency or sampling period
// that is a multiple of the time step is not missed by rounding.
constexpr double kTimeEpsilon = 1e-9;

void Require(bool ok, const char* field, double value, const char* expected) {
  if (!ok)
    throw std::invalid_argument(std::string(field) + " = " + FormatNumber(value) +
                                ": expected " + expected);
}

}  // namespace

void ValidateSensorConfig(const SensorConfig& c) {
  Require(std::isfinite(c.rate_hz) && c.rate_hz >= 0.0, "rate", c.rate_hz, "a finite value >= 0");
  Require(std::isfinite(c.latency) && c.latency >= 0.0, "latency", c.latency, "a finite value >= 0");
  Require(std::isfinite(c.noise_sigma.range) && c.noise_sigma.range >= 0.0, "noise.range",
          c.noise_sigma.range, "a finite value >= 0");
  Require(std::isfinite(c.noise_sigma.bearing) && c.noise_sigma.bearing >= 0.0, "noise.bearing",
          c.noise_sigma.bearing, "a finite value >= 0");
  Require(std::isfinite(c.noise_sigma.heading) && c.noise_sigma.heading >= 0.0, "noise.heading",
          c.noise_sigma.heading, "a finite value >= 0");
  Require(std::isfinite(c.bias.range), "bias.range", c.bias.range, "a finite value");
  Require(std::isfinite(c.bias.bearing), "bias.bearing", c.bias.bearing, "a finite value");
  Require(std::isfinite(c.bias.heading), "bias.heading", c.bias.heading, "a finite value");
  Require(c.range_max > 0.0, "range_max", c.range_max, "a value > 0");
  Require(c.fov > 0.0 && c.fov <= 2.0 * std::numbers::pi + 1e-12, "fov", c.fov, "a value in (0, 2 pi]");
  Require(c.dropout_probability >= 0.0 && c.dropout_probability <= 1.0, "dropout",
          c.dropout_probability, "a probability in [0, 1]");
  Require(std::isfinite(c.rate_filter_tau) && c.rate_filter_tau >= 0.0, "rate_filter_tau",
          c.rate_filter_tau, "a finite value >= 0");
}

RelativeSensor::RelativeSensor(const SensorConfig& config, double mount_offset, std::uint64_t seed)
    : config_(config), mount_offset_(mount_offset), rng_(seed), ring_(2) {
  ValidateSensorConfig(config_);
}

void RelativeSensor::Grow() {
  const std::size_t mask = ring_.size() - 1;
  const std::size_t kept = in_flight_ + (delivered_any_ ? 1 : 0);
  const std::size_t first = head_ - (delivered_any_ ? 1 : 0);  // wraps with the mask
  std::vector<RelativeMeasurement> bigger(2 * ring_.size());
  for (std::size_t i = 0; i < kept; ++i) bigger[i] = ring_[(first + i) & mask];
  ring_.swap(bigger);
  head_ = delivered_any_ ? 1 : 0;
}

void RelativeSensor::Sample(double t, const BodyState& self, std::span<const BodyState> targets) {
  if (config_.rate_hz > 0.0) {
    // Sample k is due at first_sample_time + k / rate (from the first call on).
    if (samples_taken_ == 0) first_sample_time_ = t;
    const double next_sample_time = first_sample_time_ + static_cast<double>(samples_taken_) / config_.rate_hz;
    if (t + kTimeEpsilon < next_sample_time) return;
  }
  ++samples_taken_;

  // Written in place into the slot after the last one in flight.
  if (in_flight_ + (delivered_any_ ? 1 : 0) == ring_.size()) Grow();
  RelativeMeasurement& m = ring_[(head_ + in_flight_) & (ring_.size() - 1)];
  ++in_flight_;
  const int previous_targets = m.num_targets;
  m.stamp = t;
  m.fresh = false;
  m.num_targets = static_cast<int>(std::min<std::size_t>(targets.size(), RelativeMeasurement::kMaxTargets));
  for (int i = m.num_targets; i < previous_targets; ++i) m.targets[i] = TargetObservation{};
  const bool draw_dropout = config_.dropout_probability > 0.0;
  const bool draw_range = config_.noise_sigma.range > 0.0;
  const bool draw_bearing = config_.noise_sigma.bearing > 0.0;
  const bool draw_heading = config_.noise_sigma.heading > 0.0;
  const Pose2 c = ReferencePoint(self.pose, mount_offset_);
  for (int i = 0; i < m.num_targets; ++i) {
    const Pose2& p = targets[i].pose;
    const double dx = p.x - c.x, dy = p.y - c.y;
    const double true_range = std::hypot(dx, dy);
    const double true_bearing = WrapAngle(std::atan2(dy, dx) - self.pose.theta);
    const double true_heading = WrapAngle(p.theta - self.pose.theta);
    // Always draw the same numbers per target, so that changing one setting
    // (say, the field of view) leaves the noise of every other sample alone;
    // but only those that are used: a channel without noise draws nothing.
    const double u = draw_dropout ? uniform_(rng_) : 1.0;
    const double n_range = draw_range ? normal_(rng_) : 0.0;
    const double n_bearing = draw_bearing ? normal_(rng_) : 0.0;
    const double n_heading = draw_heading ? normal_(rng_) : 0.0;

    TargetObservation& obs = m.targets[i];
    obs = TargetObservation{};
    if (true_range > config_.range_max) {
      obs.status = SampleStatus::kOutOfRange;
    } else if (std::abs(true_bearing) > 0.5 * config_.fov) {
      obs.status = SampleStatus::kOutOfView;
    } else if (u < config_.dropout_probability) {
      obs.status = SampleStatus::kDropout;
    } else {
      obs.status = SampleStatus::kOk;
    }
    if (!obs.ok()) continue;
    obs.range = true_range + config_.bias.range + config_.noise_sigma.range * n_range;
    obs.bearing = WrapAngle(true_bearing + config_.bias.bearing + config_.noise_sigma.bearing * n_bearing);
    obs.rel_heading = WrapAngle(true_heading + config_.bias.heading + config_.noise_sigma.heading * n_heading);

    RateTrack& track = tracks_[i];
    if (track.has_previous && t > track.t) {
      const double dt = t - track.t;
      const double raw_range = (obs.range - track.range) / dt;
      const double raw_bearing = WrapAngle(obs.bearing - track.bearing) / dt;
      const double raw_heading = WrapAngle(obs.rel_heading - track.heading) / dt;
      if (!track.rates_valid || config_.rate_filter_tau == 0.0) {
        track.range_rate = raw_range;
        track.bearing_rate = raw_bearing;
        track.heading_rate = raw_heading;
      } else {
        const double alpha = dt / (config_.rate_filter_tau + dt);
        track.range_rate += alpha * (raw_range - track.range_rate);
        track.bearing_rate += alpha * (raw_bearing - track.bearing_rate);
        track.heading_rate += alpha * (raw_heading - track.heading_rate);
      }
      track.rates_valid = true;
    }
    track.has_previous = true;
    track.t = t;
    track.range = obs.range;
    track.bearing = obs.bearing;
    track.heading = obs.rel_heading;
    obs.rates_valid = track.rates_valid;
    obs.range_rate = track.range_rate;
    obs.bearing_rate = track.bearing_rate;
    obs.rel_heading_rate = track.heading_rate;
  }
}

const RelativeMeasurement& RelativeSensor::Deliver(double t) {
  const std::size_t mask = ring_.size() - 1;
  bool delivered = false;
  while (in_flight_ > 0 && ring_[head_].stamp + config_.latency <= t + kTimeEpsilon) {
    head_ = (head_ + 1) & mask;
    --in_flight_;
    delivered = true;
  }
  delivered_any_ = delivered_any_ || delivered;
  RelativeMeasurement& out = delivered_any_ ? ring_[(head_ - 1) & mask] : none_;
  out.fresh = delivered;
  return out;
}

}  // namespace formation
