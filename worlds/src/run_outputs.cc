#include "formation/worlds/run_outputs.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace formation {

void AppendNumber(std::string& out, double value) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, ec == std::errc() ? end : buffer);
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw std::runtime_error(tmp + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path + ": cannot move the finished file into place");
  }
}

namespace {

void ModeHeader(std::vector<std::string>& h, const std::string& prefix, const ModeRuntime& mode) {
  for (const std::string& q : mode.q_names) h.push_back(prefix + q);
  for (const std::string& q : mode.q_names) h.push_back(prefix + q + "_err");
  for (const std::string& q : mode.q_names) h.push_back(prefix + q + "_err_true");
  for (const std::string& a : mode.adaptive_names) h.push_back(prefix + a);
}

}  // namespace

std::vector<std::string> CsvLogger::Header(const Simulation& sim) {
  std::vector<std::string> h = {"t"};
  for (const RobotSpec& r : sim.world().robots)
    for (const char* f : {".x", ".y", ".theta", ".v", ".w"}) h.push_back(r.body.name + f);
  for (const LinkRuntime& link : sim.links()) {
    const std::string f = link.spec.follower + ".";
    ModeHeader(h, f, link.primary);
    if (link.avoid) {
      h.push_back(f + "mode");
      ModeHeader(h, f + "avoid.", *link.avoid);
    }
    h.push_back(f + "u0");
    h.push_back(f + "u1");
    h.push_back(f + "status");
  }
  for (const std::string& c : sim.engine().ChannelNames()) h.push_back(c);
  return h;
}

CsvLogger::CsvLogger(const Simulation& sim, std::FILE* file) : file_(file) {
  const double per_log = 1.0 / (sim.world().log_rate * sim.world().time_step);
  stride_ = std::max<long long>(1, std::llround(per_log));
  const std::vector<std::string> header = Header(sim);
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i) buffer_.push_back(',');
    buffer_.append(header[i]);
  }
  buffer_.push_back('\n');
}

void CsvLogger::Flush() {
  if (!file_ || buffer_.empty()) return;
  if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size())
    throw std::runtime_error("writing the log failed");
  buffer_.clear();
}

void CsvLogger::Observe(const Simulation& sim) {
  if (sim.tick_index() % stride_ != 0) return;
  std::string& s = buffer_;
  AppendNumber(s, sim.time());
  auto num = [&s](double v) {
    s.push_back(',');
    AppendNumber(s, v);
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
    num(mode.q_measured(0));
    num(mode.q_measured(1));
    num(mode.error_measured(0));
    num(mode.error_measured(1));
    num(mode.error_true(0));
    num(mode.error_true(1));
    for (std::size_t k = 0; k < mode.adaptive_names.size(); ++k) num(mode.state.adaptive(static_cast<int>(k)));
  };
  for (const LinkRuntime& link : sim.links()) {
    mode_cells(link.primary);
    if (link.avoid) {
      s.push_back(',');
      s.append(ToString(link.switching.mode));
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

namespace {

// The tightest settling band per component: 0.1 % of a desired distance,
// 1 mrad for a bearing, so that a component that starts (nearly) settled is
// judged against a meaningful band rather than 2 % of nothing.
Eigen::Vector2d BandFloor(const ModeRuntime& mode) {
  return {1e-3 * std::abs(mode.desired(0)),
          mode.kind == FormationKind::kLPsi ? 1e-3 : 1e-3 * std::abs(mode.desired(1))};
}

}  // namespace

MetricsObserver::MetricsObserver(const Simulation& sim) : dt_(sim.world().time_step) {
  for (const LinkRuntime& link : sim.links()) {
    Link m;
    m.channels.resize(link.avoid ? 2 : 1);
    m.channels[0].floor = BandFloor(link.primary);
    if (link.avoid) m.channels[1].floor = BandFloor(*link.avoid);
    links_.push_back(std::move(m));
  }
}

void MetricsObserver::Channel::Add(double t, double dt, const Eigen::Vector2d& error) {
  if (samples == 0) first_active = t;
  for (int k = 0; k < 2; ++k) {
    Component& c = c_[k];
    const double e = error(k);
    if (samples == 0) {
      c.initial = e;
      c.band = std::max(0.02 * std::abs(e), floor(k));  // 2 % of the initial error
    }
    if (std::abs(e) > c.band) c.last_outside = t;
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
  for (int k = 0; k < 2; ++k) {
    const Component& c = c_[k];
    const double rms = samples ? std::sqrt(c.sum_sq / static_cast<double>(samples)) : 0.0;
    // Relative to the initial error, or to the band's floor for a start inside it.
    const double overshoot_pct = 100.0 * c.overshoot / std::max(std::abs(c.initial), floor(k));
    j[names[k]] = {
        {"initial", c.initial}, {"settling_time", c.last_outside}, {"band", c.band},
        {"entered_band", c.entered_band},
        {"overshoot", c.overshoot}, {"overshoot_percent", overshoot_pct}, {"final", c.final},
        {"rms", rms}, {"iae", c.iae}, {"max_abs", c.max_abs},
    };
  }
  return j;
}

double MetricsObserver::Channel::settling_time() const { return std::max(c_[0].last_outside, c_[1].last_outside); }

void MetricsObserver::Observe(const Simulation& sim) {
  const double t = sim.time();
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const LinkRuntime& link = sim.links()[i];
    Link& m = links_[i];
    m.channels[0].Add(t, dt_, link.primary.error_true);
    if (link.avoiding()) m.channels[1].Add(t, dt_, link.avoid->error_true);
    m.peak_a = std::max(m.peak_a, std::abs(link.command.a));
    m.peak_b = std::max(m.peak_b, std::abs(link.command.b));
    m.effort += (link.command.a * link.command.a + link.command.b * link.command.b) * dt_;
    if (link.saturated) m.saturated_time += dt_;
    ++m.status_counts[static_cast<int>(link.status)];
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
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const LinkRuntime& rt = sim.links()[i];
    const Link& m = links_[i];
    nlohmann::json j;
    j["follower"] = rt.spec.follower;
    j["leaders"] = rt.spec.leaders;
    j["model"] = rt.spec.kind == FormationKind::kLPsi ? "l-psi" : "l-l";
    j["controller"] = rt.spec.controller.type();
    j["variant"] = rt.spec.controller.variant();
    j["oracle"] = rt.primary.controller->uses_oracle();
    j["desired"] = {rt.spec.desired(0), rt.spec.desired(1)};
    j["errors"] = m.channels[0].Json(rt.primary.q_names);
    j["settling_time"] = m.channels[0].settling_time();
    j["peak_command"] = {{"u0", m.peak_a}, {"u1", m.peak_b}};
    j["control_effort"] = m.effort;
    j["saturation_time"] = m.saturated_time;
    nlohmann::json counts = nlohmann::json::object();
    for (int s = 0; s < 8; ++s)
      if (m.status_counts[s]) counts[std::string(ToString(static_cast<ControlStatus>(s)))] = m.status_counts[s];
    j["status_counts"] = counts;
    j["switch_count"] = rt.switches.size();
    if (rt.avoid) {
      nlohmann::json switches = nlohmann::json::array();
      for (const SwitchEvent& e : rt.switches)
        switches.push_back({{"t", e.t},
                            {"to", ToString(e.to)},
                            {"obstacle", rt.spec.avoid->obstacles[e.obstacle]},
                            {"reason", e.reason}});
      j["switches"] = switches;
      const Channel& a = m.channels[1];
      nlohmann::json avoid;
      avoid["controller"] = rt.spec.avoid->controller.type();
      avoid["variant"] = rt.spec.avoid->controller.variant();
      avoid["desired"] = {rt.spec.avoid->desired(0), rt.spec.avoid->desired(1)};
      avoid["time_active"] = static_cast<double>(a.samples) * dt_;
      if (a.samples) {
        avoid["first_active"] = a.first_active;
        avoid["errors"] = a.Json(rt.avoid->q_names);
        avoid["settling_time_after_switch"] = a.settling_time() - a.first_active;
      }
      j["avoid"] = avoid;
    }
    links.push_back(j);
  }
  nlohmann::json summary;
  summary["world"] = sim.world().source;
  // Where the world file is, so its relative paths resolve from any working directory later (formation render).
  if (std::error_code ec; std::filesystem::is_regular_file(sim.world().source, ec))
    summary["world_path"] = std::filesystem::absolute(sim.world().source, ec).lexically_normal().string();
  summary["engine"] = sim.world().engine;
  summary["seed"] = sim.world().seed;
  summary["time_step"] = sim.world().time_step;
  summary["duration"] = sim.time();
  summary["steps"] = sim.steps_total();
  summary["links"] = links;
  const std::vector<std::string> names = sim.engine().ChannelNames();
  if (!names.empty()) {
    nlohmann::json channels = nlohmann::json::object();
    for (std::size_t i = 0; i < names.size() && i < channel_stats_.size(); ++i) {
      const ChannelStats& c = channel_stats_[i];
      channels[names[i]] = {{"mean_abs", c.samples ? c.sum_abs / static_cast<double>(c.samples) : 0.0},
                            {"max_abs", c.max_abs}};
    }
    summary["engine_channels"] = channels;
  }
  return summary;
}

}  // namespace formation
