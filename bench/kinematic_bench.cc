// Throughput of the kinematic pipeline (engine + sensor + controller) and the
// wall time of the paper's simulation 1 end to end. Results: BENCHMARKS.md.
#include <benchmark/benchmark.h>
#include <stdlib.h>  // mkdtemp

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "formation/worlds/run.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/scenes.h"
#include "formation/worlds/simulation.h"

namespace formation {
namespace {

bool AllFinite(const Simulation& sim) {
  for (int i = 0; i < sim.engine().num_bodies(); ++i) {
    const BodyState b = sim.engine().State(i);
    if (!std::isfinite(b.pose.x) || !std::isfinite(b.pose.y) || !std::isfinite(b.pose.theta)) return false;
  }
  return true;
}

// One iteration is one Simulation::Tick with no observers: sense, control,
// actuate, integrate for every robot. The run restarts (untimed) when it
// reaches the scene's duration, so the chain never drifts out of formation.
void BM_EngineSensorController(benchmark::State& state) {
  const int num_robots = static_cast<int>(state.range(0));
  const WorldSpec world = ChainScene(num_robots, /*duration=*/60.0);
  auto sim = std::make_unique<Simulation>(world);
  const std::vector<TickObserver*> no_observers;
  for (auto _ : state) {
    if (sim->tick_index() >= sim->steps_total()) {
      state.PauseTiming();
      sim = std::make_unique<Simulation>(world);
      state.ResumeTiming();
    }
    sim->Tick(no_observers);
  }
  if (!AllFinite(*sim)) state.SkipWithError("a robot's pose became non-finite");
  const auto ticks = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations() * num_robots);  // robot-steps
  state.counters["ticks_per_second"] = benchmark::Counter(ticks, benchmark::Counter::kIsRate);
  state.counters["robots"] = num_robots;
}
BENCHMARK(BM_EngineSensorController)->Arg(3)->Arg(1000)->Repetitions(5)->ReportAggregatesOnly(true);

// One iteration is the whole paper simulation 1 (30 s at 1 kHz, 30001 ticks):
// building the Simulation, the CSV log at 100 Hz into memory, the metrics and
// the summary.
void BM_PaperSim1EndToEnd(benchmark::State& state) {
  const WorldSpec world = PaperSim1Scene();
  std::size_t log_bytes = 0;
  for (auto _ : state) {
    Simulation sim(world);
    CsvLogger logger(sim);
    MetricsObserver metrics(sim);
    sim.Run({&logger, &metrics});
    nlohmann::json summary = metrics.Summary(sim);
    benchmark::DoNotOptimize(summary);
    log_bytes = logger.text().size();
  }
  state.counters["log_bytes"] = static_cast<double>(log_bytes);
}
BENCHMARK(BM_PaperSim1EndToEnd)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The same run through RunWorld: its run folder (log.csv, log.schema.json,
// summary.json) written as one unit, each file flushed to disk, no progress line.
void BM_PaperSim1RunWorldToFile(benchmark::State& state) {
  namespace fs = std::filesystem;
  std::string pattern = (fs::temp_directory_path() / "formation_bench_XXXXXX").string();
  if (!mkdtemp(pattern.data())) {
    state.SkipWithError("cannot create a temporary folder");
    return;
  }
  const WorldSpec world = PaperSim1Scene();
  RunOptions options;
  options.out_dir = pattern;
  options.progress = false;
  for (auto _ : state) {
    RunResult result = RunWorld(world, options);
    benchmark::DoNotOptimize(result);
  }
  std::error_code ec;
  state.counters["log_bytes"] = static_cast<double>(fs::file_size(fs::path(pattern) / "log.csv", ec));
  fs::remove_all(pattern, ec);
}
BENCHMARK(BM_PaperSim1RunWorldToFile)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace
}  // namespace formation

BENCHMARK_MAIN();
