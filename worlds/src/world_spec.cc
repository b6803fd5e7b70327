#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>

#include "formation/core/format.h"
#include "formation/worlds/world_file.h"
#include "formation/worlds/world_spec.h"

namespace formation {

ControllerSpec FirstOrderControllerSpec(FirstOrderVariant variant, const FirstOrderGains& gains) {
  return {"first_order", std::make_shared<FirstOrderConfig>(variant, gains)};
}
ControllerSpec SecondOrderControllerSpec(SecondOrderVariant variant, const SecondOrderGains& gains) {
  return {"second_order", std::make_shared<SecondOrderConfig>(variant, gains)};
}
ControllerSpec DesaiControllerSpec(const DesaiGains& gains) { return {"desai", std::make_shared<DesaiConfig>(gains)}; }

std::unique_ptr<Controller> ControllerSpec::Make(const LinkContext& link) const {
  if (!config_) throw std::invalid_argument("no controller given");
  std::unique_ptr<Controller> controller = config_->Make(link);
  if (!controller) throw std::invalid_argument("law '" + type_ + "' built no controller");
  if (config_->AdaptiveNames().size() > static_cast<std::size_t>(ControllerState::kMaxAdaptive))
    throw std::invalid_argument("law '" + type_ + "' declares more than " +
                                std::to_string(ControllerState::kMaxAdaptive) + " adaptive parameters");
  return controller;
}

namespace {

// Robot and obstacle names become log columns (NAME.x, ...): letters,
// digits, '_' and '-', at most 64 characters.
constexpr std::size_t kMaxNameLength = 64;
bool ValidName(const std::string& name) {
  if (name.empty() || name.size() > kMaxNameLength) return false;
  for (const char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
      return false;
  return true;
}

// "FILE:LINE: " ("FILE: " without a line).
std::string Where(const std::string& file, int line) {
  std::string s = file;
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
  }
  s += ": ";
  return s;
}

}  // namespace

void ValidateWorld(const WorldSpec& w) {
  auto where = [&](int line) { return Where(w.source, line); };
  std::map<std::string, int> index;
  for (std::size_t i = 0; i < w.robots.size(); ++i) {
    const RobotSpec& r = w.robots[i];
    if (r.body.name.empty()) throw WorldError(where(r.line) + "robots[" + std::to_string(i) + "]: empty name");
    if (!ValidName(r.body.name))
      throw WorldError(where(r.line) + (r.obstacle ? "obstacle" : "robot") + " name '" + r.body.name +
                       "' is not a valid name: use 1 to 64 letters, digits, '_' or '-' (names become log columns "
                       "such as NAME.x)");
    if (!index.emplace(r.body.name, static_cast<int>(i)).second)
      throw WorldError(where(r.line) + "robot '" + r.body.name + "' is declared twice");
  }
  if (w.robots.empty()) throw WorldError(where(0) + "robots: at least one robot is needed");

  std::map<std::string, std::vector<std::string>> leaders_of;
  for (const LinkSpec& link : w.links) {
    const std::string at = where(link.line) + "formation link of '" + link.follower + "': ";
    auto f = index.find(link.follower);
    if (f == index.end()) throw WorldError(at + "unknown follower '" + link.follower + "'");
    const RobotSpec& follower = w.robots[f->second];
    // A graph link's neighbours see each other both ways: not a leader chain.
    const std::vector<std::string> chain = link.kind == FormationKind::kGraph ? std::vector<std::string>{} : link.leaders;
    if (!leaders_of.emplace(link.follower, chain).second)
      throw WorldError(at + "the robot already follows another link; a follower keeps one link");
    if (follower.trajectory)
      throw WorldError(at + "the robot has a trajectory and cannot also be a follower");
    if (!follower.sensor)
      throw WorldError(at + "the follower has no sensor (add a 'sensor:' map to robot '" + link.follower + "')");
    if (!(follower.d >= kMinOffset))
      throw WorldError(at + "the follower needs a sensor offset d >= " + FormatNumber(kMinOffset) + " m (robot '" +
                       link.follower + "', d = " + FormatNumber(follower.d) + ")");
    if (link.kind == FormationKind::kGraph) {
      if (link.leaders.empty() || link.distances.size() != link.leaders.size())
        throw WorldError(at + "a graph link needs at least one neighbour and one desired distance per neighbour");
      if (link.leaders.size() > static_cast<std::size_t>(RelativeMeasurement::kMaxTargets))
        throw WorldError(at + "at most " + std::to_string(RelativeMeasurement::kMaxTargets) + " neighbours");
      std::set<std::string> seen;
      for (const std::string& n : link.leaders)
        if (!seen.insert(n).second) throw WorldError(at + "neighbour '" + n + "' is listed twice");
    } else {
      const std::size_t expected = link.kind == FormationKind::kLPsi ? 1 : 2;
      if (link.leaders.size() != expected) throw WorldError(at + "wrong number of leaders");
    }
    for (const std::string& leader : link.leaders) {
      if (!index.count(leader)) {
        std::string known;
        for (const auto& [name, i] : index) known += (known.empty() ? "" : ", ") + name;
        throw WorldError(at + "unknown leader '" + leader + "' (robots: " + known + ")");
      }
      if (leader == link.follower)
        throw WorldError(at + (link.kind == FormationKind::kGraph ? "a robot cannot be its own neighbour"
                                                                   : "a robot cannot follow itself"));
    }
    if (link.kind == FormationKind::kLL && link.leaders[0] == link.leaders[1])
      throw WorldError(at + "the two leaders must be different robots");
    for (const std::string& leader : link.leaders)
      if (w.robots[index[leader]].obstacle)
        throw WorldError(at + "'" + leader + "' is an obstacle, not a " +
                         (link.kind == FormationKind::kGraph ? "neighbour" : "leader"));
    if (link.avoid) {
      if (link.kind != FormationKind::kLPsi)
        throw WorldError(at + "avoid: obstacle switching needs an l-psi link (one leader)");
      if (link.avoid->obstacles.empty()) throw WorldError(at + "avoid: name at least one obstacle");
      try {
        ValidateSwitchingConfig(link.avoid->switching, link.avoid->target());
      } catch (const std::invalid_argument& e) {
        throw WorldError(at + "avoid: " + e.what());
      }
      if (1 + link.avoid->obstacles.size() > static_cast<std::size_t>(RelativeMeasurement::kMaxTargets))
        throw WorldError(at + "avoid: at most " + std::to_string(RelativeMeasurement::kMaxTargets - 1) +
                         " obstacles per link");
      for (const std::string& o : link.avoid->obstacles) {
        auto it = index.find(o);
        if (it == index.end()) throw WorldError(at + "avoid: unknown obstacle '" + o + "'");
        if (o == link.follower || o == link.leaders[0])
          throw WorldError(at + "avoid: '" + o + "' is the follower or its leader");
      }
    }
  }
  for (const RobotSpec& r : w.robots)
    if (r.obstacle && leaders_of.count(r.body.name))
      throw WorldError(where(r.line) + "obstacle '" + r.body.name + "' cannot be a follower");
  // The formation graph must be acyclic: one depth-first walk up the leader
  // links, each robot finished once (linear in robots and links; a walk from
  // every follower would be quadratic on a chain and exponential on a ladder
  // of l-l links, whose paths multiply).
  enum class Mark { kOnPath, kDone };
  std::map<std::string, Mark> mark;
  std::vector<std::string> path;
  std::function<void(const std::string&)> visit = [&](const std::string& name) {
    auto [m, fresh] = mark.emplace(name, Mark::kOnPath);
    if (!fresh) {
      if (m->second == Mark::kDone) return;
      std::set<std::string> involved(std::find(path.begin(), path.end(), name), path.end());
      std::string cycle;
      for (const std::string& n : involved) cycle += (cycle.empty() ? "" : ", ") + n;
      throw WorldError(where(0) + "formation: the leader graph has a cycle through '" + name +
                       "' (robots involved: " + cycle + ")");
    }
    auto it = leaders_of.find(name);
    if (it != leaders_of.end()) {
      path.push_back(name);
      for (const std::string& leader : it->second) visit(leader);
      path.pop_back();
    }
    m->second = Mark::kDone;
  };
  for (const auto& [start, unused] : leaders_of) visit(start);
}

std::vector<std::string> WorldWarnings(const WorldSpec& w) {
  std::vector<std::string> warnings;
  std::set<std::string> followers;
  for (const LinkSpec& link : w.links) followers.insert(link.follower);
  for (const RobotSpec& r : w.robots) {
    if (!r.sensor || !followers.count(r.body.name)) continue;
    const std::string at = Where(w.source, r.line) + "robot '" + r.body.name + "': ";
    if (r.sensor->latency >= w.duration)
      warnings.push_back(at + "sensor.latency " + FormatNumber(r.sensor->latency) +
                         " s is not shorter than the run (duration " + FormatNumber(w.duration) +
                         " s): no sample can reach its law in time, and the run will end as never_sensed");
    if (r.sensor->dropout_probability >= 1.0)
      warnings.push_back(at + "sensor.dropout 1: every sample is lost, and the run will end as never_sensed");
  }
  // Near either end of the feasible interval leader, C and obstacle are nearly aligned, and the sensor's
  // leader-obstacle distance is about r1 + r2 or |r1 - r2|: its noise is sqrt(2) sigma_range.
  for (const LinkSpec& link : w.links) {
    if (!link.avoid) continue;
    for (const RobotSpec& r : w.robots) {
      if (r.body.name != link.follower || !r.sensor) continue;
      const double noise = 3.0 * std::sqrt(2.0) * r.sensor->noise_sigma.range;
      if (link.avoid->switching.feasibility_margin < noise)
        warnings.push_back(Where(w.source, link.line) + "formation link of '" + link.follower +
                           "': avoid.feasibility_margin " + FormatNumber(link.avoid->switching.feasibility_margin) +
                           " is below the noise of the sensor's leader-obstacle distance (3 sqrt(2) sigma_range = " +
                           FormatNumber(noise) + "): near the ends of the feasible interval only min_dwell keeps the "
                           "mode from switching back and forth");
    }
  }
  return warnings;
}

}  // namespace formation
