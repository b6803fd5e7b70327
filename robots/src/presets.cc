#include "formation/robots/presets.h"

#include <array>

namespace formation {
namespace {

// ROBOTIS TurtleBot3 specifications (e-Manual, "Specifications"): maximum
// translational and rotational speeds; wheel radius and separation as in
// turtlebot3_description (robots/turtlebot3/urdf).
constexpr std::array kPresets = {
    DrivePreset{"turtlebot3_burger", 0.22, 2.84, 0.033, 0.160},
    DrivePreset{"turtlebot3_waffle_pi", 0.26, 1.82, 0.033, 0.288},
};

}  // namespace

std::optional<DrivePreset> FindDrivePreset(std::string_view name) {
  for (const DrivePreset& p : kPresets)
    if (p.name == name) return p;
  return std::nullopt;
}

std::string KnownDrivePresets() {
  std::string names;
  for (const DrivePreset& p : kPresets) names += (names.empty() ? "" : ", ") + std::string(p.name);
  return names;
}

}  // namespace formation
