#include "formation/worlds/run.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <memory>
#include <stdexcept>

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
  ~ProgressLine() override {
    if (shown_) std::fprintf(stderr, "\n");
  }

 private:
  Clock::time_point start_, next_;
  double total_;
  bool shown_ = false;
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

RunResult RunWorld(const WorldSpec& world, const RunOptions& options) {
  namespace fs = std::filesystem;
  const auto start = Clock::now();
  Simulation sim(world);  // validates before anything is written
  if (options.prepare) options.prepare(sim);

  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) throw std::runtime_error(options.out_dir + ": cannot create the output folder: " + ec.message());
  const std::string log_path = (fs::path(options.out_dir) / "log.csv").string();
  const std::string log_tmp = log_path + ".tmp";
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(log_tmp.c_str(), "wb"));
  if (!file) throw std::runtime_error(log_tmp + ": cannot open for writing");

  RunResult result;
  try {
    CsvLogger logger(sim, file.get());
    MetricsObserver metrics(sim);
    std::vector<TickObserver*> observers = {&logger, &metrics};
    observers.insert(observers.end(), options.observers.begin(), options.observers.end());
    std::unique_ptr<ProgressLine> progress;
    if (options.progress) {
      progress = std::make_unique<ProgressLine>(sim);
      observers.push_back(progress.get());
    }
    sim.Run(observers);
    logger.Flush();
    if (std::fflush(file.get()) != 0) throw std::runtime_error(log_tmp + ": write failed");
    file.reset();
    result.summary = metrics.Summary(sim);
    WriteFileAtomically((fs::path(options.out_dir) / "summary.json").string(), result.summary.dump(2) + "\n");
    // The world file beside its log, so the run can be re-rendered or re-read later.
    if (std::ifstream source{world.source, std::ios::binary}) {
      std::stringstream text;
      text << source.rdbuf();
      WriteFileAtomically((fs::path(options.out_dir) / "world.yaml").string(), text.str());
    }
    fs::rename(log_tmp, log_path);
  } catch (...) {
    file.reset();
    fs::remove(log_tmp, ec);
    throw;
  }
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace formation
