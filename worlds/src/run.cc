#include "formation/worlds/run.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <memory>
#include <stdexcept>

#include "formation/core/format.h"
#include "formation/worlds/effective_world.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"

namespace formation {
namespace {

using Clock = std::chrono::steady_clock;

// Prints "t = 12.0 / 30.0 s (40 %)" on stderr at most twice a second, once
// the run has taken more than two seconds.
class ProgressLine final : public TickObserver {
 public:
  explicit ProgressLine(const Simulation& sim) : start_(Clock::now()), next_(start_ + std::chrono::seconds(2)),
                                                 total_(sim.world().duration) {}
  void Observe(const Simulation& sim) override {
    if ((sim.tick_index() & 255) != 0) return;
    const auto now = Clock::now();
    if (now < next_) return;
    next_ = now + std::chrono::milliseconds(500);
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double done = sim.time() / total_;
    const double left = done > 0.0 ? elapsed * (1.0 - done) / done : 0.0;
    std::fprintf(stderr, "\rrunning: t = %.1f / %.1f s (%3.0f %%), %.0f s left   ", sim.time(), total_, 100.0 * done,
                 left);
    shown_ = true;
  }
  bool ReadsTruth(const Simulation& /*sim*/) const override { return false; }
  ~ProgressLine() override {
    if (shown_) std::fprintf(stderr, "\n");
  }

 private:
  Clock::time_point start_, next_;
  double total_;
  bool shown_ = false;
};

}  // namespace

RunResult RunWorld(const WorldSpec& world, const RunOptions& options) {
  const auto start = Clock::now();
  Simulation sim(world);  // validates before anything is written
  if (options.prepare) options.prepare(sim);
  RunFolderWriter out(options.out_dir, options.after_step);

  RunResult result;
  CsvLogger logger(sim, out.Open("log.csv"), out.FinalPath("log.csv"));
  MetricsObserver metrics(sim);
  std::vector<TickObserver*> observers = {&logger, &metrics};
  observers.insert(observers.end(), options.observers.begin(), options.observers.end());
  std::unique_ptr<ProgressLine> progress;
  if (options.progress) {
    progress = std::make_unique<ProgressLine>(sim);
    observers.push_back(progress.get());
  }
  sim.Run(observers);
  progress.reset();
  logger.Flush();
  out.Close("log.csv");
  out.Write("log.schema.json", TableSchemaJson(LogColumns(sim)));
  result.summary = metrics.Summary(sim);
  out.Write("summary.json", result.summary.dump(2) + "\n");
  std::string comment = "The world of this run, as it ran: " + world.source + " with seed " +
                        std::to_string(world.seed) + " and duration " + FormatNumber(world.duration) +
                        ", every path absolute.\n`formation run` on this file repeats the run" +
                        (RerunFlags(world).empty() ? "" : " (given" + RerunFlags(world) + ")") + ".";
  if (!options.world_comment.empty()) comment += "\n" + options.world_comment;
  const std::string effective = EffectiveWorldText(world, comment);
  if (!effective.empty()) out.Write("world.yaml", effective);
  if (options.before_commit) options.before_commit(out);
  out.Commit();
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace formation
