// Drive figures of real robots, by name, for world files that want a robot's
// limits without loading its URDF (the kinematic engine).
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace formation {

struct DrivePreset {
  std::string_view name;
  double v_max;         // m/s
  double w_max;         // rad/s
  double wheel_radius;  // m
  double track;         // m, distance between the wheel contact points
};

std::optional<DrivePreset> FindDrivePreset(std::string_view name);
// The known names, comma-separated, for error messages.
std::string KnownDrivePresets();

}  // namespace formation
