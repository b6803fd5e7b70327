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

std::vector<std::string> CsvLogger::Header(const Simulation& sim) {
  std::vector<std::string> h = {"t"};
  for (const RobotSpec& r : sim.world().robots)
    for (const char* f : {".x", ".y", ".theta", ".v", ".w"}) h.push_back(r.body.name + f);
  for (const LinkRuntime& link : sim.links()) {
    const std::string& f = link.spec.follower;
    for (const std::string& q : link.q_names) h.push_back(f + "." + q);
    for (const std::string& q : link.q_names) h.push_back(f + "." + q + "_err");
    for (const std::string& q : link.q_names) h.push_back(f + "." + q + "_err_true");
    h.push_back(f + ".u0");
    h.push_back(f + ".u1");
    for (const std::string& a : link.adaptive_names) h.push_back(f + "." + a);
    h.push_back(f + ".status");
  }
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
  for (const LinkRuntime& link : sim.links()) {
    const LinkTick& t = link.tick;
    num(t.q_measured(0));
    num(t.q_measured(1));
    num(t.error_measured(0));
    num(t.error_measured(1));
    num(t.error_true(0));
    num(t.error_true(1));
    num(t.command.a);
    num(t.command.b);
    for (std::size_t k = 0; k < link.adaptive_names.size(); ++k) num(link.state.adaptive(static_cast<int>(k)));
    s.push_back(',');
    s.append(ToString(t.status));
  }
  s.push_back('\n');
  if (file_ && s.size() > (1u << 20)) Flush();
}

MetricsObserver::MetricsObserver(const Simulation& sim)
    : links_(sim.links().size()), dt_(sim.world().time_step) {}

void MetricsObserver::Observe(const Simulation& sim) {
  const double t = sim.time();
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const LinkTick& tick = sim.links()[i].tick;
    Link& m = links_[i];
    for (int k = 0; k < 2; ++k) {
      Component& c = m.c[k];
      const double e = tick.error_true(k);
      if (samples_ == 0) {
        c.initial = e;
        // 2 % of the initial error; a floor keeps an already-settled start finite.
        c.band = std::max(0.02 * std::abs(e), 1e-9);
      }
      if (std::abs(e) > c.band) c.last_outside = t;
      // Overshoot: how far the error goes past zero, to the far side of its start.
      const double past = c.initial >= 0.0 ? -e : e;
      c.overshoot = std::max(c.overshoot, past);
      c.final = e;
      c.sum_sq += e * e;
      c.max_abs = std::max(c.max_abs, std::abs(e));
    }
    m.peak_a = std::max(m.peak_a, std::abs(tick.command.a));
    m.peak_b = std::max(m.peak_b, std::abs(tick.command.b));
    if (tick.saturated) m.saturated_time += dt_;
    ++m.status_counts[static_cast<int>(tick.status)];
  }
  ++samples_;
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
    j["controller"] = rt.spec.controller.type;
    j["variant"] = rt.spec.controller.variant;
    j["desired"] = {rt.spec.desired(0), rt.spec.desired(1)};
    double settling = 0.0;
    for (int k = 0; k < 2; ++k) {
      const Component& c = m.c[k];
      const double rms = samples_ ? std::sqrt(c.sum_sq / static_cast<double>(samples_)) : 0.0;
      const double overshoot_pct = std::abs(c.initial) > 0.0 ? 100.0 * c.overshoot / std::abs(c.initial) : 0.0;
      j["errors"][rt.q_names[k]] = {
          {"initial", c.initial},       {"settling_time", c.last_outside}, {"band", c.band},
          {"overshoot", c.overshoot},   {"overshoot_percent", overshoot_pct},
          {"final", c.final},           {"rms", rms},
          {"max_abs", c.max_abs},
      };
      settling = std::max(settling, c.last_outside);
    }
    j["settling_time"] = settling;
    j["peak_command"] = {{"u0", m.peak_a}, {"u1", m.peak_b}};
    j["saturation_time"] = m.saturated_time;
    nlohmann::json counts = nlohmann::json::object();
    for (int s = 0; s < 8; ++s)
      if (m.status_counts[s]) counts[std::string(ToString(static_cast<ControlStatus>(s)))] = m.status_counts[s];
    j["status_counts"] = counts;
    links.push_back(j);
  }
  nlohmann::json summary;
  summary["world"] = sim.world().source;
  summary["engine"] = sim.world().engine;
  summary["seed"] = sim.world().seed;
  summary["time_step"] = sim.world().time_step;
  summary["duration"] = sim.time();
  summary["steps"] = sim.steps_total();
  summary["links"] = links;
  return summary;
}

}  // namespace formation
