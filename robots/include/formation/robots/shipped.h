// Robot descriptions shipped in the project's robots/ folder: ROBOTIS
// TurtleBot3 burger and waffle_pi (Apache-2.0, robots/turtlebot3/LICENSE;
// provenance in robots/turtlebot3/SOURCE.txt).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "formation/robots/drive.h"

namespace formation {

// The folder of what the testbed ships (robots/, worlds/, plots/), found at
// run time, never compiled in: $FORMATION_DATA_DIR when set; else
// share/formation beside the library holding this code (an installed prefix,
// or the build tree's share/formation, which links to the source folders);
// else beside the running program. Throws RobotError naming the folders
// tried when none holds robots/.
std::string ShippedDataDir();

// <data>/robots and <data>/worlds.
std::string ShippedRobotsDir();
std::string ShippedWorldsDir();

// (package name, folder) of every package shipped in robots/; the URDF
// loader searches these last (UrdfOptions::use_shipped_packages).
std::vector<std::pair<std::string, std::string>> ShippedPackages();

enum class TurtleBot3Model { kBurger, kWafflePi };

// robots/turtlebot3/urdf/turtlebot3_burger.urdf or ..._waffle_pi.urdf.
std::string TurtleBot3UrdfPath(TurtleBot3Model model);

// The shipped robots by the name world files use ("turtlebot3_burger",
// "turtlebot3_waffle_pi"); nullopt for any other name.
std::optional<TurtleBot3Model> FindShippedRobot(std::string_view name);
// Their names, comma-separated, for messages.
std::string ShippedRobotNames();

// What the TurtleBot3 URDFs leave out: their wheel joints carry no <limit>.
// wheel_effort = 1.4 N m, the stall torque of the Dynamixel XL430-W250-T at
// 11.1 V (ROBOTIS e-Manual), which drives each wheel directly. Wheels,
// radius and track are detected from the URDF.
DriveOverrides TurtleBot3DriveOverrides();

}  // namespace formation
