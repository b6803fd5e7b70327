#include "formation/sweeps/slurm.h"

#include <filesystem>

#include "formation/worlds/world_file.h"
#include "internal/files.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// #SBATCH lines are read by sbatch, not by the shell, and are not quoted
// here: a value there must be one word of the characters sbatch takes
// literally. Control characters (a newline would end the line), spaces,
// quotes, backslashes and '#' (which sbatch parses) and '%' (a file name pattern)
// are refused.
void CheckSbatchWord(const std::string& what, const std::string& s) {
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f || c == ' ' || c == '"' || c == '\'' || c == '\\' || c == '#' || c == '%')
      throw WorldError(what + " '" + s + "': an #SBATCH line cannot hold control characters, spaces, quotes, '\\', "
                       "'#' or '%'; choose another");
  }
}

// A value in a comment line: control characters shown escaped, so that it
// stays on its line.
std::string Comment(const std::string& s) { return WorldError::OneLine(s); }

std::string JobName(const SweepSpec& sweep) {
  std::string name = "sweep-" + sweep.name;
  for (char& c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  return name;
}

}  // namespace

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') out += "'\\''";
    else out.push_back(c);
  }
  return out + "'";
}

SlurmScripts MakeSlurmScripts(const SweepSpec& sweep, const SlurmOptions& options) {
  if (options.shards < 1) throw WorldError("--shards: expected at least one shard");
  if (options.cpus_per_task < 1) throw WorldError("--cpus-per-task: expected at least one CPU");
  CheckSbatchWord("--out", options.out_dir);
  if (!options.time_limit.empty()) CheckSbatchWord("--time", options.time_limit);
  if (!options.partition.empty()) CheckSbatchWord("--partition", options.partition);
  const std::string dir = options.out_dir;
  const std::string n = std::to_string(options.shards);
  const std::string header_options =
      (options.time_limit.empty() ? "" : "#SBATCH --time=" + options.time_limit + "\n") +
      (options.partition.empty() ? "" : "#SBATCH --partition=" + options.partition + "\n");

  SlurmScripts s;
  s.array = "#!/bin/bash\n"
            "# Sweep " + Comment(sweep.name) + " (" + std::to_string(sweep.num_runs()) +
            " runs) as a Slurm job array: task I\n"
            "# runs shard I of " + n + " (the runs whose id % " + n + " == I) into " + Comment(dir) + "/shards/I.\n"
            "# A resubmitted task resumes: runs already finished are kept. Submit, then merge\n"
            "# when every task has ended:\n"
            "#   jid=$(sbatch --parsable " + ShellQuote(dir + "/sweep.sbatch") + ")\n"
            "#   sbatch --dependency=afterany:$jid " + ShellQuote(dir + "/merge.sbatch") + "\n"
            "#SBATCH --job-name=" + JobName(sweep) + "\n"
            "#SBATCH --array=0-" + std::to_string(options.shards - 1) + "\n"
            "#SBATCH --cpus-per-task=" + std::to_string(options.cpus_per_task) + "\n"
            "#SBATCH --output=" + dir + "/slurm/%A_%a.out\n" + header_options +
            "set -eu\n"
            "exec " + ShellQuote(options.formation) + " sweep " + ShellQuote(options.sweep_file) + " --out " +
            ShellQuote(dir) + "/shards/\"${SLURM_ARRAY_TASK_ID}\" --shards " + n + " --jobs \"${SLURM_CPUS_PER_TASK:-" +
            std::to_string(options.cpus_per_task) + "}\"" + (options.keep_logs ? " --keep-logs" : "") + "\n";

  std::string shards;
  for (int i = 0; i < options.shards; ++i) {
    shards.push_back(' ');
    shards += ShellQuote(dir + "/shards/" + std::to_string(i));
  }
  s.merge = "#!/bin/bash\n"
            "# Joins the shards of sweep " + Comment(sweep.name) + " into " + Comment(dir) +
            " (results.csv, summary.md).\n"
            "#SBATCH --job-name=" + JobName(sweep) + "-merge\n"
            "#SBATCH --cpus-per-task=1\n"
            "#SBATCH --output=" + dir + "/slurm/%j_merge.out\n" + header_options +
            "set -eu\n"
            "exec " + ShellQuote(options.formation) + " sweep --merge" + shards + " --out " + ShellQuote(dir) + "\n";
  return s;
}

std::string WriteSlurmScripts(const SweepSpec& sweep, const SlurmOptions& options) {
  const SlurmScripts scripts = MakeSlurmScripts(sweep, options);
  const fs::path dir(options.out_dir);
  std::error_code ec;
  // Where Slurm writes the tasks' output, and where the tasks write: real folders, never links.
  internal::RealSubfolder(options.out_dir, "slurm");
  internal::RealSubfolder(options.out_dir, "shards", /*create=*/false);
  const internal::SweepFolderWriter writer(options.out_dir);
  const fs::path array = dir / "sweep.sbatch", merge = dir / "merge.sbatch";
  internal::WriteFileAtomic(array.string(), scripts.array);
  internal::WriteFileAtomic(merge.string(), scripts.merge);
  const auto exec = fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                    fs::perms::others_exec;
  fs::permissions(array, exec, ec);
  fs::permissions(merge, exec, ec);
  return array.string();
}

}  // namespace formation
