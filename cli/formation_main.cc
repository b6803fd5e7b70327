// formation: the testbed's command line.
//   formation run WORLD --out DIR [--seed N] [--duration S] [--threads N] [--allow-large]
//                 [--allow-plugins] [--allow-folder DIR]...
//   formation check WORLD [--allow-large] [--allow-plugins] [--allow-folder DIR]...
//   formation reproduce [--out DIR] [--report FILE] [--jobs N] [--regions DIR] [--images DIR] [--no-regions]
//   formation sweep SWEEP --out DIR (see cli/sweep_command.h)
//   formation render DIR (see cli/render_command.h)
//   formation export DIR --mcap (see cli/export_command.h)
//   formation --version
// Exit codes: cli/exit_codes.h.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>
#include <optional>

#include "exit_codes.h"
#include "formation/core/format.h"
#include "formation/render/plots.h"
#include "formation/robots/shipped.h"
#include "formation/sweeps/regions.h"
#include "formation/worlds/build_info.h"
#include "formation/worlds/bullet_world.h"
#include "formation/worlds/output_budget.h"
#include "formation/worlds/reproduction.h"
#include "formation/worlds/run.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"
#include "export_command.h"
#include "render_command.h"
#include "sweep_command.h"
#include "trust_flags.h"

namespace formation {
namespace {

// A run beyond the large-run limit, allowed by --allow-large: say how large.
void NoteLargeRun(const std::string& world_path, const WorldSpec& world) {
  if (RunSteps(world) > kLargeRunSteps)
    std::fprintf(stderr, "formation: note: %s: a large run (--allow-large): %s\n", world_path.c_str(),
                 WorkText(world).c_str());
}

// What `run` will write, --render and --mcap included (the world's `render:`
// settings as `formation run --render` applies them).
OutputEstimate RunOutputEstimate(const Simulation& sim, bool render, const RenderOptions& r, bool mcap) {
  const RenderSettings& w = sim.world().render;
  OutputExtras extras;
  extras.render = render;
  extras.video = w.video.value_or(r.video);
  extras.width = w.width.value_or(r.width);
  extras.height = w.height.value_or(r.height);
  extras.fps = w.fps.value_or(r.fps);
  extras.speed = w.speed.value_or(r.speed);
  extras.pictures = 2 * (1 + static_cast<int>(w.snapshots.size() + r.snapshot_times.size()));
  extras.plot_formats = 1 + static_cast<int>(std::count(r.plot_format.begin(), r.plot_format.end(), ','));
  extras.mcap = mcap;
  return EstimateRunOutput(sim, extras);
}

// Refuses an output beyond the budget unless --allow-large; with it, says how large.
void CheckRunOutput(const std::string& world_path, const OutputEstimate& estimate, bool allow_large) {
  CheckOutputBudget(estimate, allow_large, world_path + ": ");
  if (estimate.total() > kLargeOutputBytes)
    std::fprintf(stderr, "formation: note: %s: a large output (--allow-large): an estimated %s\n", world_path.c_str(),
                 OutputText(estimate).c_str());
}

std::uint64_t ParseSeed(const std::string& text) {
  std::uint64_t seed = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), seed);
  if (text.empty() || ec != std::errc() || ptr != text.data() + text.size())
    throw UsageError("--seed " + text + ": expected a whole number from 0 to 18446744073709551615");
  return seed;
}

std::string Fixed3(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f", v);
  return buffer;
}

std::string Number3(const nlohmann::json& v) {
  if (!v.is_number()) return "not finite";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v.get<double>());
  return buffer;
}

// One line per switch and per refused entry of a link that avoids obstacles
// ("    4.331 s: to leader_obstacle (trigger_range: obstacle seen at ...)"),
// in time order, at most 10 of them.
void PrintSwitches(const nlohmann::json& link) {
  std::vector<std::pair<double, std::string>> lines;
  for (const char* list : {"switches", "refusals"}) {
    if (!link.contains(list)) continue;
    const bool refused = std::string_view(list) == "refusals";
    for (const auto& e : link[list]) {
      const std::string cause = e["cause"].get<std::string>();
      std::string reason = e["reason"].get<std::string>();
      if (reason.starts_with(cause + ": ")) reason.erase(0, cause.size() + 2);
      lines.emplace_back(e["t"].get<double>(), Fixed3(e["t"].get<double>()) + " s: " +
                                                    (refused ? "not entered " : "to ") + e["to"].get<std::string>() +
                                                    " (" + cause + ": " + reason + ")");
    }
  }
  std::stable_sort(lines.begin(), lines.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  constexpr std::size_t kShown = 10;
  for (std::size_t k = 0; k < lines.size() && k < kShown; ++k) std::printf("    %s\n", lines[k].second.c_str());
  if (lines.size() > kShown) std::printf("    ... %zu more (summary.json)\n", lines.size() - kShown);
}

int RunCommand(const std::string& world_path, const std::string& out_dir, const std::optional<std::string>& seed_text,
               std::optional<double> duration, int threads, bool quiet, bool render, RenderOptions render_options,
               bool mcap, const LoadOptions& load) {
  std::optional<std::uint64_t> seed;
  if (seed_text) seed = ParseSeed(*seed_text);
  if (duration && !(std::isfinite(*duration) && *duration > 0.0))
    throw UsageError("--duration " + FormatNumber(*duration) + ": expected a finite value > 0 (s)");
  LoadOptions file_load = load;
  if (duration) file_load.allow_large = true;  // the run's length is --duration's, checked below
  WorldSpec world = LoadWorldFile(world_path, file_load);
  if (seed) world.seed = *seed;
  if (duration) SetDuration(world, *duration, load);
  world.threads = threads;
  if (threads > 1 && world.engine != "bullet")
    std::fprintf(stderr, "formation: note: %s: --threads %d: the %s engine steps on one thread\n", world_path.c_str(),
                 threads, world.engine.c_str());
  NoteLargeRun(world_path, world);
  RunOptions options;
  options.out_dir = out_dir;
  options.progress = !quiet;
  options.prepare = [&](Simulation& sim) {  // before anything is written
    CheckRunOutput(world_path, RunOutputEstimate(sim, render, render_options, mcap), load.allow_large);
  };
  // Pictures, video and plots, and the MCAP file for Foxglove, made from the
  // log just written: files of the run's folder like the log, in place with it or not at all.
  std::optional<render::ReplayResult> rendered;
  std::optional<render::McapExportResult> exported;
  ExportOptions export_options;
  export_options.mcap = true;
  export_options.quiet = quiet;
  render_options.quiet = quiet;
  render_options.allow_folders = world.read_roots;  // what the run read, it draws
  render_options.allow_large = load.allow_large;  // checked with the run's estimate above
  export_options.allow_folders = world.read_roots;
  if (render || mcap)
    options.before_commit = [&](RunFolderWriter& out) {
      if (render) rendered = RenderInto(out.staging_dir(), out, render_options);
      if (mcap) exported = ExportInto(out.staging_dir(), out, export_options);
    };
  const RunResult result = RunWorld(world, options);
  const nlohmann::json& summary = result.summary;
  const std::string status = summary["status"].get<std::string>();
  const double simulated = summary["duration"].get<double>();
  const bool stopped = status == "diverged" || status == "tipped_over";
  std::string ending;  // what went wrong, if anything
  if (stopped)
    ending = std::string(status == "diverged" ? "diverged" : "stopped, a robot tipped over") + " at t = " +
             Fixed3(summary["stopped_at"].get<double>()) + " s: " + summary["detail"].get<std::string>();
  else if (status == "never_sensed")
    ending = "never sensed: " + summary["detail"].get<std::string>();
  if (!quiet) {
    if (!ending.empty()) std::printf("%s: %s\n", world_path.c_str(), ending.c_str());
    std::printf("%s: %.1f of %.1f s simulated in %.3f s of wall time -> %s/ (log.csv, summary.json, world.yaml)\n",
                world_path.c_str(), simulated, world.duration, result.wall_seconds, out_dir.c_str());
    for (const auto& link : summary["links"]) {
      const std::string variant = link["variant"].get<std::string>();
      std::printf("  %s (%s, %s%s): %s; final errors", link["follower"].get<std::string>().c_str(),
                  link["model"].get<std::string>().c_str(), link["controller"].get<std::string>().c_str(),
                  variant.empty() ? "" : ("/" + variant).c_str(), SettlingText(link).c_str());
      const char* sep = " ";
      for (const auto& [name, e] : link["errors"].items()) {
        std::printf("%s%s %s", sep, name.c_str(), Number3(e["final"]).c_str());
        sep = ", ";
      }
      std::printf("\n");
      PrintSwitches(link);
    }
    std::fflush(stdout);
  }
  int code = kExitOk;
  if (stopped) code = kExitDiverged;
  else if (status == "never_sensed") code = kExitNeverSensed;
  if (quiet && code != kExitOk)
    std::fprintf(stderr, "formation: %s: %s (outputs in %s/)\n", world_path.c_str(), ending.c_str(), out_dir.c_str());
  if (rendered) PrintRendered(out_dir, *rendered, quiet);
  if (exported) PrintExported(out_dir, *exported, quiet);
  return code;
}

// "run", "check", ...: the subcommands' names, for the unknown-command message.
std::string Commands(const CLI::App& app) {
  std::string names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return names;
}

bool IsCommand(const CLI::App& app, const std::string& name) {
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    if (sub->get_name() == name) return true;
  return false;
}

}  // namespace
}  // namespace formation

int main(int argc, char** argv) {
  using namespace formation;
  RegisterBulletEngine();
  CLI::App app{"formation: a testbed for leader-follower formation control of differential-drive robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", BuildText(), "Print the version, the git commit and the build type, and exit");
  app.footer("Exit codes: 0 done; 1 failed (bad input file, files not writable, folder busy); 2 usage error; "
             "3 the run diverged or a robot tipped over; 4 a follower never received a sample; 128+N interrupted "
             "by signal N.");

  std::string world_path, out_dir;
  std::optional<std::string> seed;
  std::optional<double> duration;
  bool quiet = false;
  CLI::App* run = app.add_subcommand("run", "Simulate a world file; write DIR/log.csv, DIR/summary.json, DIR/world.yaml");
  run->add_option("world", world_path, "World file (YAML)")->required();
  run->add_option("--out,-o", out_dir, "Output folder (replaced as a whole when the run is complete)")->required();
  run->add_option("--seed", seed, "Override the world's random seed (0 to 18446744073709551615)");
  run->add_option("--duration", duration, "Override the world's duration, s");
  int threads = 1;
  run->add_option("--threads,-t", threads,
                  "Threads each Bullet step runs on (1 to " + std::to_string(BulletWorldSpec::kMaxThreads) +
                      "); the run is the same, bit for bit, for any number")
      ->check(CLI::Range(1, BulletWorldSpec::kMaxThreads))
      ->capture_default_str();
  run->add_flag("--quiet,-q", quiet, "No progress line or summary on the terminal");
  LoadOptions load;
  const std::string allow_large_help = "Accept a run of more than " + std::to_string(kLargeRunSteps) +
                                       " engine steps, or one estimated to write more than " +
                                       BytesText(kLargeOutputBytes) + " (the work is printed)";
  run->add_flag("--allow-large", load.allow_large, allow_large_help);
  AddAllowPluginsFlag(*run, load.allow_plugins);
  AddAllowFolderFlag(*run, load.allow_folders);
  bool render_after = false;
  run->add_flag("--render", render_after,
                "Also write snapshots, video.mp4 and plots/ (as `formation render DIR` with its defaults)");
  formation::RenderOptions run_render_options;
  formation::AddRunRenderOptions(*run, run_render_options);
  bool mcap_after = false;
  run->add_flag("--mcap", mcap_after, "Also write DIR/run.mcap for Foxglove (as `formation export DIR --mcap`)");

  std::string render_dir;
  RenderOptions render_options;
  CLI::App* render = app.add_subcommand("render", "Snapshots, video and plots of a finished run, from its log");
  render->add_option("dir", render_dir, "Run folder (holds log.csv and world.yaml)")->required();
  AddRenderOptions(*render, render_options);

  std::string export_dir;
  formation::ExportOptions export_options;
  CLI::App* export_run = app.add_subcommand("export", "A finished run as a file other tools open (--mcap: Foxglove)");
  export_run->add_option("dir", export_dir, "Run folder (holds log.csv and world.yaml)")->required();
  formation::AddExportOptions(*export_run, export_options);

  std::string check_path;
  CLI::App* check = app.add_subcommand(
      "check", "Validate a world file, loading every robot, mesh and controller as run does, and exit");
  check->add_option("world", check_path, "World file (YAML)")->required();
  check->add_flag("--allow-large", load.allow_large, allow_large_help);
  AddAllowPluginsFlag(*check, load.allow_plugins);
  AddAllowFolderFlag(*check, load.allow_folders);

  ReproductionOptions repro;
  CLI::App* reproduce = app.add_subcommand(
      "reproduce", "Run the paper's simulations under every variant and the baselines, at dt, dt/10 (and dt/100 where a verdict changes); write REPRODUCTION.md and the runs' data");
  reproduce->add_option("--worlds", repro.worlds_dir, "Folder of the paper's world files")->capture_default_str();
  reproduce->add_option("--out,-o", repro.out_dir, "Folder for the runs' logs and summaries")->capture_default_str();
  reproduce->add_option("--report", repro.report_path, "Report to write")->capture_default_str();
  reproduce->add_option("--jobs,-j", repro.jobs, "Runs at once (default: every core this process may use)")
      ->check(CLI::NonNegativeNumber);
  reproduce->add_flag("--quiet,-q", quiet, "No progress on the terminal");
  std::string regions_dir, images_dir;
  bool no_regions = false;
  reproduce->add_option("--regions", regions_dir, "Folder of the region-of-attraction sweeps (default: WORLDS/regions)");
  reproduce->add_option("--images", images_dir, "Folder for the report's figures (default: docs/reproduction beside the report)");
  reproduce->add_flag("--no-regions", no_regions, "Leave out the regions of attraction (a partial report)");

  SweepCommandOptions sweep_options;
  CLI::App* sweep = AddSweepCommand(app, sweep_options);

  // An unknown command gets the list of known ones (the parser would only
  // say that an argument was not expected).
  if (argc > 1 && argv[1][0] != '-' && !IsCommand(app, argv[1])) {
    std::fprintf(stderr, "formation: error: unknown command '%s' (commands: %s); see formation --help\n", argv[1],
                 Commands(app).c_str());
    return kExitUsage;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);  // --help, --version
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "formation: error: %s; see formation %s--help\n", e.what(),
                 argc > 1 && argv[1][0] != '-' ? (std::string(argv[1]) + " ").c_str() : "");
    return kExitUsage;
  }
  try {
    if (*run)
      return RunCommand(world_path, out_dir, seed, duration, threads, quiet, render_after, run_render_options,
                        mcap_after, load);
    if (*render) return RenderCommand(render_dir, render_options);
    if (*export_run) return ExportCommand(export_dir, export_options);
    if (*sweep) return SweepCommand(sweep_options);
    if (*reproduce) {
      repro.progress = !quiet;
      // The paper's worlds below the working folder, else the installed ones.
      if (reproduce->count("--worlds") == 0 && !std::filesystem::is_directory(repro.worlds_dir))
        repro.worlds_dir = (std::filesystem::path(ShippedWorldsDir()) / "paper").string();
      RegionsOptions regions;
      regions.sweeps_dir = regions_dir.empty() ? (std::filesystem::path(repro.worlds_dir) / "regions").string() : regions_dir;
      regions.out_dir = (std::filesystem::path(repro.out_dir) / "regions").string();
      regions.jobs = repro.jobs;
      regions.progress = repro.progress;
      {
        namespace fs = std::filesystem;
        const fs::path report_dir = fs::absolute(repro.report_path).parent_path();
        if (images_dir.empty()) images_dir = (report_dir / "docs" / "reproduction").string();
        regions.images_link = fs::absolute(images_dir).lexically_normal().lexically_relative(report_dir).generic_string();
      }
      if (!no_regions) {
        CheckRegionSweeps(regions);  // a bad region sweep is an error before any run
        repro.appendix = [&regions] { return RegionsOfAttraction(regions); };
      }
      Reproduce(repro);
      if (!no_regions)
        for (const std::string& f : render::PlotRegions((std::filesystem::path(regions.out_dir) / "regions.json").string(), images_dir))
          if (repro.progress) std::fprintf(stderr, "reproduce: wrote %s\n", f.c_str());
      std::printf("wrote %s (runs in %s/)\n", repro.report_path.c_str(), repro.out_dir.c_str());
      return kExitOk;
    }
    if (*check) {
      const WorldSpec world = LoadWorldFile(check_path, load);
      // Everything `run` builds before its first step: robots from their
      // URDFs and meshes, drives, the engine, the controllers.
      const Simulation sim(world);
      const OutputEstimate output = EstimateRunOutput(sim);
      CheckOutputBudget(output, load.allow_large, check_path + ": ");
      for (const std::string& w : WorldWarnings(world)) std::fprintf(stderr, "formation: warning: %s\n", w.c_str());
      std::printf("%s: ok (%zu robots, %zu formation links; %s; writes an estimated %s)\n", check_path.c_str(),
                  world.robots.size(), world.links.size(), WorkText(world).c_str(), OutputText(output).c_str());
      NoteLargeRun(check_path, world);
      if (output.total() > kLargeOutputBytes)
        std::fprintf(stderr, "formation: note: %s: a large output (--allow-large): an estimated %s\n",
                     check_path.c_str(), OutputText(output).c_str());
      return kExitOk;
    }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return kExitUsage;
  } catch (const std::bad_alloc&) {
    // Every size a file gives is checked before it is allocated; should one still be too large:
    std::fprintf(stderr, "formation: error: out of memory: the input asks for more memory than this machine has "
                         "(a world, sweep or log too large to hold)\n");
    return kExitFailed;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return kExitFailed;
  }
  return kExitOk;
}
