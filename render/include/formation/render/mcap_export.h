// A finished run as an MCAP file that Foxglove (and any MCAP reader) opens:
// the robots moving in 3D over the ground, and every logged number as a
// plottable message. Made from the run's log and world, like the pictures,
// so `formation export DIR --mcap` needs no re-simulation.
//
// Frames: `world` (the ground, z up) and, per robot and obstacle R,
// `R/base_footprint` (the axle centre on the ground, x forward).
// Topics (message encoding json, schemas jsonschema):
//   /tf               foxglove.FrameTransform  world -> R/base_footprint, every log row, per robot
//   /R/pose           foxglove.PoseInFrame     R's pose in world, every log row
//   /R/state          R.x, R.y, R.theta, R.v, R.w
//   /R/wheels         R.wheelK.slip_ratio, R.wheelK.lateral_slip as {wheelK: {...}} (engine: bullet)
//   /R/disturbance    R.disturbance.force_x, force_y, torque (a pushed robot on Bullet)
//   /F/link           the link of follower F: measured q, errors, adaptive
//                     parameters, mode and avoid.* (nested), u0, u1, status
//   /log              any other column
//   /scene/static     foxglove.SceneUpdate once: robots (meshes, or discs) in their
//                     role colours locked to their frames, sensor fields of view,
//                     obstacles, friction patches
//   /scene/dynamic    foxglove.SceneUpdate at scene_rate: trails, desired positions
// Each JSON message has "t" (simulated seconds); a blank (not yet measured)
// cell is left out of its message. Log time = simulated time, in ns.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formation/render/log_replay.h"
#include "formation/render/mcap_writer.h"
#include "formation/render/run_log.h"
#include "formation/worlds/world_spec.h"

namespace formation::render {

struct McapExportOptions {
  double scene_rate = 10.0;             // Hz, of /scene/dynamic
  std::size_t robot_triangles = 3000;   // a mesh robot's triangles in the scene (simplified above)
  McapOptions file;
};

struct McapExportResult {
  std::string path;
  std::uint64_t messages = 0;
  std::vector<std::string> topics;  // in channel order
};

// Writes `path` (through PATH.tmp and a rename). `looks` gives the robots'
// shapes, as for the pictures (ReplayOptions::visuals, robot_radius). Throws
// RenderError, leaving nothing half-written, on a log that does not fit the
// world or a write failure.
McapExportResult ExportMcap(const RunLog& log, const WorldSpec* world, const std::string& path,
                            const ReplayOptions& looks, const McapExportOptions& options = {});

// A Foxglove layout (JSON text) for such a file: the 3D panel looking
// straight down, following the leader, beside a plot of each link's
// ground-truth and measured errors, one per error component.
std::string FoxgloveLayout(const RunLog& log, const WorldSpec* world, const ReplayOptions& looks);

}  // namespace formation::render
