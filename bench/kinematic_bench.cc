// Throughput of the kinematic pipeline (engine + sensor + controller), its
// cost against a minimal loop that computes the same trajectories, and the
// wall time of the paper's simulation 1 end to end. Results: BENCHMARKS.md.
#include <benchmark/benchmark.h>
#include <stdlib.h>  // mkdtemp

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "formation/controllers/first_order_law.h"
#include "formation/core/geometry.h"
#include "formation/worlds/run.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/scenes.h"
#include "formation/worlds/simulation.h"
#include "interleave.h"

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

// ChainScene(n) written plainly, as one would without the testbed: each
// follower measures range, bearing and relative heading of the robot ahead
// from its point C, runs the first-order law (eqs. 17-18) on them, and every
// robot integrates its unicycle exactly over the step. No sensor queue, no
// virtual call, no check, no ground truth.
class MinimalChain {
 public:
  explicit MinimalChain(const WorldSpec& w) : dt_(w.time_step) {
    const FirstOrderGains& gains = w.links.at(0).controller.As<FirstOrderConfig>()->gains;
    lambda0_ = gains.lambda(0);
    lambda1_ = gains.lambda(1);
    rate_ = gains.adaptation_rate;
    for (const RobotSpec& r : w.robots)
      robots_.push_back({r.body.initial, r.d, r.body.limits.v_max, r.body.limits.w_max, 0.0, 0.0,
                         gains.gamma_bar0(0), gains.gamma_bar0(1), 0.0});
    robots_[0].cruise = std::get<ConstantVelocitySpec>(*w.robots[0].trajectory).v;
    for (std::size_t i = 1; i < robots_.size(); ++i) {
      robots_[i].l_d = w.links[i - 1].desired(0);
      robots_[i].psi_d = w.links[i - 1].desired(1);
    }
  }

  void Step() {
    const double t = static_cast<double>(steps_) * dt_;
    const double since = steps_ == 0 ? 0.0 : t - static_cast<double>(steps_ - 1) * dt_;
    commands_.resize(robots_.size());
    commands_[0] = {robots_[0].cruise, 0.0};  // the leader drives straight
    for (std::size_t i = 1; i < robots_.size(); ++i) {
      Robot& r = robots_[i];
      const Pose2& me = r.pose;
      const Pose2& ahead = robots_[i - 1].pose;
      // The ideal sensor, from C = P + d (cos th, sin th).
      const double dx = ahead.x - (me.x + r.d * std::cos(me.theta));
      const double dy = ahead.y - (me.y + r.d * std::sin(me.theta));
      const double range = std::hypot(dx, dy);
      const double bearing = WrapAngle(std::atan2(dy, dx) - me.theta);
      const double rel_heading = WrapAngle(ahead.theta - me.theta);
      // q = (l, psi), G and its inverse, eqs. (17)-(18).
      const double gamma1 = WrapAngle(bearing + std::numbers::pi);
      const double psi = WrapAngle(gamma1 - rel_heading);
      const double l = range, c = std::cos(gamma1), s = std::sin(gamma1);
      const double e0 = l - r.l_d, e1 = WrapAngle(psi - r.psi_d);
      const double a0 = lambda0_ * e0, a1 = lambda1_ * e1;
      const double v = -(c * a0 + (-l * s) * a1) - r.gamma0;
      const double w = -((s / r.d) * a0 + (l * c / r.d) * a1) - r.gamma1;
      r.gamma0 += rate_ * since * (c * e0 + (-s / l) * e1);
      r.gamma1 += rate_ * since * (r.d * s * e0 + (r.d * c / l) * e1);
      commands_[i] = {std::clamp(v, -r.v_max, r.v_max), std::clamp(w, -r.w_max, r.w_max)};
    }
    for (std::size_t i = 0; i < robots_.size(); ++i) robots_[i].pose = Unicycle(robots_[i].pose, commands_[i]);
    ++steps_;
  }

  const Pose2& pose(int i) const { return robots_[i].pose; }

 private:
  struct Robot {
    Pose2 pose;
    double d, v_max, w_max, l_d, psi_d, gamma0, gamma1, cruise;
  };
  // The exact arc over one step (its second-order series for tiny turns).
  Pose2 Unicycle(const Pose2& p, const Odometry& u) const {
    const double turn = u.w * dt_;
    double along = u.v * dt_ * (1.0 - turn * turn / 6.0), across = u.v * dt_ * turn / 2.0;
    if (std::abs(turn) >= 1e-6) {
      const double half = std::sin(0.5 * turn);
      along = u.v / u.w * std::sin(turn);
      across = u.v / u.w * 2.0 * half * half;
    }
    const double c = std::cos(p.theta), s = std::sin(p.theta);
    return {p.x + c * along - s * across, p.y + s * along + c * across, WrapAngle(p.theta + turn)};
  }

  double dt_, lambda0_ = 0.0, lambda1_ = 0.0, rate_ = 0.0;
  long long steps_ = 0;
  std::vector<Robot> robots_;
  std::vector<Odometry> commands_;
};

// The project's tick (Simulation::Tick with no observers, as above) against
// MinimalChain on the same scene, interleaved in blocks of ~20 000 robot
// steps: tick_over_minimal is the median over blocks of the tick's time /
// the minimal loop's (_total: of the totals), and max_position_difference_m
// the largest distance between the two runs' robots at the end (the same
// trajectories: the same arithmetic, to rounding; over 1 nm is an error).
void BM_TickOverMinimalLoop(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int block = std::max(10, 20000 / n);
  const WorldSpec world = ChainScene(n, /*duration=*/60.0);  // ticking past the duration is fine
  Simulation sim(world);
  MinimalChain minimal(world);
  const std::vector<TickObserver*> no_observers;
  const bench::Interleaved t = bench::Interleave(state, block, [&] { sim.Tick(no_observers); }, [&] { minimal.Step(); });
  double difference = 0.0;
  for (int i = 0; i < n; ++i) {
    const Pose2 a = sim.engine().State(i).pose, b = minimal.pose(i);
    difference = std::max(difference, std::hypot(a.x - b.x, a.y - b.y));
  }
  if (!AllFinite(sim) || !std::isfinite(difference)) state.SkipWithError("a robot's pose became non-finite");
  if (difference > 1e-9) state.SkipWithError("the tick and the minimal loop computed different trajectories");
  bench::SetInterleaved(state, t, block, n, "tick_over_minimal", "tick", "minimal");
  state.counters["max_position_difference_m"] = difference;
}
BENCHMARK(BM_TickOverMinimalLoop)
    ->Arg(3)->Arg(1000)
    ->UseManualTime()->MinTime(2.0)->Repetitions(5)->ReportAggregatesOnly(true);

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
