// formation: the testbed's command line.
//   formation run WORLD --out DIR [--seed N] [--duration S]
//   formation check WORLD
//   formation reproduce [--out DIR] [--report FILE]
//   formation sweep SWEEP --out DIR (see cli/sweep_command.h)
//   formation render DIR (see cli/render_command.h)
//   formation export DIR --mcap (see cli/export_command.h)
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>

#include "formation/worlds/bullet_world.h"
#include "formation/worlds/reproduction.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"
#include "export_command.h"
#include "render_command.h"
#include "sweep_command.h"

namespace {

int RunCommand(const std::string& world_path, const std::string& out_dir, std::optional<std::uint64_t> seed,
               std::optional<double> duration, bool quiet, bool render,
               formation::RenderOptions render_options, bool mcap) {
  formation::WorldSpec world = formation::LoadWorldFile(world_path);
  if (seed) world.seed = *seed;
  if (duration) {
    if (!(*duration > 0.0)) throw formation::WorldError("--duration: expected a value > 0");
    world.duration = *duration;
  }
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
    render_options.quiet = quiet;
    if (const int code = formation::RenderCommand(out_dir, render_options); code != 0) return code;
  }
  if (mcap) {
    // The run as an MCAP file for Foxglove, from its log.
    formation::ExportOptions options;
    options.mcap = true;
    options.quiet = quiet;
    return formation::ExportCommand(out_dir, options);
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
  bool render_after = false;
  run->add_flag("--render", render_after,
                "Also write snapshots, video.mp4 and plots/ (as `formation render DIR` with its defaults)");
  formation::RenderOptions run_render_options;
  formation::AddRunRenderOptions(*run, run_render_options);
  bool mcap_after = false;
  run->add_flag("--mcap", mcap_after, "Also write DIR/run.mcap for Foxglove (as `formation export DIR --mcap`)");

  std::string render_dir;
  formation::RenderOptions render_options;
  CLI::App* render = app.add_subcommand("render", "Snapshots, video and plots of a finished run, from its log");
  render->add_option("dir", render_dir, "Run folder (holds log.csv and world.yaml)")->required();
  formation::AddRenderOptions(*render, render_options);

  std::string export_dir;
  formation::ExportOptions export_options;
  CLI::App* export_run = app.add_subcommand("export", "A finished run as a file other tools open (--mcap: Foxglove)");
  export_run->add_option("dir", export_dir, "Run folder (holds log.csv and world.yaml)")->required();
  formation::AddExportOptions(*export_run, export_options);

  std::string check_path;
  CLI::App* check = app.add_subcommand("check", "Validate a world file and exit");
  check->add_option("world", check_path, "World file (YAML)")->required();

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
    if (*run)
      return RunCommand(world_path, out_dir, seed, duration, quiet, render_after, run_render_options, mcap_after);
    if (*render) return formation::RenderCommand(render_dir, render_options);
    if (*export_run) return formation::ExportCommand(export_dir, export_options);
    if (*sweep) return formation::SweepCommand(sweep_options);
    if (*reproduce) {
      repro.progress = !quiet;
      formation::Reproduce(repro);
      std::printf("wrote %s (runs in %s/)\n", repro.report_path.c_str(), repro.out_dir.c_str());
      return 0;
    }
    if (*check) {
      const formation::WorldSpec world = formation::LoadWorldFile(check_path);
      std::printf("%s: ok (%zu robots, %zu formation links)\n", check_path.c_str(), world.robots.size(),
                  world.links.size());
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
