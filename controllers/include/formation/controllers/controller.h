// The interface every formation controller implements.
// Reads: the follower's own odometry and its relative sensor's measurement.
// Writes: one command, (v, w) or (v', w'), and its status. Nothing else.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "formation/controllers/formation_model.h"
#include "formation/core/types.h"

namespace formation {

// Why the controller produced the command it did.
enum class ControlStatus : std::uint8_t {
  kOk,            // law applied to a fresh sample
  kHold,          // no fresh sample this tick (sensor slower than control): last command held
  kHoldNoSample,  // newest sample unusable (dropout, out of range or view, none yet): last command held
  kNearSingular,  // l-l with the follower and both leaders nearly aligned: damped inverse used
  kTooClose,      // l below the controller's minimum range: stopped, adaptation frozen
  kNonFinite,     // the law's command is not finite (NaN or infinite): the run has diverged
};
std::string_view ToString(ControlStatus status);

// A law's adaptive state, held by the caller so a run can be copied, reset
// and compared. The layout of `adaptive` is the law's own (its LawConfig
// declares the names, law_registry.h).
struct ControllerState {
  static constexpr int kMaxAdaptive = 8;
  Eigen::Matrix<double, kMaxAdaptive, 1> adaptive = Eigen::Matrix<double, kMaxAdaptive, 1>::Zero();
  Command last_command;
  double last_update = std::numeric_limits<double>::quiet_NaN();  // time of the last law update
};

// Oracle information: the leaders' true speeds, which no on-board sensor
// gives. Only a controller whose uses_oracle() is true receives it (the
// baseline); the paper's laws never do.
struct LeaderOracle {
  bool valid = false;
  Odometry leaders[2];
};

struct ControlInput {
  double t = 0.0;  // s, current time
  Odometry odometry;
  RelativeMeasurement measurement;
  LeaderOracle oracle;  // filled only for controllers that use it
};

struct ControlOutput {
  Command command;
  ControlStatus status = ControlStatus::kOk;
  // The measured formation state used (when status is kOk): (l, psi),
  // (l13, l23), or a graph link's distance to each neighbour.
  FormationVector q;
  // q' from the sensor's rate estimates (what the second-order law runs on),
  // valid once the sensor has two samples; as many entries as q.
  FormationVector q_rate;
  bool q_rate_valid = false;
};

// One entry of a law's adaptive state, as logs and their schemas name it.
struct AdaptiveParameter {
  std::string name;         // e.g. "gamma_bar0"
  std::string unit;         // e.g. "m/s"; "mixed" where the unit depends on the error component
  std::string description;  // one line, with the paper's equation
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual FormationKind kind() const = 0;
  virtual Command::Mode command_mode() const = 0;
  virtual ControllerState InitialState() const = 0;
  // The adaptive parameters, in the order of ControllerState::adaptive.
  virtual std::vector<AdaptiveParameter> AdaptiveParameters() const = 0;
  std::vector<std::string> AdaptiveNames() const {
    std::vector<std::string> names;
    for (const AdaptiveParameter& p : AdaptiveParameters()) names.push_back(p.name);
    return names;
  }
  // True for a controller that is handed the leaders' true speeds (oracle).
  virtual bool uses_oracle() const { return false; }
  virtual ControlOutput Update(const ControlInput& input, ControllerState& state) const = 0;
};

}  // namespace formation
