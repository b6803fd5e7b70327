#include "formation/worlds/run_outputs.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "formation/core/format.h"
#include "formation/worlds/build_info.h"
#include "formation/worlds/output_file.h"

namespace formation {

void AppendNumber(std::string& out, double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

nlohmann::json JsonNumber(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }
nlohmann::json JsonNumber(const std::optional<double>& value) {
  if (!value.has_value()) return nullptr;
  return JsonNumber(value.value());
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  static std::atomic<unsigned> counter{0};
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  auto fail = [&](const std::string& what, int error) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": " + what + ": " + std::strerror(error));
  };
  const int fd = OpenFileForWriting(tmp);
  for (std::size_t done = 0; done < contents.size();) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : EIO;
      ::close(fd);
      fail("write failed", error);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    fail("write failed", error);
  }
  if (::close(fd) != 0) fail("write failed", errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot move the finished file into place", errno);
}

namespace {

bool IsAngle(const std::string& q) { return q == "psi"; }
std::string Unit(const std::string& q) { return IsAngle(q) ? "rad" : "m"; }
std::string RateUnit(const std::string& q) { return IsAngle(q) ? "rad/s" : "m/s"; }

// What q means, for column descriptions.
std::string Meaning(const std::string& q, const std::string& follower, const LinkRuntime& link) {
  if (q == "l") return "distance l from leader " + link.spec.leaders[0] + "'s axle centre to " + follower + "'s point C";
  if (q == "psi") return "bearing psi of " + follower + "'s point C seen from leader " + link.spec.leaders[0];
  return "distance " + q + " from " + follower + "'s point C";
}

void ModeColumns(std::vector<TableColumn>& c, const std::string& prefix, const std::string& follower,
                 const LinkRuntime& link, const ModeRuntime& mode, const std::string& which) {
  for (const std::string& q : mode.q_names)
    c.push_back({prefix + q, "number", Unit(q),
                 which + Meaning(q, follower, link) + ", as the follower's sensor measured it (the last sample its law used; "
                                                      "empty until the first)"});
  for (const std::string& q : mode.q_names)
    c.push_back({prefix + q + "_err", "number", Unit(q),
                 which + "measured " + q + " minus desired (empty until the first sample)"});
  for (const std::string& q : mode.q_names)
    c.push_back({prefix + q + "_err_true", "number", Unit(q),
                 which + "ground-truth " + q + " minus desired" +
                     (prefix.find(".avoid.") != std::string::npos ? " (0 while the mode is inactive)" : "")});
  for (const std::string& q : mode.q_names)
    c.push_back({prefix + q + "_rate", "number", RateUnit(q),
                 which + q + "' from the sensor's rate estimates, what the second-order law runs on (empty until "
                             "the sensor has two samples)"});
  for (const AdaptiveParameter& a : mode.controller->AdaptiveParameters())
    c.push_back({prefix + a.name, "number", a.unit, which + a.description});
}

}  // namespace

std::vector<TableColumn> LogColumns(const Simulation& sim) {
  std::vector<TableColumn> c = {{"t", "number", "s", "simulated time"}};
  for (const RobotSpec& r : sim.world().robots) {
    const std::string& n = r.body.name;
    const std::string what = r.obstacle ? "obstacle " : "robot ";
    c.push_back({n + ".x", "number", "m", what + n + ": x of the axle centre, ground truth"});
    c.push_back({n + ".y", "number", "m", what + n + ": y of the axle centre, ground truth"});
    c.push_back({n + ".theta", "number", "rad", what + n + ": heading, ground truth"});
    c.push_back({n + ".v", "number", "m/s", what + n + ": forward speed, ground truth"});
    c.push_back({n + ".w", "number", "rad/s", what + n + ": turning speed, ground truth"});
  }
  for (const LinkRuntime& link : sim.links()) {
    const std::string& follower = link.spec.follower;
    const std::string f = follower + ".";
    ModeColumns(c, f, follower, link, link.primary, "");
    if (link.avoid) {
      c.push_back({f + "mode", "string", "",
                   "the link's formation: leader-follower, or leader-obstacle while avoiding an obstacle"});
      c.push_back({f + "mode_reason", "string", "",
                   "cause of the latest switch or refused entry: trigger_range, out_of_view, out_of_range, "
                   "release_range or infeasible_target (empty until the first)"});
      c.push_back({f + "avoid.feasibility_margin", "number", "m",
                   "margin of the leader-obstacle target to infeasibility: the leader-obstacle distance from the "
                   "sensor's last sample, signed distance to the nearer end of [|l13 - l23|, l13 + l23] (< 0: no "
                   "triangle leader-obstacle-follower exists); of the obstacle avoided, in leader-follower mode of "
                   "the nearest one seen (empty unless the sample showed it and the leader)"});
      c.push_back({f + "avoid.singularity_margin", "number", "1",
                   "margin of the avoidance formation to the singularity of its G: |sin(g2 - g1)| = |det G| / d "
                   "from the sample the l-l law used (0: follower, leader and obstacle aligned; the law damps "
                   "G^-1 below its singular_sine); empty in leader-follower mode"});
      ModeColumns(c, f + "avoid.", follower, link, *link.avoid, "avoidance formation (l-l to leader and obstacle): ");
    }
    const bool velocity = link.primary.controller->command_mode() == Command::Mode::kVelocity;
    c.push_back({f + "u0", "number", velocity ? "m/s" : "m/s^2",
                 std::string("command: ") + (velocity ? "forward speed v" : "forward acceleration v'") + " of " +
                     follower + " decided at t"});
    c.push_back({f + "u1", "number", velocity ? "rad/s" : "rad/s^2",
                 std::string("command: ") + (velocity ? "turning speed w" : "turning acceleration w'") + " of " +
                     follower + " decided at t"});
    c.push_back({f + "status", "string", "",
                 "controller status: ok, hold, hold_no_sample, near_singular, too_close or non_finite"});
  }
  for (const EngineChannel& e : sim.engine().Channels()) c.push_back({e.name, "number", e.unit, e.description});
  return c;
}

std::vector<std::string> CsvLogger::Header(const Simulation& sim) {
  std::vector<std::string> names;
  for (const TableColumn& c : LogColumns(sim)) names.push_back(c.name);
  return names;
}

CsvLogger::CsvLogger(const Simulation& sim, std::FILE* file, std::string path) : file_(file), path_(std::move(path)) {
  const double per_log = 1.0 / (sim.world().log_rate * sim.world().time_step);
  stride_ = std::max<long long>(1, std::llround(per_log));
  buffer_ = CsvHeader(LogColumns(sim));
}

void CsvLogger::Flush() {
  if (!file_ || buffer_.empty()) return;
  errno = 0;
  if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    const int error = errno;
    throw std::runtime_error(path_ + ": write failed: " + (error ? std::strerror(error) : "short write"));
  }
  buffer_.clear();
}

void CsvLogger::Observe(const Simulation& sim) {
  // Every stride-th tick, and the tick that stopped a run.
  if (sim.tick_index() % stride_ != 0 && !sim.outcome().stopped()) return;
  std::string& s = buffer_;
  AppendNumber(s, sim.time());
  auto num = [&s](double v) {
    s.push_back(',');
    AppendNumber(s, v);
  };
  auto maybe = [&](bool present, double v) {
    s.push_back(',');
    if (present) AppendNumber(s, v);
  };
  const Engine& e = sim.engine();
  for (int i = 0; i < e.num_bodies(); ++i) {
    const BodyState b = e.State(i);
    num(b.pose.x);
    num(b.pose.y);
    num(b.pose.theta);
    num(b.v);
    num(b.w);
  }
  auto mode_cells = [&](const ModeRuntime& mode) {
    for (Eigen::Index k = 0; k < mode.q_measured.size(); ++k) maybe(mode.measured, mode.q_measured(k));
    for (Eigen::Index k = 0; k < mode.error_measured.size(); ++k) maybe(mode.measured, mode.error_measured(k));
    for (Eigen::Index k = 0; k < mode.error_true.size(); ++k) num(mode.error_true(k));
    for (Eigen::Index k = 0; k < mode.error_true.size(); ++k)
      maybe(mode.rate_measured && k < mode.q_rate.size(), k < mode.q_rate.size() ? mode.q_rate(k) : 0.0);
    for (std::size_t k = 0; k < mode.adaptive_names.size(); ++k) num(mode.state.adaptive(static_cast<int>(k)));
  };
  for (const LinkRuntime& link : sim.links()) {
    mode_cells(link.primary);
    if (link.avoid) {
      s.push_back(',');
      s.append(ToString(link.switching.mode));
      s.push_back(',');
      if (link.last_cause) s.append(ToString(*link.last_cause));
      maybe(link.feasibility_margin.has_value(), link.feasibility_margin.value_or(0.0));
      maybe(link.singularity_margin.has_value(), link.singularity_margin.value_or(0.0));
      mode_cells(*link.avoid);
    }
    num(link.command.a);
    num(link.command.b);
    s.push_back(',');
    s.append(ToString(link.status));
  }
  sim.engine().ReadChannels(channels_);
  for (double v : channels_) num(v);
  s.push_back('\n');
  if (file_ && s.size() > (1u << 20)) Flush();
}

std::vector<double> SettlingTolerance(const ModeRuntime& mode, const SensorConfig& sensor,
                                      const MetricsSettings& metrics) {
  std::vector<double> tolerance(mode.q_names.size());
  for (std::size_t k = 0; k < mode.q_names.size(); ++k) {
    const std::string& q = mode.q_names[k];
    auto given = metrics.settling_tolerance.find(q);
    if (given != metrics.settling_tolerance.end()) {
      tolerance[k] = given->second;
      continue;
    }
    double resolution = 0.0, floor = 0.0;
    if (IsAngle(q)) {
      // psi = bearing + pi - relative heading.
      resolution = 3.0 * std::hypot(sensor.noise_sigma.bearing, sensor.noise_sigma.heading) +
                   std::abs(sensor.bias.bearing - sensor.bias.heading);
      floor = 1e-3;
    } else {
      resolution = 3.0 * sensor.noise_sigma.range + std::abs(sensor.bias.range);
      floor = 1e-3 * std::abs(mode.desired(static_cast<Eigen::Index>(k)));
    }
    tolerance[k] = std::max(resolution, floor);
  }
  return tolerance;
}

MetricsObserver::MetricsObserver(const Simulation& sim)
    : dt_(sim.world().time_step), fraction_(sim.world().metrics.settling_fraction) {
  for (const LinkRuntime& link : sim.links()) {
    Link m;
    m.channels.resize(link.avoid ? 2 : 1);
    const SensorConfig& sensor = link.sensor->config();
    auto setup = [&](Channel& c, const ModeRuntime& mode) {
      c.tolerance = SettlingTolerance(mode, sensor, sim.world().metrics);
      c.c_.resize(mode.q_names.size());
      for (std::size_t k = 0; k < mode.q_names.size(); ++k)
        c.floor.push_back(IsAngle(mode.q_names[k]) ? 1e-3
                                                   : 1e-3 * std::abs(mode.desired(static_cast<Eigen::Index>(k))));
    };
    setup(m.channels[0], link.primary);
    if (link.avoid) setup(m.channels[1], *link.avoid);
    links_.push_back(std::move(m));
  }
}

void MetricsObserver::Channel::Add(double t, double dt, const FormationVector& error, double fraction) {
  if (samples == 0) first_active = t;
  for (std::size_t k = 0; k < c_.size(); ++k) {
    Component& c = c_[k];
    const double e = error(static_cast<Eigen::Index>(k));
    if (samples == 0) {
      c.initial = e;
      c.tolerance = tolerance[k];
      c.band = std::max(fraction * std::abs(e), tolerance[k]);
    }
    c.outside_now = !(std::abs(e) <= c.band);  // NaN is outside
    if (c.outside_now) c.last_outside = t;
    else if (c.entered_band < 0.0) c.entered_band = t;
    // Overshoot: how far the error goes past zero, to the far side of its start.
    c.overshoot = std::max(c.overshoot, c.initial >= 0.0 ? -e : e);
    c.final = e;
    c.sum_sq += e * e;
    c.iae += std::abs(e) * dt;
    c.max_abs = std::max(c.max_abs, std::abs(e));
  }
  ++samples;
}

nlohmann::json MetricsObserver::Channel::Json(const std::vector<std::string>& names) const {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t k = 0; k < c_.size(); ++k) {
    const Component& c = c_[k];
    const double rms = samples ? std::sqrt(c.sum_sq / static_cast<double>(samples)) : 0.0;
    // Relative to the initial error, or to the floor for a start inside the band.
    const double overshoot_pct = 100.0 * c.overshoot / std::max(std::abs(c.initial), floor[k]);
    const nlohmann::json settling = c.outside_now ? nlohmann::json() : nlohmann::json(std::max(0.0, c.last_outside));
    j[names[k]] = {
        {"initial", JsonNumber(c.initial)},
        {"tolerance", JsonNumber(c.tolerance)},
        {"band", JsonNumber(c.band)},
        {"settling_time", settling},
        {"entered_band", c.entered_band < 0.0 ? nlohmann::json() : nlohmann::json(c.entered_band)},
        {"overshoot", JsonNumber(c.overshoot)},
        {"overshoot_percent", JsonNumber(overshoot_pct)},
        {"final", JsonNumber(c.final)},
        {"rms", JsonNumber(rms)},
        {"iae", JsonNumber(c.iae)},
        {"max_abs", JsonNumber(c.max_abs)},
    };
  }
  return j;
}

std::optional<double> MetricsObserver::Channel::settling_time() const {
  if (samples == 0) return std::nullopt;
  double t = 0.0;
  for (const Component& c : c_) {
    if (c.outside_now) return std::nullopt;
    t = std::max(t, c.last_outside);
  }
  return t;
}

void MetricsObserver::Observe(const Simulation& sim) {
  const double t = sim.time();
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const LinkRuntime& link = sim.links()[i];
    Link& m = links_[i];
    m.channels[0].Add(t, dt_, link.primary.error_true, fraction_);
    if (link.avoiding()) {
      m.channels[1].Add(t, dt_, link.avoid->error_true, fraction_);
      if (link.feasibility_margin && (m.min_feasibility_t < 0.0 || *link.feasibility_margin < m.min_feasibility)) {
        m.min_feasibility = *link.feasibility_margin;
        m.min_feasibility_t = t;
      }
      if (link.singularity_margin && (m.min_singularity_t < 0.0 || *link.singularity_margin < m.min_singularity)) {
        m.min_singularity = *link.singularity_margin;
        m.min_singularity_t = t;
      }
    }
    m.peak_a = std::max(m.peak_a, std::abs(link.command.a));
    m.peak_b = std::max(m.peak_b, std::abs(link.command.b));
    m.effort += (link.command.a * link.command.a + link.command.b * link.command.b) * dt_;
    if (link.saturated) m.saturated_time += dt_;
    ++m.status_counts[static_cast<int>(link.status)];
    if (m.first_sample < 0.0 && link.primary.measured) m.first_sample = t;
  }
  sim.engine().ReadChannels(channels_);
  if (channel_stats_.size() != channels_.size()) channel_stats_.assign(channels_.size(), ChannelStats{});
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    ChannelStats& c = channel_stats_[i];
    c.sum_abs += std::abs(channels_[i]);
    c.max_abs = std::max(c.max_abs, std::abs(channels_[i]));
    ++c.samples;
  }
}

nlohmann::json MetricsObserver::Summary(const Simulation& sim) const {
  nlohmann::json links = nlohmann::json::array();
  std::vector<std::string> unsensed;
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const LinkRuntime& rt = sim.links()[i];
    const Link& m = links_[i];
    nlohmann::json j;
    j["follower"] = rt.spec.follower;
    j["leaders"] = rt.spec.leaders;
    j["model"] = rt.spec.kind == FormationKind::kLPsi ? "l-psi" : rt.spec.kind == FormationKind::kLL ? "l-l" : "graph";
    j["controller"] = rt.spec.controller.type();
    j["variant"] = rt.spec.controller.variant();
    j["oracle"] = rt.primary.controller->uses_oracle();
    j["desired"] = rt.spec.kind == FormationKind::kGraph ? nlohmann::json(rt.spec.distances)
                                                         : nlohmann::json({rt.spec.desired(0), rt.spec.desired(1)});
    j["sensed"] = m.first_sample >= 0.0;
    j["first_sample"] = m.first_sample >= 0.0 ? nlohmann::json(m.first_sample) : nlohmann::json();
    if (m.first_sample < 0.0) unsensed.push_back(rt.spec.follower);
    j["errors"] = m.channels[0].Json(rt.primary.q_names);
    j["settling_time"] = JsonNumber(m.channels[0].settling_time());
    j["settled"] = m.channels[0].settling_time().has_value();
    j["peak_command"] = {{"u0", JsonNumber(m.peak_a)}, {"u1", JsonNumber(m.peak_b)}};
    j["control_effort"] = JsonNumber(m.effort);
    j["saturation_time"] = m.saturated_time;
    nlohmann::json counts = nlohmann::json::object();
    for (int s = 0; s < 8; ++s)
      if (m.status_counts[s]) counts[std::string(ToString(static_cast<ControlStatus>(s)))] = m.status_counts[s];
    j["status_counts"] = counts;
    j["switch_count"] = rt.switches.size();
    if (rt.avoid) {
      auto events = [&](const std::vector<SwitchEvent>& list) {
        nlohmann::json out = nlohmann::json::array();
        for (const SwitchEvent& e : list)
          out.push_back({{"t", e.t},
                         {"to", ToString(e.to)},
                         {"obstacle", rt.spec.avoid->obstacles[e.obstacle]},
                         {"cause", ToString(e.cause)},
                         {"reason", e.reason}});
        return out;
      };
      j["switches"] = events(rt.switches);
      j["refusal_count"] = rt.refusals.size();
      j["refusals"] = events(rt.refusals);
      const Channel& a = m.channels[1];
      nlohmann::json avoid;
      avoid["controller"] = rt.spec.avoid->controller.type();
      avoid["variant"] = rt.spec.avoid->controller.variant();
      avoid["desired"] = {rt.spec.avoid->desired(0), rt.spec.avoid->desired(1)};
      avoid["time_active"] = static_cast<double>(a.samples) * dt_;
      avoid["feasibility_margin"] = rt.spec.avoid->switching.feasibility_margin;
      auto at = [](double t) { return t >= 0.0 ? nlohmann::json(t) : nlohmann::json(); };
      avoid["min_feasibility_margin"] = m.min_feasibility_t >= 0.0 ? JsonNumber(m.min_feasibility) : nlohmann::json();
      avoid["min_feasibility_margin_at"] = at(m.min_feasibility_t);
      avoid["min_singularity_margin"] = m.min_singularity_t >= 0.0 ? JsonNumber(m.min_singularity) : nlohmann::json();
      avoid["min_singularity_margin_at"] = at(m.min_singularity_t);
      if (a.samples) {
        avoid["first_active"] = a.first_active;
        avoid["errors"] = a.Json(rt.avoid->q_names);
        const std::optional<double> settled = a.settling_time();
        avoid["settling_time_after_switch"] =
            settled ? nlohmann::json(std::max(0.0, *settled - a.first_active)) : nlohmann::json();
      }
      j["avoid"] = avoid;
    }
    links.push_back(j);
  }
  const WorldSpec& w = sim.world();
  const RunOutcome& outcome = sim.outcome();
  nlohmann::json summary;
  if (outcome.stopped()) {
    summary["status"] = ToString(outcome.status);
    summary["stopped_at"] = outcome.t;
    summary["detail"] = outcome.detail;
  } else if (!unsensed.empty()) {
    std::string names;
    for (const std::string& n : unsensed) names += (names.empty() ? "" : ", ") + n;
    summary["status"] = "never_sensed";
    summary["stopped_at"] = nullptr;
    summary["detail"] = "no usable sample of the leaders ever reached the law of " + names;
  } else {
    summary["status"] = "ok";
    summary["stopped_at"] = nullptr;
    summary["detail"] = "";
  }
  summary["world"] = w.source;
  // Where the world file is, so its relative paths resolve from any working directory later (formation render).
  if (std::error_code ec; std::filesystem::is_regular_file(w.source, ec))
    summary["world_path"] = std::filesystem::absolute(w.source, ec).lexically_normal().string();
  summary["engine"] = w.engine;
  summary["seed"] = std::to_string(w.seed);  // a string: JSON readers that use doubles would lose bits
  summary["time_step"] = w.time_step;
  summary["duration"] = sim.time();
  summary["planned_duration"] = w.duration;
  summary["steps"] = sim.tick_index();
  nlohmann::json metrics;
  metrics["settling_fraction"] = w.metrics.settling_fraction;
  metrics["settling_tolerance"] = nlohmann::json::object();
  for (const auto& [q, v] : w.metrics.settling_tolerance) metrics["settling_tolerance"][q] = v;
  metrics["max_error"] = nlohmann::json::object();
  for (const auto& [q, v] : w.metrics.max_error) metrics["max_error"][q] = v;
  metrics["max_tilt"] = w.metrics.max_tilt;
  summary["metrics"] = metrics;
  summary["build"] = BuildJson();
  summary["links"] = links;
  const std::vector<EngineChannel> engine_channels = sim.engine().Channels();
  if (!engine_channels.empty()) {
    nlohmann::json channels = nlohmann::json::object();
    for (std::size_t i = 0; i < engine_channels.size() && i < channel_stats_.size(); ++i) {
      const ChannelStats& c = channel_stats_[i];
      channels[engine_channels[i].name] = {
          {"mean_abs", JsonNumber(c.samples ? c.sum_abs / static_cast<double>(c.samples) : 0.0)},
          {"max_abs", JsonNumber(c.max_abs)},
          {"unit", engine_channels[i].unit}};
    }
    summary["engine_channels"] = channels;
  }
  return summary;
}

std::string SettlingText(const nlohmann::json& link) {
  auto number = [](const nlohmann::json& v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%.3g", v.is_number() ? v.get<double>() : std::nan(""));
    return std::string(buffer);
  };
  if (link.value("settled", false) && link["settling_time"].is_number()) {
    char buffer[48];
    std::snprintf(buffer, sizeof buffer, "settled at %.3f s", link["settling_time"].get<double>());
    return buffer;
  }
  // The component farthest outside its band, relative to the band.
  std::string name;
  double worst = -1.0;
  for (const auto& [q, e] : link["errors"].items()) {
    if (e["settling_time"].is_number()) continue;
    const double f = e["final"].is_number() ? std::abs(e["final"].get<double>()) : INFINITY;
    const double band = e["band"].is_number() ? e["band"].get<double>() : 0.0;
    const double ratio = band > 0.0 ? f / band : f;
    if (ratio > worst || name.empty()) {
      worst = ratio;
      name = q;
    }
  }
  if (name.empty()) return "not settled";
  const nlohmann::json& e = link["errors"][name];
  const std::string error = e["final"].is_number() ? number(std::abs(e["final"].get<double>())) : "not finite";
  return "not settled (error " + error + " at the end, outside the " + name + " band of " + number(e["band"]) + ")";
}

}  // namespace formation
