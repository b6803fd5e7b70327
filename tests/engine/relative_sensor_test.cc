#include "formation/engine/relative_sensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "formation/core/geometry.h"

namespace formation {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

BodyState At(double x, double y, double theta) { return {{x, y, theta}, 0.0, 0.0}; }

// Samples once at t and delivers at the same t.
RelativeMeasurement SampleAndDeliver(RelativeSensor& sensor, double t, const BodyState& self,
                                     const std::vector<BodyState>& targets) {
  sensor.Sample(t, self, targets);
  return sensor.Deliver(t);
}

// A follower at P = (1, 2) facing +y with d = 0.5, so C = (1, 2.5). The target
// sits 4 m ahead of C and 3 m to its left: range 5, bearing atan2(3, 4).
const BodyState kFollower = At(1.0, 2.0, 0.5 * kPi);
constexpr double kMount = 0.5;
const BodyState kAheadLeft = At(-2.0, 6.5, -2.5);
const double kAheadLeftBearing = std::atan2(3.0, 4.0);
const double kAheadLeftHeading = WrapAngle(-2.5 - 0.5 * kPi);

TEST(RelativeSensorTest, MeasuresFromPointCInTheBodyFrame) {
  RelativeSensor sensor(SensorConfig{}, kMount, 1);
  // Second target: 2 m straight behind C, facing the same way as the follower.
  const BodyState behind = At(1.0, 0.5, 0.5 * kPi);
  const RelativeMeasurement m = SampleAndDeliver(sensor, 0.0, kFollower, {kAheadLeft, behind});
  ASSERT_EQ(m.num_targets, 2);
  ASSERT_TRUE(m.all_ok());
  EXPECT_TRUE(m.fresh);
  EXPECT_EQ(m.stamp, 0.0);
  EXPECT_NEAR(m.targets[0].range, 5.0, 1e-12);
  EXPECT_NEAR(m.targets[0].bearing, kAheadLeftBearing, 1e-12);
  EXPECT_NEAR(m.targets[0].rel_heading, kAheadLeftHeading, 1e-12);
  EXPECT_NEAR(m.targets[1].range, 2.0, 1e-12);
  EXPECT_NEAR(std::abs(m.targets[1].bearing), kPi, 1e-12);
  EXPECT_NEAR(m.targets[1].rel_heading, 0.0, 1e-12);
  EXPECT_FALSE(m.targets[0].rates_valid);
}

TEST(RelativeSensorTest, MountOffsetMovesTheMeasuringPoint) {
  // From P itself (d = 0) the same target is 4.5 m ahead and 3 m left.
  RelativeSensor sensor(SensorConfig{}, 0.0, 1);
  const RelativeMeasurement m = SampleAndDeliver(sensor, 0.0, kFollower, {kAheadLeft});
  EXPECT_NEAR(m.targets[0].range, std::hypot(4.5, 3.0), 1e-12);
  EXPECT_NEAR(m.targets[0].bearing, std::atan2(3.0, 4.5), 1e-12);
}

TEST(RelativeSensorTest, ReportsAtMostItsMaximumOfTargets) {
  RelativeSensor sensor(SensorConfig{}, kMount, 1);
  const std::vector<BodyState> many(RelativeMeasurement::kMaxTargets + 1, kAheadLeft);
  const RelativeMeasurement m = SampleAndDeliver(sensor, 0.0, kFollower, many);
  EXPECT_EQ(m.num_targets, RelativeMeasurement::kMaxTargets);
}

TEST(RelativeSensorTest, ASensorStartedLateKeepsItsRate) {
  // First sampled at t = 5 s: a 10 Hz sensor takes 10 samples per second from
  // then on, not a burst catching up on the schedule since t = 0.
  SensorConfig config;
  config.rate_hz = 10.0;
  RelativeSensor sensor(config, kMount, 1);
  int samples = 0;
  for (int k = 0; k < 100; ++k) {
    const double t = 5.0 + 0.01 * k;  // [5, 6) at 100 Hz
    if (SampleAndDeliver(sensor, t, kFollower, {kAheadLeft}).fresh) ++samples;
  }
  EXPECT_EQ(samples, 10);
}

TEST(RelativeSensorTest, NothingIsDeliveredBeforeTheFirstSample) {
  RelativeSensor sensor(SensorConfig{}, kMount, 1);
  const RelativeMeasurement m = sensor.Deliver(0.0);
  EXPECT_FALSE(m.fresh);
  EXPECT_EQ(m.num_targets, 0);
  EXPECT_FALSE(m.all_ok());
  EXPECT_EQ(m.targets[0].status, SampleStatus::kNone);
}

struct Statistics {
  double mean = 0.0, std_dev = 0.0;
};

Statistics Describe(const std::vector<double>& values) {
  double sum = 0.0;
  for (double x : values) sum += x;
  Statistics s;
  s.mean = sum / values.size();
  double squares = 0.0;
  for (double x : values) squares += (x - s.mean) * (x - s.mean);
  s.std_dev = std::sqrt(squares / (values.size() - 1));
  return s;
}

double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const Statistics sa = Describe(a), sb = Describe(b);
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += (a[i] - sa.mean) * (b[i] - sb.mean);
  return sum / (a.size() - 1) / (sa.std_dev * sb.std_dev);
}

TEST(RelativeSensorTest, NoiseHasTheConfiguredBiasAndSigma) {
  SensorConfig config;
  config.noise_sigma = {0.05, 0.02, 0.03};
  config.bias = {0.1, -0.01, 0.02};
  RelativeSensor sensor(config, kMount, 42);
  constexpr int kSamples = 20000;
  std::vector<double> range_error, bearing_error, heading_error;
  for (int k = 0; k < kSamples; ++k) {
    const RelativeMeasurement m = SampleAndDeliver(sensor, 0.01 * k, kFollower, {kAheadLeft});
    ASSERT_TRUE(m.all_ok());
    range_error.push_back(m.targets[0].range - 5.0);
    bearing_error.push_back(WrapAngle(m.targets[0].bearing - kAheadLeftBearing));
    heading_error.push_back(WrapAngle(m.targets[0].rel_heading - kAheadLeftHeading));
  }
  // Five standard errors: sigma / sqrt(n) for the mean, sigma / sqrt(2 (n - 1)) for the std.
  const auto check = [&](const std::vector<double>& errors, double bias, double sigma, const char* channel) {
    SCOPED_TRACE(channel);
    const Statistics s = Describe(errors);
    EXPECT_NEAR(s.mean, bias, 5.0 * sigma / std::sqrt(kSamples));
    EXPECT_NEAR(s.std_dev, sigma, 5.0 * sigma / std::sqrt(2.0 * (kSamples - 1)));
  };
  check(range_error, 0.1, 0.05, "range");
  check(bearing_error, -0.01, 0.02, "bearing");
  check(heading_error, 0.02, 0.03, "heading");
  // The channels are independent.
  const double correlation_bound = 5.0 / std::sqrt(kSamples);
  EXPECT_LT(std::abs(Correlation(range_error, bearing_error)), correlation_bound);
  EXPECT_LT(std::abs(Correlation(range_error, heading_error)), correlation_bound);
  EXPECT_LT(std::abs(Correlation(bearing_error, heading_error)), correlation_bound);
}

// A target on the follower's heading line, receding from C at `speed`.
std::vector<BodyState> Receding(double t, double speed) {
  return {At(1.0, 2.5 + 1.0 + speed * t, 0.5 * kPi)};
}

TEST(RelativeSensorTest, LatencyDelaysDeliveryByExactlyTheLatency) {
  SensorConfig config;
  config.latency = 0.05;
  RelativeSensor sensor(config, kMount, 1);
  const double dt = 0.01;
  for (int k = 0; k <= 100; ++k) {
    const double t = k * dt;
    SCOPED_TRACE("t=" + std::to_string(t));
    sensor.Sample(t, kFollower, Receding(t, 0.5));
    const RelativeMeasurement m = sensor.Deliver(t);
    if (k < 5) {
      ASSERT_FALSE(m.fresh);
      ASSERT_EQ(m.num_targets, 0);
      continue;
    }
    ASSERT_TRUE(m.fresh);
    ASSERT_NEAR(m.stamp, t - 0.05, 1e-12);
    // The value is the one sampled at the stamp, not the current one.
    ASSERT_NEAR(m.targets[0].range, 1.0 + 0.5 * m.stamp, 1e-12);
  }
}

TEST(RelativeSensorTest, SampleIsNotDeliveredEarly) {
  SensorConfig config;
  config.latency = 0.1;
  RelativeSensor sensor(config, kMount, 1);
  sensor.Sample(0.0, kFollower, std::vector<BodyState>{kAheadLeft});
  EXPECT_FALSE(sensor.Deliver(0.0).fresh);
  EXPECT_FALSE(sensor.Deliver(0.099).fresh);
  const RelativeMeasurement on_time = sensor.Deliver(0.1);
  EXPECT_TRUE(on_time.fresh);
  EXPECT_EQ(on_time.stamp, 0.0);
  // Asked again with nothing new, it repeats the sample, no longer fresh.
  const RelativeMeasurement again = sensor.Deliver(0.15);
  EXPECT_FALSE(again.fresh);
  EXPECT_EQ(again.stamp, 0.0);
  EXPECT_TRUE(again.all_ok());
}

TEST(RelativeSensorTest, DeliversTheNewestDueSample) {
  SensorConfig config;
  config.latency = 0.02;
  RelativeSensor sensor(config, kMount, 1);
  for (int k = 0; k < 5; ++k) sensor.Sample(0.01 * k, kFollower, Receding(0.01 * k, 0.5));
  const RelativeMeasurement m = sensor.Deliver(0.04);
  EXPECT_TRUE(m.fresh);
  EXPECT_NEAR(m.stamp, 0.02, 1e-12);
}

TEST(RelativeSensorTest, RateLimitsSamplesToOnePerPeriod) {
  SensorConfig config;
  config.rate_hz = 10.0;
  RelativeSensor sensor(config, kMount, 1);
  std::vector<double> stamps;
  for (int k = 0; k <= 100; ++k) {
    const double t = k * 0.01;
    const RelativeMeasurement m = SampleAndDeliver(sensor, t, kFollower, Receding(t, 0.5));
    if (m.fresh) stamps.push_back(m.stamp);
    // Between samples the last one is held.
    ASSERT_NEAR(m.stamp, 0.1 * std::floor(t / 0.1 + 1e-9), 1e-12) << "t=" << t;
  }
  ASSERT_EQ(stamps.size(), 11u);
  for (std::size_t i = 0; i < stamps.size(); ++i) EXPECT_NEAR(stamps[i], 0.1 * i, 1e-12);
}

TEST(RelativeSensorTest, RateNotDividingTheStepKeepsTheMeanRate) {
  // 30 Hz on a 100 Hz engine: sample k is taken at the first step at or after k / 30.
  SensorConfig config;
  config.rate_hz = 30.0;
  RelativeSensor sensor(config, kMount, 1);
  int samples = 0;
  for (int k = 0; k <= 300; ++k) {
    const double t = k * 0.01;
    const RelativeMeasurement m = SampleAndDeliver(sensor, t, kFollower, {kAheadLeft});
    if (!m.fresh) continue;
    const double due = samples / 30.0;
    EXPECT_GE(t + 1e-9, due) << "sample " << samples;
    EXPECT_LT(t, due + 0.01 - 1e-9) << "sample " << samples;
    ++samples;
  }
  EXPECT_EQ(samples, 91);
}

TEST(RelativeSensorTest, DropoutFractionMatchesItsProbability) {
  SensorConfig config;
  config.dropout_probability = 0.3;
  RelativeSensor sensor(config, kMount, 7);
  constexpr int kSamples = 20000;
  int dropped = 0, both_dropped = 0;
  for (int k = 0; k < kSamples; ++k) {
    const RelativeMeasurement m = SampleAndDeliver(sensor, 0.01 * k, kFollower, {kAheadLeft, kAheadLeft});
    ASSERT_TRUE(m.fresh);
    for (int i = 0; i < 2; ++i) {
      const SampleStatus status = m.targets[i].status;
      ASSERT_TRUE(status == SampleStatus::kOk || status == SampleStatus::kDropout) << ToString(status);
    }
    if (m.targets[0].status == SampleStatus::kDropout) ++dropped;
    if (m.targets[0].status == SampleStatus::kDropout && m.targets[1].status == SampleStatus::kDropout)
      ++both_dropped;
  }
  const double p = 0.3;
  EXPECT_NEAR(dropped / double(kSamples), p, 5.0 * std::sqrt(p * (1 - p) / kSamples));
  // Targets drop out independently.
  EXPECT_NEAR(both_dropped / double(kSamples), p * p, 5.0 * std::sqrt(p * p * (1 - p * p) / kSamples));
}

// Dropout 1: a sensor that loses every sample (a legal value, for a
// robustness sweep's extreme): every delivery is fresh and unusable.
TEST(RelativeSensorTest, DropoutOneLosesEverySample) {
  SensorConfig config;
  config.dropout_probability = 1.0;
  RelativeSensor sensor(config, kMount, 7);
  for (int k = 0; k < 1000; ++k) {
    const RelativeMeasurement m = SampleAndDeliver(sensor, 0.01 * k, kFollower, {kAheadLeft});
    ASSERT_TRUE(m.fresh);
    ASSERT_EQ(m.targets[0].status, SampleStatus::kDropout) << k;
    ASSERT_FALSE(m.targets[0].rates_valid);
  }
}

TEST(RelativeSensorTest, FieldOfViewIsCentredOnTheHeading) {
  SensorConfig config;
  config.fov = 0.5 * kPi;  // +-45 degrees
  RelativeSensor sensor(config, 0.0, 1);
  const BodyState self = At(0.0, 0.0, 0.0);
  const auto status_at_bearing = [&](double bearing_deg) {
    const double b = bearing_deg * kPi / 180.0;
    return SampleAndDeliver(sensor, 0.0, self, {At(2.0 * std::cos(b), 2.0 * std::sin(b), 0.0)}).targets[0].status;
  };
  EXPECT_EQ(status_at_bearing(0.0), SampleStatus::kOk);
  EXPECT_EQ(status_at_bearing(44.0), SampleStatus::kOk);
  EXPECT_EQ(status_at_bearing(-44.0), SampleStatus::kOk);
  EXPECT_EQ(status_at_bearing(46.0), SampleStatus::kOutOfView);
  EXPECT_EQ(status_at_bearing(-46.0), SampleStatus::kOutOfView);
  EXPECT_EQ(status_at_bearing(180.0), SampleStatus::kOutOfView);
}

TEST(RelativeSensorTest, RangeLimitReportsOutOfRange) {
  SensorConfig config;
  config.range_max = 5.0;
  RelativeSensor sensor(config, 0.0, 1);
  const BodyState self = At(0.0, 0.0, 0.0);
  const RelativeMeasurement m = SampleAndDeliver(sensor, 0.0, self, {At(4.9, 0.0, 0.0), At(-5.1, 0.0, 0.0)});
  EXPECT_EQ(m.targets[0].status, SampleStatus::kOk);
  EXPECT_EQ(m.targets[1].status, SampleStatus::kOutOfRange);
  EXPECT_FALSE(m.all_ok());
}

TEST(RelativeSensorTest, RangeRateOfARecedingTarget) {
  RelativeSensor sensor(SensorConfig{}, kMount, 1);
  const RelativeMeasurement first = SampleAndDeliver(sensor, 0.0, kFollower, Receding(0.0, 0.5));
  EXPECT_FALSE(first.targets[0].rates_valid);
  const RelativeMeasurement second = SampleAndDeliver(sensor, 0.01, kFollower, Receding(0.01, 0.5));
  ASSERT_TRUE(second.targets[0].rates_valid);
  EXPECT_NEAR(second.targets[0].range_rate, 0.5, 1e-9);
  EXPECT_NEAR(second.targets[0].bearing_rate, 0.0, 1e-9);
  EXPECT_NEAR(second.targets[0].rel_heading_rate, 0.0, 1e-9);
}

TEST(RelativeSensorTest, RatesUseTheSamplePeriodNotTheStep) {
  SensorConfig config;
  config.rate_hz = 10.0;
  RelativeSensor sensor(config, kMount, 1);
  RelativeMeasurement m;
  for (int k = 0; k <= 20; ++k) {
    const double t = k * 0.01;
    m = SampleAndDeliver(sensor, t, kFollower, Receding(t, 0.5));
  }
  ASSERT_TRUE(m.targets[0].rates_valid);
  EXPECT_NEAR(m.targets[0].range_rate, 0.5, 1e-9);
}

TEST(RelativeSensorTest, TurningFollowerSeesBearingAndHeadingRates) {
  // The follower spins in place at w with d = 0; a distant static target's
  // bearing and relative heading both change at -w.
  RelativeSensor sensor(SensorConfig{}, 0.0, 1);
  const double w = 0.4, dt = 0.01;
  RelativeMeasurement m;
  for (int k = 0; k < 3; ++k) m = SampleAndDeliver(sensor, k * dt, At(0.0, 0.0, w * k * dt), {At(3.0, 1.0, 0.2)});
  ASSERT_TRUE(m.targets[0].rates_valid);
  EXPECT_NEAR(m.targets[0].bearing_rate, -w, 1e-9);
  EXPECT_NEAR(m.targets[0].rel_heading_rate, -w, 1e-9);
  EXPECT_NEAR(m.targets[0].range_rate, 0.0, 1e-9);
}

TEST(RelativeSensorTest, RatesDifferenceTheNoisySamplesNotGroundTruth) {
  SensorConfig config;
  config.noise_sigma = {0.05, 0.0, 0.0};
  RelativeSensor sensor(config, kMount, 3);
  const double dt = 0.01;
  RelativeMeasurement previous = SampleAndDeliver(sensor, 0.0, kFollower, Receding(0.0, 0.5));
  std::vector<double> range_rates;
  for (int k = 1; k < 2000; ++k) {
    const RelativeMeasurement m = SampleAndDeliver(sensor, k * dt, kFollower, Receding(k * dt, 0.5));
    ASSERT_NEAR(m.targets[0].range_rate, (m.targets[0].range - previous.targets[0].range) / dt, 1e-9);
    range_rates.push_back(m.targets[0].range_rate);
    previous = m;
  }
  // The difference of two noisy ranges has std sigma sqrt(2) / dt ~ 7 m/s around the true 0.5.
  const Statistics s = Describe(range_rates);
  EXPECT_NEAR(s.mean, 0.5, 0.02);
  EXPECT_NEAR(s.std_dev, 0.05 * std::sqrt(2.0) / dt, 0.1 * 0.05 * std::sqrt(2.0) / dt);
}

TEST(RelativeSensorTest, RateFilterIsFirstOrderLowPass) {
  SensorConfig config;
  config.rate_filter_tau = 0.03;
  RelativeSensor sensor(config, kMount, 1);
  const double dt = 0.01;
  // 0.5 m/s for samples 0..3, then 1.5 m/s.
  const auto range_at = [&](int k) { return k <= 3 ? 1.0 + 0.5 * k * dt : 1.0 + 0.5 * 3 * dt + 1.5 * (k - 3) * dt; };
  const auto sample = [&](int k) {
    return SampleAndDeliver(sensor, k * dt, kFollower, {At(1.0, 2.5 + range_at(k), 0.5 * kPi)});
  };
  // At constant speed the filtered rate is the speed from the first valid sample on.
  RelativeMeasurement m;
  for (int k = 0; k <= 3; ++k) m = sample(k);
  EXPECT_NEAR(m.targets[0].range_rate, 0.5, 1e-9);
  // After the step each sample moves the estimate a fraction dt / (tau + dt) closer.
  double expected = 0.5;
  const double alpha = dt / (0.03 + dt);
  for (int k = 4; k < 8; ++k) {
    m = sample(k);
    expected += alpha * (1.5 - expected);
    EXPECT_NEAR(m.targets[0].range_rate, expected, 1e-9) << "k=" << k;
  }
}

// Runs a noisy, dropping sensor over 500 steps and returns everything it reports.
std::vector<TargetObservation> RunNoisySensor(const SensorConfig& config, std::uint64_t seed) {
  RelativeSensor sensor(config, kMount, seed);
  std::vector<TargetObservation> observations;
  for (int k = 0; k < 500; ++k) {
    const double t = 0.01 * k;
    const RelativeMeasurement m = SampleAndDeliver(sensor, t, kFollower, Receding(t, 0.5));
    observations.push_back(m.targets[0]);
  }
  return observations;
}

SensorConfig NoisyConfig() {
  SensorConfig config;
  config.noise_sigma = {0.05, 0.02, 0.03};
  config.dropout_probability = 0.2;
  return config;
}

bool SameObservation(const TargetObservation& a, const TargetObservation& b) {
  return a.status == b.status && a.range == b.range && a.bearing == b.bearing &&
         a.rel_heading == b.rel_heading && a.range_rate == b.range_rate;
}

TEST(RelativeSensorTest, SameSeedGivesIdenticalSequence) {
  const std::vector<TargetObservation> a = RunNoisySensor(NoisyConfig(), 123);
  const std::vector<TargetObservation> b = RunNoisySensor(NoisyConfig(), 123);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_TRUE(SameObservation(a[i], b[i])) << "sample " << i;
}

TEST(RelativeSensorTest, DifferentSeedGivesDifferentNoise) {
  const std::vector<TargetObservation> a = RunNoisySensor(NoisyConfig(), 123);
  const std::vector<TargetObservation> b = RunNoisySensor(NoisyConfig(), 124);
  int different_ranges = 0, both_ok = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a[i].ok() || !b[i].ok()) continue;
    ++both_ok;
    if (a[i].range != b[i].range) ++different_ranges;
  }
  ASSERT_GT(both_ok, 200);
  EXPECT_EQ(different_ranges, both_ok);
}

TEST(RelativeSensorTest, FieldOfViewDoesNotShiftOtherSamplesNoise) {
  // The follower spins, so the target is in view of a narrow sensor only part
  // of the time; where both see it, the noise is the same draw.
  SensorConfig wide = NoisyConfig();
  SensorConfig narrow = wide;
  narrow.fov = 1.0;
  RelativeSensor wide_sensor(wide, kMount, 9), narrow_sensor(narrow, kMount, 9);
  int compared = 0, hidden = 0;
  for (int k = 0; k < 400; ++k) {
    const BodyState self = At(0.0, 0.0, 0.05 * k);
    const std::vector<BodyState> targets = {At(3.0, 0.0, 0.0)};
    const TargetObservation a = SampleAndDeliver(wide_sensor, 0.01 * k, self, targets).targets[0];
    const TargetObservation b = SampleAndDeliver(narrow_sensor, 0.01 * k, self, targets).targets[0];
    if (b.status == SampleStatus::kOutOfView) ++hidden;
    if (!b.ok()) continue;
    ++compared;
    ASSERT_EQ(a.range, b.range) << "k=" << k;
    ASSERT_EQ(a.bearing, b.bearing) << "k=" << k;
  }
  EXPECT_GT(compared, 20);
  EXPECT_GT(hidden, 100);
}

// A sensor draws only for its noisy channels (and its dropout when it has
// one): with range noise alone, its range errors are the seed's normal
// stream itself, one draw per target and sample, whatever the targets' status.
TEST(RelativeSensorTest, OnlyTheNoisyChannelsDraw) {
  struct Case {
    const char* name;
    SensorConfig config;
  };
  std::vector<Case> cases(3);
  cases[0].name = "range";
  cases[0].config.noise_sigma.range = 0.05;
  cases[1].name = "bearing";
  cases[1].config.noise_sigma.bearing = 0.02;
  cases[2].name = "heading";
  cases[2].config.noise_sigma.heading = 0.03;
  for (Case& c : cases) {
    SCOPED_TRACE(c.name);
    c.config.range_max = 6.0;  // the second target is out of range: it draws all the same
    const BodyState far_ahead = At(1.0, 12.5, 0.0);
    RelativeSensor sensor(c.config, kMount, 17);
    std::mt19937_64 reference(17);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int k = 0; k < 200; ++k) {
      const RelativeMeasurement m = SampleAndDeliver(sensor, 0.01 * k, kFollower, {kAheadLeft, far_ahead});
      ASSERT_EQ(m.targets[1].status, SampleStatus::kOutOfRange);
      const TargetObservation& o = m.targets[0];
      ASSERT_TRUE(o.ok());
      const double expected_noise = normal(reference);
      normal(reference);  // the second target's draw
      const double range_noise = o.range - 5.0;
      const double bearing_noise = WrapAngle(o.bearing - kAheadLeftBearing);
      const double heading_noise = WrapAngle(o.rel_heading - kAheadLeftHeading);
      const double noise = c.config.noise_sigma.range > 0.0     ? range_noise / c.config.noise_sigma.range
                           : c.config.noise_sigma.bearing > 0.0 ? bearing_noise / c.config.noise_sigma.bearing
                                                                : heading_noise / c.config.noise_sigma.heading;
      ASSERT_NEAR(noise, expected_noise, 1e-9) << "sample " << k;
      // The quiet channels are exact.
      if (c.config.noise_sigma.range == 0.0) {
        ASSERT_NEAR(range_noise, 0.0, 1e-12);
      }
      if (c.config.noise_sigma.bearing == 0.0) {
        ASSERT_NEAR(bearing_noise, 0.0, 1e-12);
      }
      if (c.config.noise_sigma.heading == 0.0) {
        ASSERT_NEAR(heading_noise, 0.0, 1e-12);
      }
    }
  }
}

// Dropout alone draws one uniform per target and sample.
TEST(RelativeSensorTest, DropoutAloneDrawsOneUniformPerTarget) {
  SensorConfig config;
  config.dropout_probability = 0.4;
  RelativeSensor sensor(config, kMount, 5);
  std::mt19937_64 reference(5);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    const RelativeMeasurement m = SampleAndDeliver(sensor, 0.01 * k, kFollower, {kAheadLeft, kAheadLeft});
    for (int i = 0; i < 2; ++i) {
      const bool dropped = uniform(reference) < 0.4;
      ASSERT_EQ(m.targets[i].status, dropped ? SampleStatus::kDropout : SampleStatus::kOk) << k << " " << i;
      if (!dropped) {
        ASSERT_NEAR(m.targets[i].range, 5.0, 1e-12);
      }
    }
  }
}

// An ideal sensor draws nothing: its seed changes nothing, and a noisy
// channel gives the same samples for the same seed and others for another.
TEST(RelativeSensorTest, AnIdealSensorIgnoresItsSeedAndANoisyOneFollowsIt) {
  const auto run = [](const SensorConfig& config, std::uint64_t seed) {
    RelativeSensor sensor(config, kMount, seed);
    std::vector<TargetObservation> out;
    for (int k = 0; k < 300; ++k) {
      const double t = 0.01 * k;
      out.push_back(SampleAndDeliver(sensor, t, kFollower, Receding(t, 0.5)).targets[0]);
    }
    return out;
  };
  const auto same = [](const std::vector<TargetObservation>& a, const std::vector<TargetObservation>& b) {
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!SameObservation(a[i], b[i]) || a[i].bearing_rate != b[i].bearing_rate) return false;
    return true;
  };
  EXPECT_TRUE(same(run(SensorConfig{}, 1), run(SensorConfig{}, 987654321)));
  SensorConfig bearing_only;
  bearing_only.noise_sigma.bearing = 0.01;
  EXPECT_TRUE(same(run(bearing_only, 3), run(bearing_only, 3)));
  EXPECT_FALSE(same(run(bearing_only, 3), run(bearing_only, 4)));
}

// Delivery in place, through the ring of samples in flight: with a latency
// of many samples (the ring grows and wraps) and a target count that changes
// between samples, every delivery is, field for field, the sample an
// undelayed sensor took at its stamp, and the targets a sample no longer
// has are cleared.
TEST(RelativeSensorTest, DelayedDeliveriesAreTheSamplesTakenAtTheirStamps) {
  SensorConfig undelayed;
  undelayed.rate_hz = 300.0;  // not dividing the 1 ms step
  undelayed.noise_sigma = {0.01, 0.01, 0.01};
  undelayed.dropout_probability = 0.1;
  SensorConfig delayed = undelayed;
  delayed.latency = 0.037;
  RelativeSensor now(undelayed, kMount, 11), later(delayed, kMount, 11);
  std::vector<RelativeMeasurement> taken;
  double last_stamp = -1.0;
  int delivered = 0;
  for (int k = 0; k < 3000; ++k) {
    const double t = 0.001 * k;
    std::vector<BodyState> targets = Receding(t, 0.5);
    for (int extra = 0; extra < (k / 7) % 4; ++extra) targets.push_back(At(2.0 + extra, -1.0, 0.1 * extra));
    now.Sample(t, kFollower, targets);
    later.Sample(t, kFollower, targets);
    const RelativeMeasurement& m = now.Deliver(t);
    if (m.fresh) taken.push_back(m);
    const RelativeMeasurement& d = later.Deliver(t);
    ASSERT_EQ(d.fresh, d.num_targets > 0 && d.stamp != last_stamp) << "t=" << t;
    if (!d.fresh) continue;
    last_stamp = d.stamp;
    ++delivered;
    ASSERT_GE(t + 1e-9, d.stamp + 0.037);
    const auto it = std::find_if(taken.begin(), taken.end(), [&](const RelativeMeasurement& s) { return s.stamp == d.stamp; });
    ASSERT_NE(it, taken.end()) << "t=" << t;
    ASSERT_EQ(d.num_targets, it->num_targets);
    for (int i = 0; i < RelativeMeasurement::kMaxTargets; ++i) {
      const TargetObservation& a = d.targets[i];
      const TargetObservation& b = it->targets[i];
      ASSERT_TRUE(SameObservation(a, b) && a.bearing_rate == b.bearing_rate &&
                  a.rel_heading_rate == b.rel_heading_rate && a.rates_valid == b.rates_valid)
          << "t=" << t << " target " << i;
      if (i >= d.num_targets) {
        ASSERT_EQ(a.status, SampleStatus::kNone);
      }
    }
  }
  EXPECT_GT(delivered, 850);
}

TEST(RelativeSensorTest, DefaultConfigIsValid) {
  EXPECT_NO_THROW(ValidateSensorConfig(SensorConfig{}));
  SensorConfig edges;
  edges.fov = 2.0 * kPi;
  edges.dropout_probability = 0.0;
  edges.range_max = kInf;
  EXPECT_NO_THROW(ValidateSensorConfig(edges));
}

TEST(RelativeSensorTest, ValidateRejectsBadValuesNamingTheField) {
  struct BadCase {
    const char* field;  // as the world file's sensor block spells it
    std::function<void(SensorConfig&)> spoil;
  };
  const std::vector<BadCase> cases = {
      {"rate", [](SensorConfig& c) { c.rate_hz = -1.0; }},
      {"rate", [](SensorConfig& c) { c.rate_hz = kNaN; }},
      {"latency", [](SensorConfig& c) { c.latency = -0.01; }},
      {"latency", [](SensorConfig& c) { c.latency = kInf; }},
      {"noise.range", [](SensorConfig& c) { c.noise_sigma.range = -0.1; }},
      {"noise.bearing", [](SensorConfig& c) { c.noise_sigma.bearing = kNaN; }},
      {"noise.heading", [](SensorConfig& c) { c.noise_sigma.heading = kInf; }},
      {"bias.range", [](SensorConfig& c) { c.bias.range = kNaN; }},
      {"bias.bearing", [](SensorConfig& c) { c.bias.bearing = kInf; }},
      {"bias.heading", [](SensorConfig& c) { c.bias.heading = -kInf; }},
      {"range_max", [](SensorConfig& c) { c.range_max = 0.0; }},
      {"range_max", [](SensorConfig& c) { c.range_max = kNaN; }},
      {"fov", [](SensorConfig& c) { c.fov = 0.0; }},
      {"fov", [](SensorConfig& c) { c.fov = 7.0; }},
      {"dropout", [](SensorConfig& c) { c.dropout_probability = 1.5; }},
      {"dropout", [](SensorConfig& c) { c.dropout_probability = -0.1; }},
      {"rate_filter_tau", [](SensorConfig& c) { c.rate_filter_tau = -1.0; }},
  };
  for (const BadCase& c : cases) {
    SensorConfig config;
    c.spoil(config);
    SCOPED_TRACE(c.field);
    try {
      ValidateSensorConfig(config);
      ADD_FAILURE() << "expected std::invalid_argument";
    } catch (const std::invalid_argument& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(std::string(c.field) + " = "), std::string::npos) << message;
    }
    EXPECT_THROW(RelativeSensor(config, kMount, 1), std::invalid_argument);
  }
}

}  // namespace
}  // namespace formation
