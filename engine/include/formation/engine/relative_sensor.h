// The follower-mounted relative sensor: range, bearing and relative heading of
// up to two targets, seen from the follower's point C, with the sensor's own
// rate estimates. Configurable rate, latency, noise, bias, range, field of
// view and dropouts; seeded and deterministic.
//
// Random draws: per target and sample, one uniform for the dropout and one
// normal per channel, each only when it is used (dropout > 0, that
// channel's sigma > 0), in that order, for every target whatever its status.
// So an ideal sensor draws nothing, and a given seed and configuration give
// the same samples every time; the stream a seed gives is that of the
// noisy channels only (a sensor whose range alone is noisy draws only range
// noise), and changing the field of view or range limit leaves the noise of
// every other sample alone.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <span>
#include <vector>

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

  // Called every engine step with ground truth; takes a sample when one is due
  // (written in place into the queue of samples in flight, no copy).
  void Sample(double t, const BodyState& self, std::span<const BodyState> targets);
  // The newest sample delivered by time t, handed out in place: the
  // reference stays valid until the next Sample or Deliver call (copy it to
  // keep it longer). fresh is true when it is new since the previous Deliver call.
  const RelativeMeasurement& Deliver(double t);

  const SensorConfig& config() const { return config_; }

 private:
  struct RateTrack {
    bool has_previous = false;
    double t = 0.0;
    double range = 0.0, bearing = 0.0, heading = 0.0;
    bool rates_valid = false;
    double range_rate = 0.0, bearing_rate = 0.0, heading_rate = 0.0;
  };

  void Grow();  // doubles the ring, keeping the newest delivered sample and those in flight

  SensorConfig config_;
  double mount_offset_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  long long samples_taken_ = 0;
  double first_sample_time_ = 0.0;
  RateTrack tracks_[RelativeMeasurement::kMaxTargets];
  // A ring of samples (its size a power of two): the newest delivered one,
  // once there is one, just before the in-flight ones, oldest first.
  std::vector<RelativeMeasurement> ring_;
  std::size_t head_ = 0;       // slot of the oldest sample in flight
  std::size_t in_flight_ = 0;  // sampled, not yet delivered
  bool delivered_any_ = false;  // the slot before head_ holds the newest delivered sample
  RelativeMeasurement none_;    // what Deliver hands out before the first delivery
};

}  // namespace formation
