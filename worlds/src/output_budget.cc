#include "formation/worlds/output_budget.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/table_schema.h"
#include "formation/worlds/world_file.h"

namespace formation {

std::uint64_t SaturatingAdd(std::uint64_t a, std::uint64_t b) {
  return a > std::numeric_limits<std::uint64_t>::max() - b ? std::numeric_limits<std::uint64_t>::max() : a + b;
}

std::uint64_t SaturatingMul(std::uint64_t a, std::uint64_t b) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return std::numeric_limits<std::uint64_t>::max();
  return a * b;
}

namespace {

// A count from a double, saturating (a bad or huge value is the maximum).
std::uint64_t Count(double value) {
  if (!(value >= 0.0)) return 0;
  if (!(value < 1.8e19)) return std::numeric_limits<std::uint64_t>::max();
  return static_cast<std::uint64_t>(std::ceil(value));
}

}  // namespace

std::uint64_t LogRows(const Simulation& sim) {
  const WorldSpec& w = sim.world();
  // As CsvLogger: every stride-th tick, and the tick that ends the run.
  const double per_log = 1.0 / (w.log_rate * w.time_step);
  const long long stride = std::isfinite(per_log) ? std::max<long long>(1, std::llround(per_log)) : 1;
  const auto steps = static_cast<std::uint64_t>(std::max<long long>(0, sim.steps_total()));
  return steps / static_cast<std::uint64_t>(stride) + 2;
}

OutputEstimate EstimateRunOutput(const Simulation& sim, const OutputExtras& extras) {
  const WorldSpec& w = sim.world();
  const std::vector<TableColumn> columns = LogColumns(sim);
  OutputEstimate e;
  e.log_rows = LogRows(sim);
  e.log_columns = columns.size();
  e.log_bytes = SaturatingAdd(SaturatingMul(SaturatingMul(e.log_rows, e.log_columns), kLogFieldBytes),
                              CsvHeader(columns).size());
  const std::uint64_t links = sim.links().size();
  e.other_bytes = TableSchemaJson(columns).size() + 2 * w.document.size() + 4096 + kSummaryBytes +
                  links * kSummaryLinkBytes;
  if (extras.render) e.render_bytes = EstimateRenderBytes(w.duration, links, extras);
  if (extras.mcap) {
    const std::uint64_t per_row = w.robots.size() * kMcapRobotRowBytes + e.log_columns * kMcapFieldBytes;
    e.mcap_bytes = SaturatingMul(e.log_rows, per_row);
  }
  return e;
}

std::uint64_t EstimateRenderBytes(double duration, std::uint64_t links, const OutputExtras& extras) {
  const std::uint64_t pixels = static_cast<std::uint64_t>(std::max(0, extras.width)) *
                               static_cast<std::uint64_t>(std::max(0, extras.height));
  std::uint64_t bytes = 0;
  if (extras.video && extras.speed > 0.0) {
    const std::uint64_t frames = SaturatingAdd(Count(duration / extras.speed * extras.fps), 1);
    bytes = SaturatingMul(frames, pixels / 8);
  }
  bytes = SaturatingAdd(bytes, SaturatingMul(std::max(0, extras.pictures), pixels * 4));
  return SaturatingAdd(bytes, SaturatingMul((links + 1) * std::max(1, extras.plot_formats), kPlotBytes));
}

std::string BytesText(std::uint64_t bytes) {
  static const char* kUnits[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1024.0 && unit < 6) {
    value /= 1024.0;
    ++unit;
  }
  char buffer[48];
  if (unit == 0) std::snprintf(buffer, sizeof buffer, "%llu B", static_cast<unsigned long long>(bytes));
  else std::snprintf(buffer, sizeof buffer, "%.3g %s", value, kUnits[unit]);
  return buffer;
}

std::string OutputText(const OutputEstimate& e) {
  std::string parts;
  if (e.log_rows || e.log_bytes || e.other_bytes)  // a run's files (not when only re-rendering a finished one)
    parts = "log.csv " + std::to_string(e.log_rows) + " rows x " + std::to_string(e.log_columns) + " columns x " +
            std::to_string(kLogFieldBytes) + " B = " + BytesText(e.log_bytes) + ", other files " +
            BytesText(e.other_bytes);
  if (e.render_bytes) parts += (parts.empty() ? "" : ", ") + std::string("--render ") + BytesText(e.render_bytes);
  if (e.mcap_bytes) parts += (parts.empty() ? "" : ", ") + std::string("--mcap ") + BytesText(e.mcap_bytes);
  return BytesText(e.total()) + " (" + parts + ")";
}

void CheckOutputBudget(const OutputEstimate& estimate, bool allow_large, const std::string& where,
                       const std::string& advice) {
  if (estimate.total() <= kLargeOutputBytes || allow_large) return;
  throw WorldError(where + "a large output: an estimated " + OutputText(estimate) + ", more than " +
                   BytesText(kLargeOutputBytes) + "; " + advice + ", or pass --allow-large to write it anyway");
}

}  // namespace formation
