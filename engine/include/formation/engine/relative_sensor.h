// The follower-mounted relative sensor: range, bearing and relative heading of
// up to two targets, seen from the follower's point C, with the sensor's own
// rate estimates. Configurable rate, latency, noise, bias, range, field of
// view and dropouts; seeded and deterministic.
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <numbers>
#include <random>
#include <span>

#include "formation/core/types.h"
#include "formation/engine/engine.h"

namespace formation {

struct SensorChannels {
  double range = 0.0;    // m
  double bearing = 0.0;  // rad
  double heading = 0.0;  // rad
};

struct SensorConfig {
  double rate_hz = 0.0;        // samples per second; 0 samples at every engine step
  double latency = 0.0;        // s from sampling to delivery, >= 0
  SensorChannels noise_sigma;  // standard deviation of Gaussian noise per channel, >= 0
  SensorChannels bias;         // constant offset per channel
  double range_max = std::numeric_limits<double>::infinity();  // m, > 0
  double fov = 2.0 * std::numbers::pi;  // full opening angle centred on the heading, rad, (0, 2 pi]
  double dropout_probability = 0.0;     // per target and sample, [0, 1] (1: nothing is ever seen)
  double rate_filter_tau = 0.0;         // s, first-order low-pass on rate estimates; 0: raw differences
};

// Throws std::invalid_argument naming the field and its value when a
// configuration value is out of range.
void ValidateSensorConfig(const SensorConfig& config);

class RelativeSensor {
 public:
  // mount_offset is the follower's d: the sensor sits at C = P + d (cos th, sin th).
  RelativeSensor(const SensorConfig& config, double mount_offset, std::uint64_t seed);

  // Called every engine step with ground truth; takes a sample when one is due.
  void Sample(double t, const BodyState& self, std::span<const BodyState> targets);
  // The newest sample delivered by time t. fresh is true when it is new since
  // the previous Deliver call.
  RelativeMeasurement Deliver(double t);

  const SensorConfig& config() const { return config_; }

 private:
  struct RateTrack {
    bool has_previous = false;
    double t = 0.0;
    double range = 0.0, bearing = 0.0, heading = 0.0;
    bool rates_valid = false;
    double range_rate = 0.0, bearing_rate = 0.0, heading_rate = 0.0;
  };

  SensorConfig config_;
  double mount_offset_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  long long samples_taken_ = 0;
  double first_sample_time_ = 0.0;
  RateTrack tracks_[RelativeMeasurement::kMaxTargets];
  std::deque<RelativeMeasurement> in_flight_;  // sampled, not yet delivered
  RelativeMeasurement latest_;                 // newest delivered
  bool latest_is_new_ = false;
};

}  // namespace formation
