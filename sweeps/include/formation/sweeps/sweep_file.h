// Sweep files (YAML): a base world, fixed overrides, axes to vary, sampling,
// repetitions and pass/fail criteria. Every axis is a set of values written
// into the base world's document at one or more paths (world_document.h)
// before the world parser reads it, so any key a world file accepts can be
// swept, including keys added to worlds later. Loading expands and validates
// every point: a bad sweep file is one line "FILE:LINE: key: what".
//
//   base: ../default.yaml            # relative to the sweep file
//   seed: 7                          # the sweep's seed (default 1)
//   repetitions: 3                   # runs per point (default 1)
//   sampling: grid                   # grid (default) | random, with samples: N
//   set: {duration: 30}              # path: value, applied to every point
//   axes:
//     - name: latency
//       path: robots[sensor].sensor.latency   # or a list of paths
//       values: [0, 0.05, 0.1]                # or range: {from, to, steps}
//     - name: law
//       path: formation[*].controller
//       values: [{type: first_order, variant: published}, {type: desai}]
//       labels: [published, desai]            # optional, one per value
//   criteria: {after: 20, band: {l: 0.02, psi: 0.05}, max_error: 10, min_separation: 0.2}
//
// The reference with every key is docs/sweeps.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formation/sweeps/criteria.h"
#include "formation/sweeps/world_document.h"
#include "formation/worlds/world_file.h"
#include "formation/worlds/world_spec.h"

namespace formation {

struct SweepAxis {
  std::string name;
  std::vector<DocPath> paths;
  std::vector<DocNode> values;      // the grid's values (a range's steps)
  std::vector<std::string> labels;  // one per value
  // A range without steps under random sampling: drawn uniformly in [from, to].
  bool continuous = false;
  double from = 0.0, to = 0.0;
  int line = 0;  // the axis's line in the sweep file
};

struct SweepPoint {
  std::vector<std::string> labels;  // the value of each axis, as in results
  std::string canonical;            // the world document after the overrides, flow YAML
  WorldSpec world;                  // parsed and validated; its seed is replaced per run
};

struct SweepSpec {
  std::string source;       // the sweep file
  std::string name;         // its file name without extension
  std::string description;  // optional text for the summary
  std::string base;         // the base world file
  std::uint64_t seed = 1;
  int repetitions = 1;
  std::string sampling = "grid";  // "grid" or "random"
  SweepCriteria criteria;
  std::vector<SweepAxis> axes;
  std::vector<SweepPoint> points;  // grid: the first axis varies slowest
  std::string fingerprint;         // identifies the expanded sweep (points, seeds, criteria)

  std::size_t num_runs() const { return points.size() * static_cast<std::size_t>(repetitions); }
};

// A sweep of more than this many runs is "large": legal, but it needs
// LoadOptions::allow_large (`--allow-large`); the points and runs are
// counted before any point is built.
inline constexpr std::size_t kLargeSweepRuns = 10000;

// Throws WorldError ("FILE:LINE: key: what"). The sweep file and its base
// world are read as bounded input (formation/worlds/input.h); `options`
// apply to the sweep and to every point's world.
SweepSpec LoadSweepFile(const std::string& path, const LoadOptions& options = {});
// `source_name` locates a relative `base` (its folder) and names the file in messages.
SweepSpec ParseSweep(const std::string& yaml_text, const std::string& source_name, const LoadOptions& options = {});

// The work of a sweep, for messages: "36 points x 5 repetitions = 180 runs, 5400000 engine steps in all".
std::string WorkText(const SweepSpec& sweep);

// A run of a sweep: id = point * repetitions + repetition, stable across
// resumes and shards.
struct SweepRunKey {
  std::size_t id = 0, point = 0;
  int repetition = 0;
  std::uint64_t seed = 0;  // RunSeed(sweep seed, point, repetition)
};
SweepRunKey RunKeyOf(const SweepSpec& sweep, std::size_t id);

// SplitMix64 (Steele, Lea, Flood 2014): the finaliser of the SplitMix64 generator.
std::uint64_t SplitMix64(std::uint64_t x);
// A run's world seed: SplitMix64(SplitMix64(SplitMix64(seed) ^ point) ^ repetition).
std::uint64_t RunSeed(std::uint64_t sweep_seed, std::size_t point, int repetition);

}  // namespace formation
