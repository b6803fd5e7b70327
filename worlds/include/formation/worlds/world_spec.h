// A scenario as data: what a world file says, after validation. Built by
// LoadWorldFile (or directly, by tests and benchmarks) and assembled into a
// running Simulation by the builder.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "formation/controllers/controller.h"
#include "formation/controllers/first_order_law.h"
#include "formation/engine/engine.h"
#include "formation/engine/relative_sensor.h"
#include "formation/engine/trajectory.h"

namespace formation {

using TrajectorySpec =
    std::variant<ConstantVelocitySpec, CircleSpec, SinusoidSpec, PiecewiseSpec, WaypointsSpec>;

struct RobotSpec {
  BodySpec body;
  double d = 0.0;                       // sensor/reference point offset, m
  std::optional<SensorConfig> sensor;   // mounted at C
  std::optional<TrajectorySpec> trajectory;
  int line = 0;  // where the world file declares it (0: not from a file)
};

// Builds the controller for one link, given the link's geometry.
using ControllerFactory =
    std::function<std::unique_ptr<Controller>(FormationKind kind, const Eigen::Vector2d& desired, double d)>;

struct ControllerSpec {
  std::string type;     // registered name, e.g. "first_order"
  std::string variant;  // e.g. "published", "lyapunov"
  ControllerFactory make;
};

struct LinkSpec {
  std::string follower;
  std::vector<std::string> leaders;  // one (l-psi) or two (l-l)
  FormationKind kind = FormationKind::kLPsi;
  Eigen::Vector2d desired = Eigen::Vector2d::Zero();  // (l, psi) or (l13, l23)
  ControllerSpec controller;
  int line = 0;
};

struct WorldSpec {
  std::string source = "<memory>";  // file the spec came from, for messages
  std::string engine = "kinematic";
  double time_step = 1e-3;    // s
  double duration = 10.0;     // s
  double control_rate = 0.0;  // Hz; 0: control at every engine step
  double log_rate = 100.0;    // Hz
  std::uint64_t seed = 1;
  std::vector<RobotSpec> robots;
  std::vector<LinkSpec> links;
};

// A first-order controller spec (what a world file's `controller:` with
// type first_order gives); shared by tests and benchmarks.
ControllerSpec FirstOrderControllerSpec(FirstOrderVariant variant, const FirstOrderGains& gains);

}  // namespace formation
