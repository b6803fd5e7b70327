#include "formation/controllers/switching.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "formation/core/format.h"

namespace formation {
namespace {

std::string Distance(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

// Six digits: the distances compared with the feasible interval differ from
// its ends by a small margin.
std::string Precise(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

// Why the target is infeasible at `distance`, for the reason text.
std::string InfeasibleText(double distance, const SwitchingConfig& config, const LeaderObstacleTarget& target) {
  const double low = std::abs(target.l13 - target.l23), high = target.l13 + target.l23;
  const std::string margin = Precise(config.feasibility_margin);
  if (distance > high)
    return "infeasible_target: leader-obstacle distance " + Precise(distance) + " > l13 + l23 = " + Precise(high) +
           " (margin " + margin + ")";
  if (distance < low)
    return "infeasible_target: leader-obstacle distance " + Precise(distance) + " < |l13 - l23| = " + Precise(low) +
           " (margin " + margin + ")";
  return "infeasible_target: leader-obstacle distance " + Precise(distance) + " not yet inside [" +
         Precise(low) + ", " + Precise(high) + "] by the margin " + margin;
}

}  // namespace

std::string_view ToString(FormationMode mode) {
  return mode == FormationMode::kLeaderFollower ? "leader_follower" : "leader_obstacle";
}

std::string_view ToString(SwitchCause cause) {
  switch (cause) {
    case SwitchCause::kTriggerRange: return "trigger_range";
    case SwitchCause::kOutOfView: return "out_of_view";
    case SwitchCause::kOutOfRange: return "out_of_range";
    case SwitchCause::kReleaseRange: return "release_range";
    case SwitchCause::kInfeasibleTarget: return "infeasible_target";
  }
  return "unknown";
}

void ValidateSwitchingConfig(const SwitchingConfig& c, const LeaderObstacleTarget& target) {
  if (!(c.trigger_range > 0.0) || !std::isfinite(c.trigger_range))
    throw std::invalid_argument("trigger_range = " + FormatNumber(c.trigger_range) + ": expected a value > 0");
  if (!(c.release_range > c.trigger_range))
    throw std::invalid_argument("release_range = " + FormatNumber(c.release_range) +
                                ": expected a value > trigger_range (" + FormatNumber(c.trigger_range) + ")");
  if (!(c.min_dwell >= 0.0) || !std::isfinite(c.min_dwell))
    throw std::invalid_argument("min_dwell = " + FormatNumber(c.min_dwell) + ": expected a value >= 0");
  if (!(target.l13 > 0.0) || !std::isfinite(target.l13) || !(target.l23 > 0.0) || !std::isfinite(target.l23))
    throw std::invalid_argument("desired = (" + FormatNumber(target.l13) + ", " + FormatNumber(target.l23) +
                                "): expected l13 > 0 and l23 > 0");
  // The band re-allowing the target, [|l13 - l23| + margin, l13 + l23 - margin], must not be empty.
  const double shorter = std::min(target.l13, target.l23);
  if (!(c.feasibility_margin >= 0.0) || !(c.feasibility_margin < shorter))
    throw std::invalid_argument("feasibility_margin = " + FormatNumber(c.feasibility_margin) +
                                ": expected a value >= 0 and < min(l13, l23) = " + FormatNumber(shorter));
}

double LeaderObstacleDistance(const TargetObservation& leader, const TargetObservation& obstacle) {
  const double r1 = leader.range, r2 = obstacle.range;
  const double squared = r1 * r1 + r2 * r2 - 2.0 * r1 * r2 * std::cos(leader.bearing - obstacle.bearing);
  return std::sqrt(std::max(0.0, squared));
}

double FeasibilityMargin(double distance, const LeaderObstacleTarget& target) {
  return std::min(distance - std::abs(target.l13 - target.l23), target.l13 + target.l23 - distance);
}

std::optional<SwitchEvent> UpdateSwitching(const SwitchingConfig& config, const LeaderObstacleTarget& target,
                                           double t, const TargetObservation& leader,
                                           std::span<const TargetObservation> obstacles, SwitchingState& state) {
  const std::size_t watched = std::min(obstacles.size(), state.feasibility.size());
  // The verdicts follow every sample that shows the leader and an obstacle,
  // whatever the mode and the dwell.
  if (leader.ok()) {
    for (std::size_t i = 0; i < watched; ++i) {
      if (!obstacles[i].ok()) continue;
      const double margin = FeasibilityMargin(LeaderObstacleDistance(leader, obstacles[i]), target);
      TargetFeasibility& verdict = state.feasibility[i];
      if (verdict == TargetFeasibility::kUnknown)
        verdict = margin >= 0.0 ? TargetFeasibility::kFeasible : TargetFeasibility::kInfeasible;
      else if (margin < -config.feasibility_margin)
        verdict = TargetFeasibility::kInfeasible;
      else if (margin >= config.feasibility_margin)
        verdict = TargetFeasibility::kFeasible;
      if (verdict == TargetFeasibility::kFeasible) state.infeasible_reported[i] = false;
    }
  }
  if (t - state.since < config.min_dwell) return std::nullopt;
  SwitchEvent event;
  event.t = t;
  if (state.mode == FormationMode::kLeaderFollower) {
    int nearest = -1, infeasible = -1;
    for (std::size_t i = 0; i < watched; ++i) {
      const TargetObservation& o = obstacles[i];
      if (!o.ok() || o.range > config.trigger_range) continue;
      int& pick = state.feasibility[i] == TargetFeasibility::kInfeasible ? infeasible : nearest;
      if (pick < 0 || o.range < obstacles[pick].range) pick = static_cast<int>(i);
    }
    if (nearest < 0) {
      if (infeasible < 0 || state.infeasible_reported[infeasible]) return std::nullopt;
      // Within the trigger range, but the target with it cannot exist: refuse, and say so once.
      state.infeasible_reported[infeasible] = true;
      event.to = FormationMode::kLeaderObstacle;
      event.obstacle = infeasible;
      event.cause = SwitchCause::kInfeasibleTarget;
      event.refused = true;
      const TargetObservation& o = obstacles[infeasible];
      const std::string seen =
          "obstacle seen at " + Distance(o.range) + " <= trigger " + Distance(config.trigger_range);
      event.reason = (leader.ok() ? InfeasibleText(LeaderObstacleDistance(leader, o), config, target)
                                  : std::string("infeasible_target: at the last sample of the leader")) +
                     "; not entered (" + seen + ")";
      return event;
    }
    event.to = FormationMode::kLeaderObstacle;
    event.obstacle = nearest;
    event.cause = SwitchCause::kTriggerRange;
    event.reason = "obstacle seen at " + Distance(obstacles[nearest].range) + " <= trigger " +
                   Distance(config.trigger_range);
  } else {
    const TargetObservation& o = obstacles[state.obstacle];
    if (o.status == SampleStatus::kOutOfView || o.status == SampleStatus::kOutOfRange) {
      event.cause = o.status == SampleStatus::kOutOfView ? SwitchCause::kOutOfView : SwitchCause::kOutOfRange;
      event.reason = std::string("obstacle ") + std::string(ToString(o.status));
    } else if (o.ok() && o.range > config.release_range) {
      event.cause = SwitchCause::kReleaseRange;
      event.reason = "obstacle at " + Distance(o.range) + " > release " + Distance(config.release_range);
    } else if (o.ok() && leader.ok() && state.feasibility[state.obstacle] == TargetFeasibility::kInfeasible) {
      event.cause = SwitchCause::kInfeasibleTarget;
      event.reason = InfeasibleText(LeaderObstacleDistance(leader, o), config, target);
      state.infeasible_reported[state.obstacle] = true;  // the release says it: no refusal follows
    } else {
      return std::nullopt;  // still close and feasible, or a dropout: no evidence it left
    }
    event.to = FormationMode::kLeaderFollower;
    event.obstacle = state.obstacle;
  }
  state.mode = event.to;
  state.obstacle = event.to == FormationMode::kLeaderObstacle ? event.obstacle : -1;
  state.since = t;
  return event;
}

}  // namespace formation
