// Sweeps: runs per minute of the shipped campaign
// (worlds/sweeps/noise_latency.yaml, 180 runs of 30 s) on one and on two
// worker threads, whose ratio is the parallel speed-up; and the cost of
// loading the campaign (parsing and validating every point). Results:
// BENCHMARKS.md, "Sweeps".
#include <benchmark/benchmark.h>
#include <stdlib.h>  // mkdtemp

#include <chrono>
#include <filesystem>
#include <string>

#include "formation/sweeps/sweep_file.h"
#include "formation/sweeps/sweep_runner.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

const char* kCampaign = FORMATION_SOURCE_DIR "/worlds/sweeps/noise_latency.yaml";

// One iteration is the whole campaign into a fresh folder (runs/, results.csv,
// summary.md), with state.range(0) worker threads. Wall time.
void BM_SweepCampaign(benchmark::State& state) {
  const int jobs = static_cast<int>(state.range(0));
  const SweepSpec sweep = LoadSweepFile(kCampaign);
  std::string pattern = (fs::temp_directory_path() / "formation_sweep_bench_XXXXXX").string();
  if (!mkdtemp(pattern.data())) {
    state.SkipWithError("cannot create a temporary folder");
    return;
  }
  const fs::path out = fs::path(pattern) / "out";
  double wall = 0.0;
  std::size_t failed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(out);
    state.ResumeTiming();
    SweepRunOptions options;
    options.out_dir = out.string();
    options.jobs = jobs;
    options.progress = false;
    const auto start = std::chrono::steady_clock::now();
    const SweepRunReport report = RunSweep(sweep, options);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (report.ran != sweep.num_runs()) state.SkipWithError("the campaign did not run completely");
    failed = report.failed;
  }
  fs::remove_all(pattern);
  const double runs = static_cast<double>(sweep.num_runs()) * static_cast<double>(state.iterations());
  state.counters["jobs"] = jobs;
  state.counters["runs"] = static_cast<double>(sweep.num_runs());
  state.counters["failed"] = static_cast<double>(failed);
  state.counters["runs_per_minute"] = wall > 0.0 ? 60.0 * runs / wall : 0.0;
}
BENCHMARK(BM_SweepCampaign)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// Loading the campaign: reading the sweep and base files, expanding the
// 36 points and parsing each point's world with the strict world parser.
void BM_SweepLoad(benchmark::State& state) {
  std::size_t points = 0;
  for (auto _ : state) {
    const SweepSpec sweep = LoadSweepFile(kCampaign);
    points = sweep.points.size();
    benchmark::DoNotOptimize(sweep.fingerprint);
  }
  state.counters["points"] = static_cast<double>(points);
}
BENCHMARK(BM_SweepLoad)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
}  // namespace formation

BENCHMARK_MAIN();
