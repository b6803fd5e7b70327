// Running a world to an output folder, written as one unit (run_folder.h):
//   DIR/log.csv          one row per logged tick (LogColumns)
//   DIR/log.schema.json  the log's columns: name, type, unit, meaning
//   DIR/summary.json     the run's status, metrics per link, provenance
//   DIR/world.yaml       the effective world: `formation run DIR/world.yaml`
//                        repeats the run, from any working directory
// and what RunOptions::before_commit adds. An interrupted or failed run
// leaves DIR as it was.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "formation/worlds/run_folder.h"
#include "formation/worlds/world_spec.h"

namespace formation {

class Simulation;
class TickObserver;

struct RunOptions {
  std::string out_dir;
  bool progress = true;  // a progress line on stderr for runs longer than ~2 s of wall time
  std::vector<TickObserver*> observers;  // more observers of every tick (after logging and metrics)
  // Called on the assembled simulation before anything is written (e.g. to
  // replace a law: Simulation::ReplaceController).
  std::function<void(Simulation&)> prepare;
  std::string world_comment;  // more lines for the head of DIR/world.yaml
  // Called once the run's own files are written, before the folder is put in
  // place: more files of the same unit (pictures, run.mcap), made from them
  // through `out` (RunFolderWriter::staging_dir, Add, Write). Throwing leaves DIR as it was.
  std::function<void(RunFolderWriter& out)> before_commit;
  RunFolderWriter::StepHook after_step;  // test seam (run_folder.h)
};

struct RunResult {
  nlohmann::json summary;
  double wall_seconds = 0.0;
};

// Throws WorldError (bad world), RunFolderBusy, std::runtime_error (files).
// A run that diverges or tips over is a result, not an error: its status
// is in the summary.
RunResult RunWorld(const WorldSpec& world, const RunOptions& options);

}  // namespace formation
