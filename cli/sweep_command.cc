#include "sweep_command.h"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <new>

#include "exit_codes.h"
#include "trust_flags.h"
#include "formation/sweeps/slurm.h"
#include "formation/sweeps/sweep_file.h"
#include "formation/sweeps/sweep_results.h"
#include "formation/sweeps/sweep_runner.h"
#include "formation/worlds/output_budget.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_stop{false};
std::atomic<bool> g_writing{false};
volatile sig_atomic_t g_signal = 0;

extern "C" void OnStopSignal(int signal) {
  if (!g_writing.load() || g_signal != 0) _exit(128 + signal);
  g_signal = signal;
  g_stop.store(true);
}

// SIGINT and SIGTERM (Slurm's scancel and time limit), from the command's
// first step to the process's end, whatever mask the process inherited: the
// command exits with 128 + the signal. While nothing is being written
// (loading the sweep, printing) it exits at once; while it writes (see
// Writing) the first signal stops the sweep between engine steps and the
// command returns once what it began is written whole; a second signal ends
// the process at once.
void CatchStopSignals() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaddset(&action.sa_mask, SIGINT);
  sigaddset(&action.sa_mask, SIGTERM);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &stop, nullptr);
}

// While one lives, a stop signal is a request that the sweep polls.
class Writing {
 public:
  Writing() { g_writing.store(true); }
  ~Writing() { g_writing.store(false); }
  Writing(const Writing&) = delete;
  Writing& operator=(const Writing&) = delete;
};

int ShardFromEnvironment(int shards) {
  const char* task = std::getenv("SLURM_ARRAY_TASK_ID");
  if (!task || !*task)
    throw UsageError("--shards " + std::to_string(shards) + ": give --shard I, or run as a Slurm array task "
                     "(SLURM_ARRAY_TASK_ID)");
  int shard = -1;
  const std::string text = task;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), shard);
  if (ec != std::errc() || ptr != text.data() + text.size())
    throw WorldError("SLURM_ARRAY_TASK_ID='" + text + "': expected a whole number");
  return shard;
}

void PrintMissing(const SweepResultsReport& r) {
  if (r.missing.empty()) return;
  std::string ids;
  for (std::size_t i = 0; i < r.missing.size() && i < 20; ++i) ids += (i ? ", " : "") + std::to_string(r.missing[i]);
  if (r.missing.size() > 20) ids += ", ...";
  std::fprintf(stderr, "formation sweep: warning: %zu of %zu runs are missing (ids %s)\n", r.missing.size(), r.total,
               ids.c_str());
}

int Merge(const SweepCommandOptions& o) {
  if (!o.sweep_file.empty()) throw UsageError("give a sweep file or --merge DIR..., not both");
  SweepResultsReport r;
  {
    Writing writing;
    r = MergeSweepResults(o.merge, o.out_dir);
  }
  if (g_signal) {
    std::fprintf(stderr, "formation sweep: interrupted: the merge into %s was finished first\n", o.out_dir.c_str());
    return 128 + g_signal;
  }
  if (!o.quiet)
    std::printf("merged %zu of %zu runs from %zu folders, %zu passed -> %s/results.csv, %s/summary.md\n", r.present,
                r.total, o.merge.size(), r.passed, o.out_dir.c_str(), o.out_dir.c_str());
  PrintMissing(r);
  return 0;
}

int EmitSlurm(const SweepSpec& sweep, const SweepCommandOptions& o) {
  SlurmOptions s;
  std::error_code ec;
  s.formation = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("cannot find the formation program's path: " + ec.message());
  s.sweep_file = fs::absolute(o.sweep_file).lexically_normal().string();
  s.out_dir = fs::absolute(o.out_dir).lexically_normal().string();
  if (s.out_dir.size() > 1 && s.out_dir.back() == '/') s.out_dir.pop_back();
  s.shards = o.shards.value_or(static_cast<int>(std::min<std::size_t>(sweep.num_runs(), 8)));
  if (s.shards < 1 || static_cast<std::size_t>(s.shards) > sweep.num_runs())
    throw UsageError("--shards " + std::to_string(s.shards) + ": expected 1 to " + std::to_string(sweep.num_runs()) +
                     " (the sweep's runs)");
  s.cpus_per_task = o.cpus_per_task;
  s.time_limit = o.time_limit;
  s.partition = o.partition;
  s.keep_logs = o.keep_logs;
  std::string script;
  {
    Writing writing;
    script = WriteSlurmScripts(sweep, s);
  }
  if (g_signal) {
    std::fprintf(stderr, "formation sweep: interrupted: %s was written first\n", script.c_str());
    return 128 + g_signal;
  }
  std::printf("wrote %s and %s/merge.sbatch: %d array tasks for %zu runs. Submit with\n"
              "  jid=$(sbatch --parsable %s) && sbatch --dependency=afterany:$jid %s\n",
              script.c_str(), s.out_dir.c_str(), s.shards, sweep.num_runs(), ShellQuote(script).c_str(),
              ShellQuote(s.out_dir + "/merge.sbatch").c_str());
  return 0;
}

int Run(const SweepCommandOptions& o) {
  if (o.sweep_file.empty()) throw UsageError("name a sweep file (or --merge DIR... --out DIR)");
  // --dry-run checks the base world's plugins as a run would (found, allowed) but loads none.
  const SweepSpec sweep = LoadSweepFile(o.sweep_file, LoadOptions{.allow_large = o.allow_large,
                                                                  .allow_plugins = o.allow_plugins,
                                                                  .check_plugins_only = o.dry_run,
                                                                  .allow_folders = o.allow_folders});
  if (sweep.num_runs() > kLargeSweepRuns)
    std::fprintf(stderr, "formation sweep: note: %s: a large sweep (--allow-large): %s\n", o.sweep_file.c_str(),
                 WorkText(sweep).c_str());
  // What every run of it writes, in all (with --keep-logs, their folders).
  const std::uint64_t output = EstimateSweepOutput(sweep, o.keep_logs);
  const std::string output_text = "an estimated " + BytesText(output) + " for " + std::to_string(sweep.num_runs()) +
                                  " runs" + (o.keep_logs ? " with their logs (--keep-logs)" : "");
  if (output > kLargeOutputBytes && !o.allow_large)
    throw WorldError(o.sweep_file + ": a large output: " + output_text + ", more than " +
                     BytesText(kLargeOutputBytes) + "; use fewer runs" + (o.keep_logs ? " or no --keep-logs" : "") +
                     ", or pass --allow-large to write it anyway");
  if (output > kLargeOutputBytes)
    std::fprintf(stderr, "formation sweep: note: %s: a large output (--allow-large): %s\n", o.sweep_file.c_str(),
                 output_text.c_str());
  if (o.dry_run) {
    std::printf("%s: ok: %zu points x %d repetitions = %zu runs on %s (%s sampling); writes %s\n",
                o.sweep_file.c_str(), sweep.points.size(), sweep.repetitions, sweep.num_runs(), sweep.base.c_str(),
                sweep.sampling.c_str(), output_text.c_str());
    for (const SweepAxis& axis : sweep.axes) {
      std::printf("  %s:", axis.name.c_str());
      if (axis.continuous) std::printf(" uniform in [%g, %g]", axis.from, axis.to);
      else
        for (const std::string& label : axis.labels) std::printf(" %s;", label.c_str());
      std::printf("\n");
    }
    return 0;
  }
  if (o.out_dir.empty()) throw UsageError("--out DIR is required");
  if (o.emit_slurm) return EmitSlurm(sweep, o);

  SweepRunOptions run;
  run.out_dir = o.out_dir;
  run.jobs = o.jobs;
  run.keep_logs = o.keep_logs;
  run.progress = !o.quiet;
  run.shards = o.shards.value_or(1);
  if (run.shards < 1) throw UsageError("--shards: expected at least 1");
  if (o.shard && !o.shards) throw UsageError("--shard needs --shards N");
  run.shard = o.shard ? *o.shard : run.shards > 1 ? ShardFromEnvironment(run.shards) : 0;
  if (run.shard < 0 || run.shard >= run.shards)
    throw UsageError("shard " + std::to_string(run.shard) + ": expected 0 to " + std::to_string(run.shards - 1));
  run.stop = &g_stop;

  SweepRunReport report;
  {
    Writing writing;
    report = RunSweep(sweep, run);
  }
  for (const std::string& w : report.warnings) std::fprintf(stderr, "formation sweep: warning: %s\n", w.c_str());
  const std::string shard = run.shards > 1 ? " (shard " + std::to_string(run.shard) + " of " +
                                                 std::to_string(run.shards) + ")"
                                           : "";
  if (report.interrupted || g_signal) {
    std::fprintf(stderr,
                 "formation sweep: interrupted: %zu of %zu runs%s done; finished runs are kept in %s/runs/, run the "
                 "same command again to resume\n",
                 report.already_done + report.ran, report.selected, shard.c_str(), o.out_dir.c_str());
    return 128 + (g_signal ? static_cast<int>(g_signal) : SIGINT);
  }
  if (!o.quiet)
    std::printf("%zu runs%s done (%zu now, %zu found done), %zu failed, in %.1f s -> %s/results.csv, %s/summary.md\n",
                report.selected, shard.c_str(), report.ran, report.already_done, report.failed, report.wall_seconds,
                o.out_dir.c_str(), o.out_dir.c_str());
  return 0;
}

}  // namespace

CLI::App* AddSweepCommand(CLI::App& app, SweepCommandOptions& o) {
  CLI::App* sweep = app.add_subcommand(
      "sweep", "Run a parameter sweep over a world file in parallel; resumable; Slurm shards (docs/sweeps.md)");
  sweep->add_option("sweep", o.sweep_file, "Sweep file (YAML)");
  sweep->add_option("--out,-o", o.out_dir, "Output folder: runs/, results.csv, summary.md");
  sweep->add_option("--jobs,-j", o.jobs, "Parallel runs (default: every core this process may use)")
      ->check(CLI::NonNegativeNumber);
  sweep->add_option("--shard", o.shard, "Run only the runs whose id % shards == shard (default: SLURM_ARRAY_TASK_ID)");
  sweep->add_option("--shards", o.shards, "Number of shards");
  sweep->add_flag("--keep-logs", o.keep_logs, "Also write each run's log.csv, summary.json and world.yaml");
  sweep->add_flag("--quiet,-q", o.quiet, "No progress bar or closing line");
  sweep->add_flag("--dry-run", o.dry_run, "Validate the sweep file, print its points and exit");
  sweep->add_flag("--allow-large", o.allow_large,
                  "Accept more than " + std::to_string(kLargeSweepRuns) + " runs, or runs of more than " +
                      std::to_string(kLargeRunSteps) + " engine steps, or more than " + BytesText(kLargeOutputBytes) +
                      " of output in all (the work is printed)");
  AddAllowPluginsFlag(*sweep, o.allow_plugins);
  AddAllowFolderFlag(*sweep, o.allow_folders);
  sweep->add_option("--merge", o.merge, "Join these sweep folders (shards) into --out")->expected(1, -1);
  sweep->add_flag("--emit-slurm", o.emit_slurm, "Write DIR/sweep.sbatch (a job array, one shard per task) and DIR/merge.sbatch");
  sweep->add_option("--cpus-per-task", o.cpus_per_task, "With --emit-slurm: CPUs per array task")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sweep->add_option("--time", o.time_limit, "With --emit-slurm: sbatch --time of each task");
  sweep->add_option("--partition", o.partition, "With --emit-slurm: sbatch --partition");
  return sweep;
}

int SweepCommand(const SweepCommandOptions& options) {
  CatchStopSignals();
  try {
    if (!options.merge.empty()) {
      if (options.out_dir.empty()) throw UsageError("--merge needs --out DIR");
      return Merge(options);
    }
    return Run(options);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return kExitUsage;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "formation: error: out of memory: the sweep asks for more memory than this machine has\n");
    return kExitFailed;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return kExitFailed;
  }
}

}  // namespace formation
