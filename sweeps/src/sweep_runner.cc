#include "formation/sweeps/sweep_runner.h"

#include <sched.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "formation/sweeps/criteria.h"
#include "formation/sweeps/sweep_results.h"
#include "formation/core/format.h"
#include "formation/worlds/build_info.h"
#include "formation/worlds/effective_world.h"
#include "formation/worlds/output_budget.h"
#include "formation/worlds/run_folder.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"
#include "internal/files.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

// A finite number, or null (JSON has no infinity or NaN).
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// The laws of a world's links, "type/variant", distinct, in link order.
std::string LawOf(const WorldSpec& world) {
  std::vector<std::string> laws;
  for (const LinkSpec& link : world.links) {
    const std::string variant = link.controller.variant();
    const std::string law = link.controller.type() + (variant.empty() ? "" : "/" + variant);
    if (std::find(laws.begin(), laws.end(), law) == laws.end()) laws.push_back(law);
  }
  if (laws.empty()) return "none";
  std::string s;
  for (const std::string& law : laws) s += (s.empty() ? "" : " + ") + law;
  return s;
}

// The largest |final error| over the links: distances (l, l13, l23) and bearings (psi).
void FinalErrors(const Json& links, double& distance, double& bearing) {
  distance = bearing = -1.0;
  bool finite = true;
  for (const auto& link : links) {
    for (const auto& [name, e] : link["errors"].items()) {
      if (!e["final"].is_number()) {
        finite = false;
        continue;
      }
      const double v = std::abs(e["final"].get<double>());
      if (!std::isfinite(v)) finite = false;
      if (name == "psi") bearing = std::max(bearing, v);
      else distance = std::max(distance, v);
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!finite) distance = bearing = nan;
  if (distance < 0.0) distance = nan;
  if (bearing < 0.0) bearing = nan;
}

// Shows done/total, failures and the time left on stderr: a bar redrawn in
// place on a terminal, a line per tenth of the work (or per half minute)
// elsewhere, such as a Slurm output file.
class ProgressBar {
 public:
  ProgressBar(bool enabled, std::size_t selected, std::size_t done)
      : enabled_(enabled), tty_(::isatty(STDERR_FILENO) == 1), selected_(selected), start_done_(done),
        start_(Clock::now()), last_line_(start_) {}

  void Update(std::size_t done, std::size_t failed, bool final = false) {
    if (!enabled_ || selected_ == 0) return;
    const auto now = Clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const std::size_t ran = done - start_done_;
    const double left = ran > 0 ? elapsed / static_cast<double>(ran) * static_cast<double>(selected_ - done) : -1.0;
    const int tenth = static_cast<int>(10 * done / selected_);
    if (tty_) {
      if (!final && now - last_draw_ < std::chrono::milliseconds(200)) return;
      last_draw_ = now;
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(kWidth * done / selected_);
      std::string bar(static_cast<std::size_t>(filled), '#');
      bar.append(static_cast<std::size_t>(kWidth - filled), '.');
      std::fprintf(stderr, "\r[%s] %zu/%zu runs, %zu failed, %s left   ", bar.c_str(), done, selected_, failed,
                   Duration(final ? 0.0 : left).c_str());
      if (final) std::fprintf(stderr, "\n");
    } else {
      if (final ? done == last_done_ : tenth == last_tenth_ && now - last_line_ < std::chrono::seconds(30)) return;
      last_tenth_ = tenth;
      last_done_ = done;
      last_line_ = now;
      std::fprintf(stderr, "sweep: %zu/%zu runs, %zu failed, %s left\n", done, selected_, failed,
                   Duration(final ? 0.0 : left).c_str());
    }
    std::fflush(stderr);
  }

 private:
  static std::string Duration(double s) {
    if (s < 0.0) return "--:--";
    const long long t = std::llround(s);
    char buffer[32];
    if (t >= 3600) std::snprintf(buffer, sizeof buffer, "%lld:%02lld:%02lld", t / 3600, t / 60 % 60, t % 60);
    else std::snprintf(buffer, sizeof buffer, "%lld:%02lld", t / 60, t % 60);
    return buffer;
  }

  bool enabled_, tty_;
  std::size_t selected_, start_done_;
  Clock::time_point start_, last_line_, last_draw_{};
  int last_tenth_ = -1;
  std::size_t last_done_ = static_cast<std::size_t>(-1);
};

}  // namespace

int AvailableCores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? static_cast<int>(n) : 1;
}

Json SweepMetadata(const SweepSpec& sweep) {
  std::error_code ec;
  auto absolute = [&](const std::string& p) {
    const fs::path a = fs::weakly_canonical(fs::absolute(p), ec);
    return ec ? p : a.string();
  };
  Json axes = Json::array();
  for (const SweepAxis& axis : sweep.axes) {
    Json a;
    a["name"] = axis.name;
    Json paths = Json::array();
    for (const DocPath& p : axis.paths) paths.push_back(p.text);
    a["paths"] = paths;
    if (axis.continuous) a["range"] = {{"from", axis.from}, {"to", axis.to}};
    else a["labels"] = axis.labels;
    axes.push_back(a);
  }
  Json criteria;
  criteria["after"] = sweep.criteria.after;
  criteria["band"] = Json::object();
  for (const auto& [name, bound] : sweep.criteria.band) criteria["band"][name] = bound;
  criteria["max_error"] = Number(sweep.criteria.max_error);
  criteria["min_separation"] = sweep.criteria.min_separation;
  Json meta;
  meta["format"] = "formation-sweep/1";
  meta["fingerprint"] = sweep.fingerprint;
  meta["name"] = sweep.name;
  meta["description"] = sweep.description;
  meta["sweep_file"] = absolute(sweep.source);
  meta["base"] = absolute(sweep.base);
  meta["seed"] = std::to_string(sweep.seed);  // a string: JSON readers that use doubles would lose bits
  meta["sampling"] = sweep.sampling;
  meta["points"] = sweep.points.size();
  meta["repetitions"] = sweep.repetitions;
  meta["runs"] = sweep.num_runs();
  meta["axes"] = axes;
  meta["criteria"] = criteria;
  meta["build"] = Json::parse(BuildJson().dump());
  return meta;
}

Json RunOne(const SweepSpec& sweep, std::size_t id, const RunOneOptions& options) {
  const auto start = Clock::now();
  const SweepRunKey key = RunKeyOf(sweep, id);
  const SweepPoint& point = sweep.points[key.point];
  WorldSpec world = point.world;
  world.seed = key.seed;

  Simulation sim(world);
  MetricsObserver metrics(sim);
  CriteriaObserver criteria(sim, sweep.criteria);
  std::vector<TickObserver*> observers = {&metrics, &criteria};

  // With logs: the run's folder, written as one unit (nothing of it when stopped).
  std::unique_ptr<RunFolderWriter> folder;
  std::unique_ptr<CsvLogger> logger;
  if (!options.logs_dir.empty()) {
    folder = std::make_unique<RunFolderWriter>(options.logs_dir);
    logger = std::make_unique<CsvLogger>(sim, folder->Open("log.csv"), folder->FinalPath("log.csv"));
    observers.push_back(logger.get());
  }

  const long long steps = sim.steps_total();
  for (long long k = 0; k < steps; ++k) {
    if ((k & 1023) == 0 && options.stop && options.stop->load(std::memory_order_relaxed)) return nullptr;
    sim.Tick(observers);
    if (criteria.diverged() || sim.outcome().stopped()) break;  // nothing more to learn
  }
  if (!criteria.diverged() && !sim.outcome().stopped()) sim.Tick(observers, /*last=*/true);

  const nlohmann::json summary = metrics.Summary(sim);
  RunVerdict verdict = criteria.Verdict();
  const std::string status = summary["status"].get<std::string>();
  // The run itself stopped (a non-finite state, the world's max_error, a robot
  // tipped over) or never sensed: a failure, unless the criteria found one first.
  if (verdict.failure != "diverged" && (status == "diverged" || status == "tipped_over")) {
    verdict.pass = false;
    verdict.failure = status;
    verdict.detail = summary["detail"].get<std::string>() + " at t = " + FormatNumber(sim.outcome().t) + " s";
    verdict.failure_time = sim.outcome().t;
  } else if (verdict.pass && status == "never_sensed") {
    verdict.pass = false;
    verdict.failure = status;
    verdict.detail = summary["detail"].get<std::string>();
  }
  Json record;
  record["sweep"] = sweep.fingerprint;
  record["id"] = id;
  record["point"] = key.point;
  record["repetition"] = key.repetition;
  record["seed"] = std::to_string(key.seed);  // a string: JSON readers that use doubles would lose bits
  Json values = Json::object();
  for (std::size_t a = 0; a < sweep.axes.size(); ++a) values[sweep.axes[a].name] = point.labels[a];
  record["values"] = values;
  record["controllers"] = LawOf(world);
  record["status"] = status;
  record["pass"] = verdict.pass;
  record["failure"] = verdict.failure;
  record["detail"] = verdict.detail;
  record["failure_time"] = Number(verdict.failure_time);
  // null: still outside a band at the end (or no band in the criteria)
  record["band_settling_time"] = Number(verdict.band_settling_time);
  const Json links = Json::parse(summary["links"].dump());
  // The links' settling, as in summary.json: the latest link's, null when one has not settled.
  Json settling = 0.0;
  for (const auto& link : links)
    if (!link["settling_time"].is_number()) settling = nullptr;
    else if (settling.is_number()) settling = std::max(settling.get<double>(), link["settling_time"].get<double>());
  record["settling_time"] = links.empty() ? Json(nullptr) : settling;
  double distance = 0.0, bearing = 0.0;
  FinalErrors(links, distance, bearing);
  record["final_distance_error"] = Number(distance);
  record["final_bearing_error"] = Number(bearing);
  record["min_separation"] = Number(verdict.min_separation);
  Json max_after = Json::object();
  for (const auto& [name, v] : verdict.max_error_after) max_after[name] = Number(v);
  record["max_error_after"] = max_after;
  record["simulated"] = sim.time();
  record["links"] = links;
  if (summary.contains("engine_channels"))  // a physics engine's wheel slip, applied forces, ...
    record["engine_channels"] = Json::parse(summary["engine_channels"].dump());

  if (folder) {
    logger->Flush();
    folder->Close("log.csv");
    folder->Write("log.schema.json", TableSchemaJson(LogColumns(sim)));
    nlohmann::json run_summary = summary;
    run_summary["sweep_run"] = nlohmann::json::parse(record.dump());
    folder->Write("summary.json", run_summary.dump(2) + "\n");
    folder->Write("world.yaml", EffectiveWorldText(world, "A run of the sweep " + sweep.source + " on " + sweep.base +
                                                               " (run " + std::to_string(id) + ", point " +
                                                               std::to_string(key.point) + ", repetition " +
                                                               std::to_string(key.repetition) + ").\n" +
                                                               "`formation run` on this file repeats the run."));
    folder->Commit();
  }
  record["wall_seconds"] = std::chrono::duration<double>(Clock::now() - start).count();
  return record;
}

std::uint64_t EstimateSweepOutput(const SweepSpec& sweep, bool keep_logs) {
  std::uint64_t total = 0;
  for (const SweepPoint& point : sweep.points) {
    std::uint64_t run = kSweepRunBytes + point.world.links.size() * kSummaryLinkBytes;
    if (keep_logs) run = SaturatingAdd(run, EstimateRunOutput(Simulation(point.world)).total());
    total = SaturatingAdd(total, SaturatingMul(run, static_cast<std::uint64_t>(sweep.repetitions)));
  }
  return total;
}

SweepRunReport RunSweep(const SweepSpec& sweep, const SweepRunOptions& options) {
  const auto start = Clock::now();
  if (options.shards < 1 || options.shard < 0 || options.shard >= options.shards)
    throw std::invalid_argument("shard " + std::to_string(options.shard) + " of " + std::to_string(options.shards) +
                                ": expected 0 <= shard < shards");
  const fs::path dir(options.out_dir);
  std::error_code ec;
  // Real folders, never links: a resume writes into runs/ and replaces run folders in logs/.
  internal::RealSubfolder(options.out_dir, "runs");
  if (options.keep_logs) internal::RealSubfolder(options.out_dir, "logs");
  const internal::SweepFolderWriter writer(options.out_dir);

  // The folder's sweep: this one, or refuse.
  const Json meta = SweepMetadata(sweep);
  std::vector<std::string> warnings;
  if (fs::exists(dir / "sweep.json")) {
    const Json existing = internal::ReadSweepMetadata(options.out_dir);
    if (existing["fingerprint"] != sweep.fingerprint)
      throw WorldError(options.out_dir + ": holds the results of another sweep (" +
                       existing.value("name", std::string("?")) + ", fingerprint " +
                       existing["fingerprint"].get<std::string>() + "; this sweep: " + sweep.fingerprint +
                       "); choose another --out");
    // A resume by another build: said on stderr by the caller, and kept in sweep.json.
    if (!SameBuild(nlohmann::json::parse(existing.value("build", Json()).dump()))) {
      Json updated = existing;
      Json& resumed = updated["resumed_by"];
      if (!resumed.is_array()) resumed = Json::array();
      const Json build = Json::parse(BuildJson().dump());
      if (std::find(resumed.begin(), resumed.end(), build) == resumed.end()) resumed.push_back(build);
      internal::WriteFileAtomic((dir / "sweep.json").string(), updated.dump(2) + "\n");
      warnings.push_back(options.out_dir + " was started by " +
                         (existing.contains("build") ? BuildText(BuildFromJson(nlohmann::json::parse(existing["build"].dump())))
                                                     : std::string("a build that recorded no version")) +
                         "; it is resumed by " + BuildText() + ": its runs come from more than one build");
    }
  } else {
    internal::WriteFileAtomic((dir / "sweep.json").string(), meta.dump(2) + "\n");
  }

  SweepRunReport report;
  report.warnings = warnings;
  report.total = sweep.num_runs();
  const auto shards = static_cast<std::size_t>(options.shards), shard = static_cast<std::size_t>(options.shard);
  // Temporary files a killed run of this shard left behind (the writer above
  // removed every one when no other process was writing the folder).
  for (const fs::directory_entry& entry : fs::directory_iterator(dir / "runs")) {
    const std::string name = entry.path().filename().string();
    if (!internal::IsTemporaryOf(name, "")) continue;
    std::size_t id = 0;  // too many digits for an id: not a file of ours
    if (std::from_chars(name.data(), name.data() + name.find('.'), id).ec != std::errc()) continue;
    if (id % shards == shard) fs::remove(entry.path(), ec);
  }
  const auto done = internal::ReadRunRecords(options.out_dir, sweep.fingerprint);
  std::vector<std::size_t> pending;
  std::size_t failed_before = 0;
  for (std::size_t id = shard; id < report.total; id += shards) {
    ++report.selected;
    auto it = done.find(id);
    if (it == done.end()) {
      pending.push_back(id);
    } else {
      ++report.already_done;
      if (!it->second.value("pass", false)) ++failed_before;
    }
  }

  // Set on a stop request (polled from options.stop) or a failed run.
  std::atomic<bool> halt{options.stop && options.stop->load()};
  std::atomic<std::size_t> next{0}, finished{0}, failed_now{0};
  std::atomic<int> active{0};
  std::mutex mutex;
  std::condition_variable wake;
  std::string first_error;
  const int jobs = std::max(1, std::min<int>(options.jobs > 0 ? options.jobs : AvailableCores(),
                                             static_cast<int>(std::max<std::size_t>(1, pending.size()))));
  auto worker = [&] {
    for (;;) {
      if (halt.load() || (options.stop && options.stop->load())) break;
      const std::size_t i = next.fetch_add(1);
      if (i >= pending.size()) break;
      const std::size_t id = pending[i];
      try {
        RunOneOptions run_options;
        run_options.stop = &halt;
        if (options.keep_logs) run_options.logs_dir = (dir / "logs" / std::to_string(id)).string();
        const Json record = RunOne(sweep, id, run_options);
        if (record.is_null()) break;  // stopped
        internal::WriteFileAtomic(internal::RunRecordPath(options.out_dir, id), record.dump(1) + "\n");
        if (!record["pass"].get<bool>()) ++failed_now;
        ++finished;
      } catch (const std::exception& e) {
        const SweepRunKey key = RunKeyOf(sweep, id);
        std::lock_guard<std::mutex> lock(mutex);
        if (first_error.empty())
          first_error = "run " + std::to_string(id) + " (point " + std::to_string(key.point) + ", repetition " +
                        std::to_string(key.repetition) + "): " + e.what();
        halt = true;
      }
      wake.notify_all();
    }
    --active;
    wake.notify_all();
  };

  ProgressBar progress(options.progress, report.selected, report.already_done);
  progress.Update(report.already_done, failed_before);
  std::vector<std::thread> threads;
  active = static_cast<int>(pending.empty() ? 0 : jobs);
  if (!pending.empty())
    for (int t = 0; t < jobs; ++t) threads.emplace_back(worker);
  {
    std::unique_lock<std::mutex> lock(mutex);
    while (active.load() > 0) {
      wake.wait_for(lock, std::chrono::milliseconds(100));
      if (options.stop && options.stop->load()) halt = true;
      lock.unlock();
      progress.Update(report.already_done + finished.load(), failed_before + failed_now.load());
      lock.lock();
    }
  }
  for (std::thread& t : threads) t.join();
  if (!first_error.empty()) throw std::runtime_error(first_error);

  report.ran = finished.load();
  report.failed = failed_before + failed_now.load();
  report.interrupted = report.already_done + report.ran < report.selected;
  progress.Update(report.already_done + report.ran, report.failed, /*final=*/true);
  if (!report.interrupted) WriteSweepResults(options.out_dir);
  report.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

}  // namespace formation
