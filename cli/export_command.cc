#include "export_command.h"

#include <cstdio>
#include <exception>
#include <filesystem>
#include <optional>

#include "formation/render/mcap_export.h"
#include "formation/render/run_log.h"
#include "formation/worlds/world_file.h"
#include "render_command.h"
#include "trust_flags.h"

namespace formation {

namespace fs = std::filesystem;

void AddExportOptions(CLI::App& c, ExportOptions& o) {
  c.add_flag("--mcap", o.mcap, "Write DIR/run.mcap (Foxglove, MCAP readers) and DIR/foxglove_layout.json");
  c.add_option("--world", o.world, "World file of the run (default: DIR/world.yaml)");
  c.add_option("--out,-o", o.out_dir, "Output folder (default: DIR)");
  c.add_option("--robot-model", o.robot_model, "Robots drawn as: auto, disc or turtlebot3_burger")
      ->check(CLI::IsMember({"auto", "disc", "turtlebot3_burger"}));
  c.add_option("--robot-radius", o.robot_radius, "Disc radius (default: from the formation's size)");
  c.add_option("--scene-rate", o.scene_rate, "Updates per second of the trails and desired positions")
      ->check(CLI::PositiveNumber);
  c.add_flag("--quiet,-q", o.quiet, "Print nothing but errors");
  AddAllowFolderFlag(c, o.allow_folders);
}

render::McapExportResult ExportInto(const std::string& log_dir, RunFolderWriter& out, const ExportOptions& options) {
  try {
    const fs::path dir(log_dir);
    const render::RunLog log = render::ReadRunLog((dir / "log.csv").string());
    const RunWorldFile found = FindRunWorld(log_dir, options.world, options.allow_folders);
    std::optional<WorldSpec> world;
    if (!found.path.empty()) {
      // Drawn, not run: its plugins are not loaded, and its files are read
      // only from the folders the user allowed.
      world = LoadRunWorld(found, LoadOptions{.allow_large = true, .load_plugins = false,
                                              .allow_folders = options.allow_folders, .confine_keys = false});
    } else {
      std::fprintf(stderr, "%s\n", NoWorldWarning(out.Shown(log_dir), found, "exporting").c_str());
    }
    const WorldSpec* w = world ? &*world : nullptr;
    render::ReplayOptions looks;
    looks.robot_radius = options.robot_radius;
    looks.visuals = RobotLooks(log, w, found.base_dir, options.robot_model, options.robot_radius);
    render::McapExportOptions mcap;
    mcap.scene_rate = options.scene_rate;
    render::McapExportResult result =
        render::ExportMcap(log, w, (fs::path(out.staging_dir()) / "run.mcap").string(), looks, mcap);
    out.Add("run.mcap");
    result.path = out.FinalPath("run.mcap");
    out.Write("foxglove_layout.json", render::FoxgloveLayout(log, w, looks));
    return result;
  } catch (const std::exception& e) {
    throw std::runtime_error(out.Shown(e.what()));
  }
}

void PrintExported(const std::string& out_dir, const render::McapExportResult& result, bool quiet) {
  if (quiet) return;
  std::printf("%s: %llu messages on %zu topics\n  %s\n", result.path.c_str(),
              static_cast<unsigned long long>(result.messages), result.topics.size(),
              (fs::path(out_dir) / "foxglove_layout.json").string().c_str());
  std::fflush(stdout);
}

int ExportCommand(const std::string& log_dir, const ExportOptions& options) {
  if (!options.mcap) {
    std::fprintf(stderr, "formation: error: export: choose a format (--mcap)\n");
    return 2;
  }
  const std::string out_dir = options.out_dir.empty() ? log_dir : options.out_dir;
  return AddToRunFolder(
      log_dir, out_dir, options.after_step, [&](RunFolderWriter& out) { return ExportInto(log_dir, out, options); },
      [&](const render::McapExportResult& result) { PrintExported(out_dir, result, options.quiet); });
}

}  // namespace formation
