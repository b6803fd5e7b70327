// The outputs of a run: the CSV log and its columns, the per-link metrics
// and summary.json.
#pragma once

#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "formation/worlds/simulation.h"
#include "formation/worlds/table_schema.h"

namespace formation {

// The columns of log.csv, in order, with their types, units and meanings:
// t; every robot's R.x, R.y, R.theta, R.v, R.w; every link's measured q,
// its measured and true errors, the sensor's rate estimates q', the
// adaptive parameters, (with avoid: the mode and the same of the avoidance
// formation), the command and the controller status; the engine's channels.
// Measured columns are empty until the law has used a first sample (rates:
// until the sensor has two). The logger's header and log.schema.json are
// both written from this list.
std::vector<TableColumn> LogColumns(const Simulation& sim);

// Writes one CSV row per logged tick (LogColumns). With a file, rows are
// buffered and written in large blocks; without one they accumulate in text().
class CsvLogger final : public TickObserver {
 public:
  // `path` names the file in error messages.
  explicit CsvLogger(const Simulation& sim, std::FILE* file = nullptr, std::string path = "log.csv");
  void Observe(const Simulation& sim) override;
  // The ground truth only at the ticks it logs (and the one that stops a run).
  bool ReadsTruth(const Simulation& sim) const override { return sim.tick_index() % stride_ == 0; }
  // Writes what is buffered to the file; throws std::runtime_error naming
  // the file and the system's reason on failure.
  void Flush();
  const std::string& text() const { return buffer_; }
  static std::vector<std::string> Header(const Simulation& sim);

 private:
  std::FILE* file_;
  std::string path_;
  std::string buffer_;
  long long stride_;
  std::vector<double> channels_;
};

// Streaming metrics per link over every tick, from ground-truth errors:
// settling into a band per component (the larger of
// metrics.settling_fraction x |the initial error| and an absolute
// tolerance, MetricsSettings), overshoot, final, RMS, IAE and maximum
// error, peak commands, control effort (integral of |u|^2), time in
// saturation, status counts, and the switches with the avoidance mode's
// own error metrics. A component still outside its band at the end has not
// settled: its settling_time is null. It reads the ground truth at every
// tick (settling to the tick, IAE and RMS over every tick).
class MetricsObserver final : public TickObserver {
 public:
  explicit MetricsObserver(const Simulation& sim);
  void Observe(const Simulation& sim) override;
  // The run's summary (summary.json), with its status: "ok", "diverged",
  // "tipped_over" (the run stopped early; stopped_at and detail say when
  // and why) or "never_sensed" (it ran to the end, but some follower's law
  // never received a usable sample).
  nlohmann::json Summary(const Simulation& sim) const;

 private:
  struct Component {
    double initial = 0.0, tolerance = 0.0, band = 0.0, overshoot = 0.0;
    double last_outside = -1.0;  // last time outside the band (-1: never)
    bool outside_now = false;    // at the latest sample
    double final = 0.0, sum_sq = 0.0, iae = 0.0, max_abs = 0.0;
    double entered_band = -1.0;  // first time inside the band (-1: never)
  };
  // The error metrics of one formation (the link's own, or its avoidance
  // mode's while active).
  struct Channel {
    std::vector<double> tolerance;  // absolute part of the band, per component
    std::vector<double> floor;      // for overshoot percentages of a start inside the band
    std::vector<Component> c_;
    long long samples = 0;
    double first_active = 0.0;
    void Add(double t, double dt, const FormationVector& error, double fraction);
    nlohmann::json Json(const std::vector<std::string>& names) const;
    std::optional<double> settling_time() const;  // nullopt: not settled
  };
  struct Link {
    std::vector<Channel> channels;
    double peak_a = 0.0, peak_b = 0.0, effort = 0.0, saturated_time = 0.0;
    long long status_counts[8] = {};
    double first_sample = -1.0;  // when the law first used a measurement (-1: never)
    // The smallest margins while avoiding, and when (t < 0: never measured).
    double min_feasibility = 0.0, min_feasibility_t = -1.0;
    double min_singularity = 0.0, min_singularity_t = -1.0;
  };
  std::vector<Link> links_;
  double dt_;
  double fraction_;
  struct ChannelStats {
    double sum_abs = 0.0, max_abs = 0.0;
    long long samples = 0;
  };
  std::vector<double> channels_;
  std::vector<ChannelStats> channel_stats_;
};

// The absolute settling tolerance of a formation's two components: the
// world's metrics.settling_tolerance where it names the quantity, else the
// sensor's resolution (3 sigma + |bias|), never below 0.1 % of a desired
// distance or 1 mrad of bearing.
std::vector<double> SettlingTolerance(const ModeRuntime& mode, const SensorConfig& sensor, const MetricsSettings& metrics);

// "not settled (error X at the end, outside the Q band of B)" or
// "settled at T s" for a link of a summary.
std::string SettlingText(const nlohmann::json& link);

// A JSON number, or null for NaN and infinities (and for nullopt).
nlohmann::json JsonNumber(double value);
nlohmann::json JsonNumber(const std::optional<double>& value);

// Formats a double as the shortest text that reads back to the same value.
void AppendNumber(std::string& out, double value);

// Writes `contents` to `path` through a temporary file beside it (unique to
// this process), flushed to disk, and a rename.
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace formation
