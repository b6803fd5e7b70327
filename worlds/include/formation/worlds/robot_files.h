// The robot descriptions a world names (`urdf`, `drive`, `package_path`,
// `allowed_folders`): where a robot's URDF is, how its resources are
// searched and which folders they may come from, its drive overrides, and
// the loader's warnings. No physics here; engine: bullet and the renderer
// both load robots this way.
#pragma once

#include <cstddef>
#include <string>

#include "formation/robots/drive.h"
#include "formation/robots/robot_model.h"
#include "formation/robots/urdf.h"
#include "formation/worlds/world_spec.h"

namespace formation {

// The world's package_path and allowed_folders, relative entries against
// the world file's folder, and the folders its user allowed
// (WorldSpec::read_roots): every file is read from inside those, robots/ or
// the environment's package folders (UrdfOptions::confine_to).
UrdfOptions WorldUrdfOptions(const WorldSpec& world);

// The URDF file robots[index].urdf names: a path relative to the world
// file's folder (an absolute one as it is). Throws WorldError naming the
// world file, the robot's line and the key when there is no such regular
// file; a bare name that is no shipped robot lists the shipped ones. (A
// shipped robot's name: FindShippedRobot, formation/robots/shipped.h.)
std::string WorldUrdfPath(const WorldSpec& world, std::size_t index);

// `base` (a shipped robot's figures) with every override the world's
// robots[index].drive sets, named by the world's keys.
DriveOverrides WorldDriveOverrides(const WorldSpec& world, std::size_t index, DriveOverrides base = {});

// Prints each of the model's warnings on stderr ("formation: warning: ..."),
// each distinct one once per process (sweeps load the same URDF many times).
void ReportRobotWarnings(const RobotModel& model);

}  // namespace formation
