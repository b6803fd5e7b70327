// The outputs of a run: the CSV log, the per-link metrics and summary.json,
// written atomically (a temporary file renamed into place on success).
#pragma once

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "formation/worlds/simulation.h"

namespace formation {

// Writes one CSV row per logged tick: t; every robot's R.x, R.y, R.theta,
// R.v, R.w; every link's measured q, its measured and true errors, the
// command, the adaptive parameters and the controller status.
// With a file, rows are buffered and written in large blocks; without one
// they accumulate in text().
class CsvLogger final : public TickObserver {
 public:
  explicit CsvLogger(const Simulation& sim, std::FILE* file = nullptr);
  void Observe(const Simulation& sim) override;
  // Writes what is buffered to the file; throws std::runtime_error on failure.
  void Flush();
  const std::string& text() const { return buffer_; }
  static std::vector<std::string> Header(const Simulation& sim);

 private:
  std::FILE* file_;
  std::string buffer_;
  long long stride_;
  std::vector<double> channels_;
};

// Streaming metrics per link over every tick, from ground-truth errors:
// settling time into the 2 % band of the initial error (never tighter than
// 0.1 % of a desired distance or 1 mrad of bearing), overshoot, final,
// RMS, IAE and maximum error, peak commands, control effort (integral of
// |u|^2), time in saturation, status counts, and the switches with the
// avoidance mode's own error metrics.
class MetricsObserver final : public TickObserver {
 public:
  explicit MetricsObserver(const Simulation& sim);
  void Observe(const Simulation& sim) override;
  nlohmann::json Summary(const Simulation& sim) const;

 private:
  struct Component {
    double initial = 0.0, band = 0.0, last_outside = 0.0, overshoot = 0.0;
    double final = 0.0, sum_sq = 0.0, iae = 0.0, max_abs = 0.0;
    double entered_band = -1.0;  // first time inside the band (-1: never)
  };
  // The error metrics of one formation (the link's own, or its avoidance
  // mode's while active).
  struct Channel {
    std::vector<double> floor;  // smallest band per component
    std::vector<Component> c_;
    long long samples = 0;
    double first_active = 0.0;
    void Add(double t, double dt, const FormationVector& error);
    nlohmann::json Json(const std::vector<std::string>& names) const;
    double settling_time() const;
  };
  struct Link {
    std::vector<Channel> channels;
    double peak_a = 0.0, peak_b = 0.0, effort = 0.0, saturated_time = 0.0;
    long long status_counts[8] = {};
  };
  std::vector<Link> links_;
  double dt_;
  struct ChannelStats {
    double sum_abs = 0.0, max_abs = 0.0;
    long long samples = 0;
  };
  std::vector<double> channels_;
  std::vector<ChannelStats> channel_stats_;
};

// Formats a double as the shortest text that reads back to the same value.
void AppendNumber(std::string& out, double value);

// Writes `contents` to `path` through `path.tmp` and a rename.
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace formation
