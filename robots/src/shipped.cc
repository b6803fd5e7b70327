#include "formation/robots/shipped.h"

namespace formation {

std::vector<std::pair<std::string, std::string>> ShippedPackages() {
  return {{"turtlebot3_description", ShippedRobotsDir() + "/turtlebot3"}};
}

std::string TurtleBot3UrdfPath(TurtleBot3Model model) {
  const char* file = model == TurtleBot3Model::kBurger ? "turtlebot3_burger.urdf" : "turtlebot3_waffle_pi.urdf";
  return ShippedRobotsDir() + "/turtlebot3/urdf/" + file;
}

std::optional<TurtleBot3Model> FindShippedRobot(std::string_view name) {
  if (name == "turtlebot3_burger") return TurtleBot3Model::kBurger;
  if (name == "turtlebot3_waffle_pi") return TurtleBot3Model::kWafflePi;
  return std::nullopt;
}

std::string ShippedRobotNames() { return "turtlebot3_burger, turtlebot3_waffle_pi"; }

DriveOverrides TurtleBot3DriveOverrides() {
  DriveOverrides o;
  o.wheel_effort = 1.4;  // N m, Dynamixel XL430-W250-T stall torque at 11.1 V
  return o;
}

}  // namespace formation
