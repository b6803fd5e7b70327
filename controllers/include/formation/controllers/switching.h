// Leader-obstacle switching (paper section 3.3): a follower keeping l-psi to
// its leader switches to l-l with (leader, obstacle as a virtual leader) when
// its sensor sees an obstacle within the trigger range, and back when the
// obstacle leaves the sensor's view or goes beyond the release range.
// Hysteresis: release_range > trigger_range, and a minimum dwell time in a
// mode before the next switch, so the mode never chatters.
// Reads: the sensor's observations of the obstacles. Writes: the mode.
#pragma once

#include <optional>
#include <span>
#include <string>

#include "formation/core/types.h"

namespace formation {

enum class FormationMode { kLeaderFollower, kLeaderObstacle };
std::string_view ToString(FormationMode mode);

struct SwitchingConfig {
  double trigger_range = 1.0;  // m: switch to leader-obstacle when an obstacle is seen this close
  double release_range = 1.5;  // m: switch back beyond this (or when the obstacle leaves the view)
  double min_dwell = 0.5;      // s in a mode before the next switch
};
// Throws std::invalid_argument naming the field on bad values.
void ValidateSwitchingConfig(const SwitchingConfig& config);

struct SwitchingState {
  FormationMode mode = FormationMode::kLeaderFollower;
  int obstacle = -1;            // index of the obstacle avoided, in leader-obstacle mode
  double since = -1e300;        // time of the last switch
};

struct SwitchEvent {
  double t = 0.0;
  FormationMode to = FormationMode::kLeaderFollower;
  int obstacle = -1;
  std::string reason;
};

// Updates the state from the newest observations of the obstacles (in the
// order the world lists them) and returns the switch it made, if any.
std::optional<SwitchEvent> UpdateSwitching(const SwitchingConfig& config, double t,
                                           std::span<const TargetObservation> obstacles, SwitchingState& state);

}  // namespace formation
