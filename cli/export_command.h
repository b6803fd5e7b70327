// formation export LOG_DIR --mcap: a finished run as DIR/run.mcap, which
// Foxglove opens as a moving 3D scene with every logged number to plot, and
// DIR/foxglove_layout.json (the top-down view beside the error plots), made
// from DIR/log.csv and the world as `formation render` makes pictures.
// `formation run WORLD --out DIR --mcap` does the same after the run.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace formation {

struct ExportOptions {
  bool mcap = false;                 // the one format so far; required
  std::string world;                 // empty: LOG_DIR/world.yaml, then the world summary.json names
  std::string out_dir;               // empty: LOG_DIR
  std::string robot_model = "auto";  // as for render
  double robot_radius = 0.0;
  double scene_rate = 10.0;          // Hz of the trails and desired positions
  bool quiet = false;
  std::vector<std::string> allow_folders;  // --allow-folder: further folders URDFs and meshes are drawn from
};

// Registers --mcap, --world, --out, --robot-model, --robot-radius, --scene-rate, --quiet and --allow-folder.
void AddExportOptions(CLI::App& command, ExportOptions& options);

// 0 when the files were written; otherwise prints "formation: error: ..." and
// returns 1 (2 when no format was asked for), leaving any earlier file whole.
int ExportCommand(const std::string& log_dir, const ExportOptions& options);

}  // namespace formation
