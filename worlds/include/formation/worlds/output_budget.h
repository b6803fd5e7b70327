// The bytes a run will write, estimated before it starts, and the budget
// above which writing them needs `--allow-large` (LoadOptions::allow_large).
//   log.csv   rows x columns x kLogFieldBytes, plus the header; rows are the
//             logged ticks: steps / stride + 2 (stride = 1 / (log_rate x
//             time_step), rounded, at least 1; the first and the last tick)
//   the rest  log.schema.json (its exact text), world.yaml (2 x the world
//             file + 4 KiB) and summary.json (kSummaryBytes + kSummaryLinkBytes
//             per link)
//   --render  video.mp4: frames (duration / speed x fps, + 1) x width x height
//             / 8 (1 bit a pixel); pictures: width x height x 4 each (final
//             and chase snapshots, --snapshot times); plots: kPlotBytes per
//             link and format, and one more set
//   --mcap    rows x (robots x kMcapRobotRowBytes + columns x kMcapFieldBytes)
// The bounds are stated, not measured: a log's numbers are at most 24
// characters (AppendNumber's shortest round trip, "-2.2250738585072014e-308"),
// so the log's figure is an upper bound; the shipped worlds write 60 to 75 %
// of it.
#pragma once

#include <cstdint>
#include <string>

namespace formation {

class Simulation;

// Above this many bytes (1 GiB) a run or a sweep is large: legal, but it
// needs `--allow-large`.
inline constexpr std::uint64_t kLargeOutputBytes = std::uint64_t{1} << 30;
inline constexpr std::uint64_t kLogFieldBytes = 25;  // 24 characters and the comma (or newline)
inline constexpr std::uint64_t kSummaryBytes = 16 * 1024;
inline constexpr std::uint64_t kSummaryLinkBytes = 4 * 1024;
inline constexpr std::uint64_t kPlotBytes = 1024 * 1024;
inline constexpr std::uint64_t kMcapRobotRowBytes = 640;  // a /tf and a pose message, JSON, with record headers
inline constexpr std::uint64_t kMcapFieldBytes = 64;      // a log column in its topic's JSON message, key included

// What `--render` and `--mcap` add to a run (the CLI fills it from its
// flags and the world's `render:` settings).
struct OutputExtras {
  bool render = false;
  bool video = true;
  int width = 1280, height = 720;
  double fps = 30.0, speed = 1.0;
  int pictures = 2;       // snapshot_final.png, snapshot_chase_final.png and the --snapshot times
  int plot_formats = 1;   // png, pdf, svg
  bool mcap = false;
};

struct OutputEstimate {
  std::uint64_t log_rows = 0, log_columns = 0;
  std::uint64_t log_bytes = 0;    // log.csv
  std::uint64_t other_bytes = 0;  // log.schema.json, summary.json, world.yaml
  std::uint64_t render_bytes = 0; // video.mp4, pictures, plots (--render)
  std::uint64_t mcap_bytes = 0;   // run.mcap (--mcap)
  std::uint64_t total() const { return log_bytes + other_bytes + render_bytes + mcap_bytes; }
};

// The rows log.csv will hold for this simulation's world (see above).
std::uint64_t LogRows(const Simulation& sim);
OutputEstimate EstimateRunOutput(const Simulation& sim, const OutputExtras& extras = {});
// What --render writes for a run of `duration` s with `links` links (see
// above; extras.render is not read): also what `formation render` of a
// finished run is held to.
std::uint64_t EstimateRenderBytes(double duration, std::uint64_t links, const OutputExtras& extras);

// "1.2 GiB (log.csv 100002 rows x 5001 columns x 25 B = 11.6 GiB, other files 2.1 MiB)"
std::string OutputText(const OutputEstimate& estimate);
// "1.2 GiB" (B, KiB, MiB, GiB, TiB; three significant digits).
std::string BytesText(std::uint64_t bytes);
// Saturating arithmetic for estimates (never wraps).
std::uint64_t SaturatingAdd(std::uint64_t a, std::uint64_t b);
std::uint64_t SaturatingMul(std::uint64_t a, std::uint64_t b);

// Throws WorldError "WHERE: a large output: an estimated X ...; ADVICE, or
// pass --allow-large to write it anyway" when the estimate is above
// kLargeOutputBytes and !allow_large.
void CheckOutputBudget(const OutputEstimate& estimate, bool allow_large, const std::string& where,
                       const std::string& advice = "lower log_rate, shorten duration");

}  // namespace formation
