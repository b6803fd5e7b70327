// formation: the testbed's command line.
//   formation run WORLD --out DIR [--seed N] [--duration S] [--allow-large]
//   formation check WORLD [--allow-large]
//   formation reproduce [--out DIR] [--report FILE]
//   formation sweep SWEEP --out DIR (see cli/sweep_command.h)
//   formation render DIR (see cli/render_command.h)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>
#include <new>
#include <optional>

#include "formation/worlds/bullet_world.h"
#include "formation/worlds/reproduction.h"
#include "formation/worlds/run.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"
#include "render_command.h"
#include "sweep_command.h"

namespace {

// A run beyond the large-run limit, allowed by --allow-large: say how large.
void NoteLargeRun(const std::string& world_path, const formation::WorldSpec& world) {
  if (formation::RunSteps(world) > formation::kLargeRunSteps)
    std::fprintf(stderr, "formation: note: %s: a large run (--allow-large): %s\n", world_path.c_str(),
                 formation::WorkText(world).c_str());
}

int RunCommand(const std::string& world_path, const std::string& out_dir, std::optional<std::uint64_t> seed,
               std::optional<double> duration, bool quiet, bool render, const formation::LoadOptions& load) {
  formation::LoadOptions file_load = load;
  if (duration) file_load.allow_large = true;  // the run's length is --duration's, checked below
  formation::WorldSpec world = formation::LoadWorldFile(world_path, file_load);
  if (seed) world.seed = *seed;
  if (duration) formation::SetDuration(world, *duration, load);
  NoteLargeRun(world_path, world);
  formation::RunOptions options;
  options.out_dir = out_dir;
  options.progress = !quiet;
  const formation::RunResult result = formation::RunWorld(world, options);
  if (!quiet) {
    std::printf("%s: %.1f s simulated in %.3f s of wall time -> %s/log.csv, %s/summary.json\n", world_path.c_str(),
                world.duration, result.wall_seconds, out_dir.c_str(), out_dir.c_str());
    for (const auto& link : result.summary["links"]) {
      std::printf("  %s (%s, %s/%s): settling %.3f s", link["follower"].get<std::string>().c_str(),
                  link["model"].get<std::string>().c_str(), link["controller"].get<std::string>().c_str(),
                  link["variant"].get<std::string>().c_str(), link["settling_time"].get<double>());
      for (const auto& [name, e] : link["errors"].items())
        std::printf(", final %s error %.3g", name.c_str(), e["final"].get<double>());
      std::printf("\n");
    }
  }
  if (render) {
    // Pictures, video and plots of the run just written, from its log.
    formation::RenderOptions options;
    options.quiet = quiet;
    return formation::RenderCommand(out_dir, options);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  formation::RegisterBulletEngine();
  CLI::App app{"formation: a testbed for leader-follower formation control of differential-drive robots"};
  app.require_subcommand(1);

  std::string world_path, out_dir;
  std::optional<std::uint64_t> seed;
  std::optional<double> duration;
  bool quiet = false;
  CLI::App* run = app.add_subcommand("run", "Simulate a world file; write DIR/log.csv and DIR/summary.json");
  run->add_option("world", world_path, "World file (YAML)")->required();
  run->add_option("--out,-o", out_dir, "Output folder (created if missing)")->required();
  run->add_option("--seed", seed, "Override the world's random seed");
  run->add_option("--duration", duration, "Override the world's duration, s");
  run->add_flag("--quiet,-q", quiet, "No progress line or summary on the terminal");
  formation::LoadOptions load;
  const std::string allow_large_help = "Accept a run of more than " + std::to_string(formation::kLargeRunSteps) +
                                       " engine steps (the work is printed)";
  run->add_flag("--allow-large", load.allow_large, allow_large_help);
  bool render_after = false;
  run->add_flag("--render", render_after,
                "Also write snapshots, video.mp4 and plots/ (as `formation render DIR` with its defaults)");

  std::string render_dir;
  formation::RenderOptions render_options;
  CLI::App* render = app.add_subcommand("render", "Snapshots, video and plots of a finished run, from its log");
  render->add_option("dir", render_dir, "Run folder (holds log.csv and world.yaml)")->required();
  formation::AddRenderOptions(*render, render_options);

  std::string check_path;
  CLI::App* check = app.add_subcommand(
      "check", "Validate a world file, loading every robot, mesh and controller as run does, and exit");
  check->add_option("world", check_path, "World file (YAML)")->required();
  check->add_flag("--allow-large", load.allow_large, allow_large_help);

  formation::ReproductionOptions repro;
  CLI::App* reproduce = app.add_subcommand(
      "reproduce", "Run the paper's simulations under every variant; write REPRODUCTION.md and the runs' data");
  reproduce->add_option("--worlds", repro.worlds_dir, "Folder of the paper's world files")->capture_default_str();
  reproduce->add_option("--out,-o", repro.out_dir, "Folder for the runs' logs and summaries")->capture_default_str();
  reproduce->add_option("--report", repro.report_path, "Report to write")->capture_default_str();
  reproduce->add_flag("--quiet,-q", quiet, "No progress on the terminal");

  formation::SweepCommandOptions sweep_options;
  CLI::App* sweep = formation::AddSweepCommand(app, sweep_options);

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run) return RunCommand(world_path, out_dir, seed, duration, quiet, render_after, load);
    if (*render) return formation::RenderCommand(render_dir, render_options);
    if (*sweep) return formation::SweepCommand(sweep_options);
    if (*reproduce) {
      repro.progress = !quiet;
      formation::Reproduce(repro);
      std::printf("wrote %s (runs in %s/)\n", repro.report_path.c_str(), repro.out_dir.c_str());
      return 0;
    }
    if (*check) {
      const formation::WorldSpec world = formation::LoadWorldFile(check_path, load);
      // Everything `run` builds before its first step: robots from their
      // URDFs and meshes, drives, the engine, the controllers.
      const formation::Simulation sim(world);
      std::printf("%s: ok (%zu robots, %zu formation links; %s)\n", check_path.c_str(), world.robots.size(),
                  world.links.size(), formation::WorkText(world).c_str());
      NoteLargeRun(check_path, world);
      return 0;
    }
  } catch (const std::bad_alloc&) {
    // Every size a file gives is checked before it is allocated; should one still be too large:
    std::fprintf(stderr, "formation: error: out of memory: the input asks for more memory than this machine has "
                         "(a world, sweep or log too large to hold)\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
