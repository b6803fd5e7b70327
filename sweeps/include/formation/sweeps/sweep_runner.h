// Running a sweep: every run of this shard that DIR/runs/ does not already
// hold, in parallel on a pool of threads, each run on its own copy of its
// point's world (runs share nothing mutable). Each finished run is written
// to DIR/runs/<id>.json through a temporary file and a rename, so killing the
// process at any moment loses at most the runs in flight, and running the
// same sweep again into DIR does only what is missing. When this shard's
// runs are all done, DIR/results.csv and DIR/summary.md are regenerated from
// DIR/runs/ (sweep_results.h).
//
// DIR/sweep.json describes the sweep (axes, criteria, fingerprint, and the
// build that started it; a resume by another build is added as resumed_by
// and reported in the warnings); a DIR holding another sweep's results is
// refused.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "formation/sweeps/sweep_file.h"

namespace formation {

struct SweepRunOptions {
  std::string out_dir;
  int jobs = 0;    // worker threads; 0: every core this process may use
  int shard = 0;   // run only ids with id % shards == shard
  int shards = 1;
  bool keep_logs = false;  // also DIR/logs/<id>/: a run folder (log.csv, log.schema.json, summary.json, world.yaml)
  bool progress = true;    // a progress bar on stderr
  // Checked between runs and during them: once true, no new run starts and
  // runs in flight are abandoned (nothing of them is written).
  const std::atomic<bool>* stop = nullptr;
};

struct SweepRunReport {
  std::size_t total = 0;         // runs in the sweep
  std::size_t selected = 0;      // runs of this shard
  std::size_t already_done = 0;  // of those, found in DIR/runs/ at the start
  std::size_t ran = 0;           // finished by this call
  std::size_t failed = 0;        // done runs of this shard that failed their criteria
  bool interrupted = false;      // stopped before every selected run was done
  double wall_seconds = 0.0;
  std::vector<std::string> warnings;  // e.g. a resume by another build than the one that started DIR
};

// Throws WorldError for a DIR that holds another sweep, std::runtime_error
// when a file cannot be written, and what a run throws (naming its id).
SweepRunReport RunSweep(const SweepSpec& sweep, const SweepRunOptions& options);

struct RunOneOptions {
  std::string logs_dir;  // non-empty: write log.csv, summary.json, world.yaml there
  const std::atomic<bool>* stop = nullptr;
};

// One run, in memory: the record RunSweep writes as DIR/runs/<id>.json.
// Returns an empty (null) json when stopped.
nlohmann::ordered_json RunOne(const SweepSpec& sweep, std::size_t id, const RunOneOptions& options = {});

// Above kLargeOutputBytes (formation/worlds/output_budget.h) a sweep needs
// --allow-large. Per run: its record and results.csv row, at most
// kSweepRunBytes + kSummaryLinkBytes per link; with keep_logs also its folder
// (EstimateRunOutput of its point's world).
inline constexpr std::uint64_t kSweepRunBytes = 8 * 1024;
// The bytes a whole sweep (every shard) will write, saturating.
std::uint64_t EstimateSweepOutput(const SweepSpec& sweep, bool keep_logs);

// DIR/sweep.json's content for a sweep.
nlohmann::ordered_json SweepMetadata(const SweepSpec& sweep);

// The cores this process may run on (its CPU affinity mask).
int AvailableCores();

}  // namespace formation
