// Running a world to an output folder: DIR/log.csv, DIR/summary.json and a
// copy of the world file as DIR/world.yaml, each written to a temporary file
// and renamed into place when the run has finished, so an interrupted or
// failed run leaves any earlier outputs whole.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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
};

struct RunResult {
  nlohmann::json summary;
  double wall_seconds = 0.0;
};

RunResult RunWorld(const WorldSpec& world, const RunOptions& options);

}  // namespace formation
