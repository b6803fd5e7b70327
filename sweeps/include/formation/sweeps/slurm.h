// A sweep as a Slurm job array. Array task I runs shard I of N (the runs
// whose id % N == I) into DIR/shards/I, reading its shard from
// SLURM_ARRAY_TASK_ID and its thread count from SLURM_CPUS_PER_TASK; a
// resubmitted task resumes. A second script merges the shards into DIR:
//   jid=$(sbatch --parsable DIR/sweep.sbatch)
//   sbatch --dependency=afterany:$jid DIR/merge.sbatch
//
// Nothing in a name, path or option runs: every value in a shell command
// line of the scripts is one ShellQuote word; a value in an #SBATCH line
// (DIR, --time, --partition) must be one word without control characters,
// spaces, quotes, backslashes, '#' or '%', or is refused; the job name keeps only
// letters, digits, '-', '_' and '.'; a value in a comment has its control
// characters escaped (\n, \xHH).
#pragma once

#include <string>

#include "formation/sweeps/sweep_file.h"

namespace formation {

struct SlurmOptions {
  std::string formation;   // the formation program, absolute
  std::string sweep_file;  // absolute
  std::string out_dir;     // absolute
  int shards = 1;
  int cpus_per_task = 1;
  std::string time_limit;  // sbatch --time; empty: the partition's default
  std::string partition;   // empty: the default partition
  bool keep_logs = false;
};

struct SlurmScripts {
  std::string array;  // DIR/sweep.sbatch
  std::string merge;  // DIR/merge.sbatch
};

// `s` as one shell word: between single quotes, each ' written as '\''.
std::string ShellQuote(const std::string& s);

// Throws WorldError, one line naming the option, for options Slurm cannot
// take (a DIR, --time or --partition outside the #SBATCH characters above,
// no shards).
SlurmScripts MakeSlurmScripts(const SweepSpec& sweep, const SlurmOptions& options);

// Writes both scripts into options.out_dir (executable) and creates
// DIR/slurm/ for the tasks' output files. Returns the array script's path.
std::string WriteSlurmScripts(const SweepSpec& sweep, const SlurmOptions& options);

}  // namespace formation
