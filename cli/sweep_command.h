// formation sweep SWEEP.yaml --out DIR: a parameter sweep over a world file,
// run in parallel, resumable, in Slurm shards if asked (docs/sweeps.md).
//   formation sweep SWEEP --out DIR [--jobs N] [--shard I --shards N] [--keep-logs] [--quiet]
//   formation sweep SWEEP --out DIR --emit-slurm [--shards N] [--cpus-per-task C] [--time T] [--partition P]
//   formation sweep SWEEP --dry-run [--allow-large] [--allow-folder DIR]... (plugins never loaded)
//   formation sweep --merge DIR1 DIR2 ... --out DIR
//
// Wiring (cli/formation_main.cc):
//   formation::SweepCommandOptions sweep_options;
//   CLI::App* sweep = formation::AddSweepCommand(app, sweep_options);
//   ... if (*sweep) return formation::SweepCommand(sweep_options);
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

namespace formation {

struct SweepCommandOptions {
  std::string sweep_file;
  std::string out_dir;
  int jobs = 0;  // 0: every core this process may use
  std::optional<int> shard;   // default: SLURM_ARRAY_TASK_ID when --shards > 1
  std::optional<int> shards;
  bool keep_logs = false;
  bool quiet = false;
  bool dry_run = false;
  bool allow_large = false;  // more than kLargeSweepRuns runs, or large runs
  bool allow_plugins = false;               // load the base world's plugins (--dry-run checks, loads none)
  std::vector<std::string> allow_folders;   // further folders its URDFs and meshes may be read from
  std::vector<std::string> merge;
  bool emit_slurm = false;
  int cpus_per_task = 2;
  std::string time_limit;
  std::string partition;
};

// Registers the `sweep` subcommand and its options; returns it.
CLI::App* AddSweepCommand(CLI::App& app, SweepCommandOptions& options);

// Runs what the options ask. Returns 0 when every run of the shard is done
// (whether the runs passed or failed their criteria: the verdicts are the
// sweep's results); 128 + the signal when interrupted by SIGINT or SIGTERM,
// which it catches from its first step to the process's end (finished runs
// are kept: the same command resumes); otherwise prints
// "formation: error: ..." and returns 2 for a usage error, 1 for others
// (cli/exit_codes.h).
int SweepCommand(const SweepCommandOptions& options);

}  // namespace formation
