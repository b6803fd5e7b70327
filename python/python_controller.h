// A formation law written in Python, called by the C++ tick: an adapter that
// implements Controller and calls the Python object's update(inp). The
// adapter holds the last command when there is no fresh, usable sample (as
// the shipped laws do), so Python is called once per usable sample.
#pragma once

#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formation/controllers/controller.h"

namespace formation::python {

// What update(inp) is given: the measured formation state and model, the
// follower's odometry, and the raw targets.
struct LawInput {
  double t = 0.0;   // s
  double dt = 0.0;  // s since the previous update (0 at the first)
  double v = 0.0, w = 0.0;  // own odometry
  Eigen::Vector2d q = Eigen::Vector2d::Zero();       // (l, psi) or (l13, l23), measured
  Eigen::Vector2d q_rate = Eigen::Vector2d::Zero();  // from the sensor's rate estimates
  bool rates_valid = false;
  Eigen::Vector2d desired = Eigen::Vector2d::Zero();
  Eigen::Vector2d error = Eigen::Vector2d::Zero();  // q - desired, psi wrapped to (-pi, pi]
  Eigen::Matrix2d G = Eigen::Matrix2d::Identity();  // q' = G u + leader terms
  Eigen::Matrix2d G_inv = Eigen::Matrix2d::Identity();  // or the damped inverse near the l-l singularity
  double d = 0.0;
  std::vector<TargetObservation> targets;
};

// What a Python law (an object, or its class) declares beside update(inp):
// kind ("l-psi" / "l-l"; none: the link's), command_mode ("velocity" /
// "acceleration", default velocity), adaptive_names (default none) and
// initial_adaptive (default zeros).
struct PythonLawTraits {
  std::optional<FormationKind> kind;
  Command::Mode mode = Command::Mode::kVelocity;
  std::vector<std::string> adaptive_names;
  std::vector<double> initial_adaptive;
};

// An adaptive name (a log column F.<name>): 1 to kMaxAdaptiveNameLength
// letters, digits or '_'.
inline constexpr std::size_t kMaxAdaptiveNameLength = 64;
bool ValidAdaptiveName(const std::string& name);

// Reads them from `law`, named `name` in messages. Throws
// std::invalid_argument naming the attribute when one is wrong (an
// adaptive name not valid or given twice), or when there is no callable update.
PythonLawTraits ReadPythonLawTraits(const pybind11::object& law, const std::string& name);

// The adapter around `law` for a link of kind `link_kind`. Throws
// std::invalid_argument as ReadPythonLawTraits does.
std::unique_ptr<Controller> MakePythonController(pybind11::object law, FormationKind link_kind,
                                                 const Eigen::Vector2d& desired, double d);

// The name a summary gives the law: its class name.
std::string PythonLawName(const pybind11::object& law);

}  // namespace formation::python
