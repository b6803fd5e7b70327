// Leader-obstacle switching (paper section 3.3): a follower keeping l-psi to
// its leader switches to l-l with (leader, obstacle as a virtual leader) when
// its sensor sees an obstacle within the trigger range, and back when the
// obstacle leaves the sensor's view or goes beyond the release range.
// Hysteresis: release_range > trigger_range, and a minimum dwell time in a
// mode before the next switch, so the mode never chatters.
//
// Feasibility: the l-l target (l13 to the leader, l23 to the obstacle) is a
// triangle leader-obstacle-follower, which exists only while
// |l13 - l23| <= |leader - obstacle| <= l13 + l23 (the paper's own condition,
// section 2.1.2); at either end the three points are aligned and G is
// singular. The distance is the sensor's: from the leader's and the
// obstacle's ranges and bearings in one sample (LeaderObstacleDistance). When
// it leaves that interval by more than feasibility_margin the target is
// infeasible: the link releases leader-obstacle mode, or does not enter it
// with that obstacle; it is feasible again once the distance is back inside
// by the margin.
// Reads: the sensor's observations of the leader and the obstacles. Writes: the mode.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "formation/core/types.h"

namespace formation {

enum class FormationMode { kLeaderFollower, kLeaderObstacle };
std::string_view ToString(FormationMode mode);

// Why the switching did what it did.
enum class SwitchCause : std::uint8_t {
  kTriggerRange,      // an obstacle seen within trigger_range: enter
  kOutOfView,         // the avoided obstacle left the sensor's field of view: release
  kOutOfRange,        // the avoided obstacle went beyond the sensor's range limit: release
  kReleaseRange,      // the avoided obstacle seen beyond release_range: release
  kInfeasibleTarget,  // the l-l target cannot exist: release, or entry refused
};
// "trigger_range", "out_of_view", "out_of_range", "release_range", "infeasible_target".
std::string_view ToString(SwitchCause cause);

struct SwitchingConfig {
  double trigger_range = 1.0;       // m: switch to leader-obstacle when an obstacle is seen this close
  double release_range = 1.5;       // m: switch back beyond this (or when the obstacle leaves the view)
  double min_dwell = 0.5;           // s in a mode before the next switch
  double feasibility_margin = 0.0;  // m: hysteresis of the feasibility test (world files: 0.1 % of l13 + l23)
};

// The leader-obstacle formation's desired distances.
struct LeaderObstacleTarget {
  double l13 = 1.0;  // m, to the leader
  double l23 = 1.0;  // m, to the obstacle
};

// Throws std::invalid_argument naming the field on bad values; the margin
// must leave a feasible band, feasibility_margin < min(l13, l23).
void ValidateSwitchingConfig(const SwitchingConfig& config, const LeaderObstacleTarget& target);

// The hysteresis verdict on the l-l target with one obstacle.
enum class TargetFeasibility : std::uint8_t {
  kUnknown,     // leader and obstacle not yet seen in one sample
  kFeasible,
  kInfeasible,
};

struct SwitchingState {
  FormationMode mode = FormationMode::kLeaderFollower;
  int obstacle = -1;            // index of the obstacle avoided, in leader-obstacle mode
  double since = -1e300;        // time of the last switch
  // Per watched obstacle (in the order the world lists them). The first
  // sample decides by the interval itself; then the margin's hysteresis.
  std::array<TargetFeasibility, RelativeMeasurement::kMaxTargets> feasibility{};
  // Whether the current spell of infeasibility with that obstacle has been
  // reported (by a refusal or a release); cleared when it is feasible again.
  std::array<bool, RelativeMeasurement::kMaxTargets> infeasible_reported{};
};

// A switch, or a refused entry (refused: the mode did not change; `to` is
// the mode refused).
struct SwitchEvent {
  double t = 0.0;
  FormationMode to = FormationMode::kLeaderFollower;
  int obstacle = -1;
  SwitchCause cause = SwitchCause::kTriggerRange;
  bool refused = false;
  std::string reason;  // what was seen, with its figures; an infeasible target's starts "infeasible_target: "
};

// |P_leader - P_obstacle| from one sample: r1^2 + r2^2 - 2 r1 r2 cos(b1 - b2)
// (both ranges and bearings from the follower's point C). Both must be ok().
double LeaderObstacleDistance(const TargetObservation& leader, const TargetObservation& obstacle);
// The signed distance from `distance` to the nearer end of the feasible
// interval [|l13 - l23|, l13 + l23]: > 0 inside, < 0 outside.
double FeasibilityMargin(double distance, const LeaderObstacleTarget& target);

// Updates the state from the newest observations of the leader and of the
// obstacles (in the order the world lists them) and returns the switch it
// made or the entry it refused, if any. A refusal is reported once per
// spell of infeasibility of the target with that obstacle (not again while
// it comes and goes from the view or the trigger range), and not at all
// after a release that said so.
std::optional<SwitchEvent> UpdateSwitching(const SwitchingConfig& config, const LeaderObstacleTarget& target,
                                           double t, const TargetObservation& leader,
                                           std::span<const TargetObservation> obstacles, SwitchingState& state);

}  // namespace formation
