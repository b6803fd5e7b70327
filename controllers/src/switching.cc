#include "formation/controllers/switching.h"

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

}  // namespace

std::string_view ToString(FormationMode mode) {
  return mode == FormationMode::kLeaderFollower ? "leader_follower" : "leader_obstacle";
}

void ValidateSwitchingConfig(const SwitchingConfig& c) {
  if (!(c.trigger_range > 0.0) || !std::isfinite(c.trigger_range))
    throw std::invalid_argument("trigger_range = " + FormatNumber(c.trigger_range) + ": expected a value > 0");
  if (!(c.release_range > c.trigger_range))
    throw std::invalid_argument("release_range = " + FormatNumber(c.release_range) +
                                ": expected a value > trigger_range (" + FormatNumber(c.trigger_range) + ")");
  if (!(c.min_dwell >= 0.0) || !std::isfinite(c.min_dwell))
    throw std::invalid_argument("min_dwell = " + FormatNumber(c.min_dwell) + ": expected a value >= 0");
}

std::optional<SwitchEvent> UpdateSwitching(const SwitchingConfig& config, double t,
                                           std::span<const TargetObservation> obstacles, SwitchingState& state) {
  if (t - state.since < config.min_dwell) return std::nullopt;
  SwitchEvent event;
  event.t = t;
  if (state.mode == FormationMode::kLeaderFollower) {
    int nearest = -1;
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const TargetObservation& o = obstacles[i];
      if (o.ok() && o.range <= config.trigger_range && (nearest < 0 || o.range < obstacles[nearest].range))
        nearest = static_cast<int>(i);
    }
    if (nearest < 0) return std::nullopt;
    event.to = FormationMode::kLeaderObstacle;
    event.obstacle = nearest;
    event.reason = "obstacle seen at " + Distance(obstacles[nearest].range) + " <= trigger " +
                   Distance(config.trigger_range);
  } else {
    const TargetObservation& o = obstacles[state.obstacle];
    if (o.status == SampleStatus::kOutOfView || o.status == SampleStatus::kOutOfRange) {
      event.reason = std::string("obstacle ") + std::string(ToString(o.status));
    } else if (o.ok() && o.range > config.release_range) {
      event.reason = "obstacle at " + Distance(o.range) + " > release " + Distance(config.release_range);
    } else {
      return std::nullopt;  // still close, or a dropout: no evidence it left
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
