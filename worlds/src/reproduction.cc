#include "formation/worlds/reproduction.h"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <numeric>
#include <sstream>
#include <thread>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "formation/controllers/formation_model.h"
#include "formation/core/format.h"
#include "formation/core/geometry.h"
#include "formation/worlds/run.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/step_study.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using Adaptive = Eigen::Matrix<double, ControllerState::kMaxAdaptive, 1>;

// The criteria's bounds (stated in the report's text).
constexpr double kRecordInterval = 1e-3;  // s between the recorder's samples (every step when coarser)
constexpr double kSignDeadband = 1e-6;    // a command component's sign is read only beyond +-this
constexpr double kChatterBound = 1.0;     // sign changes of the command per second, at most
constexpr double kTail = 0.1;             // "the last 10 %" of a window
constexpr double kGrowthBound = 0.01;     // theta_hat grows by less than 1 % over the last 10 %
constexpr double kRunaway = 1e3;          // theta_hat past 1000x its initial largest entry "runs away"
constexpr double kConvergedFraction = 0.02;  // gamma_bar within 2 % of |gamma_bar*|
constexpr double kDivergence = 10.0;      // the error norm passing 10x its initial value

// What one run did, sampled every kRecordInterval of simulated time (the same
// instants at every step) from its first link; the command's sign changes
// are counted at every tick.
class Recorder final : public TickObserver {
 public:
  struct Sample {
    double t = 0.0;
    Eigen::Vector2d error;        // primary formation, ground truth
    Eigen::Vector2d avoid_error;  // leader-obstacle formation (while avoiding)
    bool avoiding = false;
    Adaptive adaptive, avoid_adaptive;
    double obstacle_distance = 0.0;  // follower C to the avoided obstacle (while avoiding)
    // l-psi: the gamma_bar of the first-order law that holds q' = 0 at
    // q~ = 0, gamma_bar* = G^-1 F (v1, w1) at the true geometry (u = -gamma_bar).
    Eigen::Vector2d nulling;
    Eigen::Vector2d centroid;  // of every robot's axle centre
    long long flips = 0;       // sign changes of the command, over every link, since the previous sample
    double jump = 0.0;         // the largest change of a command component across one of those sign changes
  };

  explicit Recorder(double dt) : stride_(std::max<long long>(1, std::llround(kRecordInterval / dt))) {}

  void Observe(const Simulation& sim) override {
    const auto& links = sim.links();
    if (signs_.empty()) signs_.assign(2 * links.size(), 0), values_.assign(2 * links.size(), 0.0);
    for (std::size_t i = 0; i < links.size(); ++i) {
      const double values[2] = {links[i].command.a, links[i].command.b};
      for (int k = 0; k < 2; ++k) {
        if (!(std::abs(values[k]) > kSignDeadband)) continue;
        const int sign = values[k] > 0.0 ? 1 : -1;
        int& last = signs_[2 * i + k];
        double& last_value = values_[2 * i + k];
        if (last != 0 && sign != last) ++flips_, jump_ = std::max(jump_, std::abs(values[k] - last_value));
        last = sign;
        last_value = values[k];
      }
    }
    const bool last_tick = sim.outcome().status != RunStatus::kRunning;
    if (sim.tick_index() % stride_ != 0 && !last_tick) return;

    const LinkRuntime& link = links.front();
    Sample s;
    s.t = sim.time();
    s.error = link.primary.error_true.head<2>();
    s.avoiding = link.avoiding();
    s.avoid_error = link.avoid ? Eigen::Vector2d(link.avoid->error_true) : Eigen::Vector2d::Zero();
    s.adaptive = link.primary.state.adaptive;
    s.avoid_adaptive = link.avoid ? link.avoid->state.adaptive : s.adaptive;
    s.obstacle_distance = std::numeric_limits<double>::quiet_NaN();
    const Pose2 follower = sim.engine().State(link.follower).pose;
    if (s.avoiding) {
      const Pose2 f = ReferencePoint(follower, link.d);
      const Pose2 o = sim.engine().State(link.obstacles[link.switching.obstacle]).pose;
      s.obstacle_distance = std::hypot(f.x - o.x, f.y - o.y);
    }
    s.nulling.setConstant(std::numeric_limits<double>::quiet_NaN());
    if (link.primary.kind == FormationKind::kLPsi) {
      const BodyState& leader = sim.engine().State(link.leaders[0]);
      const LPsiGeometry g = LPsiFromPoses(leader.pose, follower, link.d);
      s.nulling = LPsiG(g, link.d).inverse() * (LPsiLeaderMatrix(g) * Eigen::Vector2d{leader.v, leader.w});
    }
    s.centroid.setZero();
    for (int i = 0; i < sim.engine().num_bodies(); ++i)
      s.centroid += Eigen::Vector2d{sim.engine().State(i).pose.x, sim.engine().State(i).pose.y};
    s.centroid /= std::max(1, sim.engine().num_bodies());
    s.flips = flips_;
    s.jump = jump_;
    flips_ = 0;
    jump_ = 0.0;
    samples.push_back(s);
  }

  std::vector<Sample> samples;

 private:
  long long stride_;
  std::vector<int> signs_;       // per link and command component: -1, 0 (not yet read), +1
  std::vector<double> values_;   // the value its sign was last read from
  long long flips_ = 0;
  double jump_ = 0.0;
};
using Samples = std::vector<Recorder::Sample>;

std::string Fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}
std::string Seconds(double t) { return Fmt("%.2f s", t); }
std::string Vec(const Eigen::VectorXd& v) {
  std::string s = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Fmt("%.3g", v(i));
  return s + ")";
}
bool Finite(const Eigen::Vector2d& v) { return std::isfinite(v(0)) && std::isfinite(v(1)); }

// A run and what the recorder saw.
struct RunRecord {
  WorldSpec world;
  nlohmann::json summary;
  Samples samples;
  const nlohmann::json& link() const { return summary["links"][0]; }
  bool stopped() const { return summary["status"] == "diverged" || summary["status"] == "tipped_over"; }
  std::string stopped_text() const {
    return "the run stopped as " + summary["status"].get<std::string>() + " at " +
           Seconds(summary["stopped_at"].get<double>()) + " (" + summary["detail"].get<std::string>() + ")";
  }
  double error(const char* q, const char* what) const { return link()["errors"][q][what].get<double>(); }
};

// Divergence: the first time the error norm exceeds 10x its initial norm (or
// stops being finite), or -1.
double DivergenceTime(const Samples& s, bool avoid) {
  double e0 = -1.0;  // the error norm when the formation was first kept
  for (const Recorder::Sample& x : s) {
    if (avoid && !x.avoiding) continue;
    const Eigen::Vector2d& e = avoid ? x.avoid_error : x.error;
    if (e0 < 0.0) e0 = std::max(e.norm(), 1e-9);
    if (!Finite(e) || e.norm() > kDivergence * e0) return x.t;
  }
  return -1.0;
}

// Sign changes of the command per second over (from, to], and the largest jump across one.
struct Chatter {
  double rate = 0.0, jump = 0.0;
};
Chatter ChatterOver(const Samples& s, double from, double to) {
  long long flips = 0;
  Chatter c;
  for (const Recorder::Sample& x : s)
    if (x.t > from && x.t <= to) flips += x.flips, c.jump = std::max(c.jump, x.jump);
  c.rate = to > from ? static_cast<double>(flips) / (to - from) : 0.0;
  return c;
}

// How theta_hat (entries 0-2) grew over the last 10 % of [from, to]: the
// largest relative growth of a component, and the values at both ends.
struct Growth {
  double t0 = 0.0, t1 = 0.0;
  Eigen::Vector3d start = Eigen::Vector3d::Zero(), end = Eigen::Vector3d::Zero();
  double worst = 0.0;  // largest (end - start) / |start|
  int component = 0;
  double initial = 0.0;  // the largest entry of theta_hat(0)
  bool finite = true;
};
Growth TailGrowth(const Samples& s, double from, double to, bool avoid) {
  Growth g;
  g.t0 = to - kTail * (to - from);
  if (!s.empty()) g.initial = (avoid ? s.front().avoid_adaptive : s.front().adaptive).head<3>().maxCoeff();
  bool started = false;
  for (const Recorder::Sample& x : s) {
    if (x.t > to + 1e-12) break;
    const Eigen::Vector3d theta = (avoid ? x.avoid_adaptive : x.adaptive).head<3>();
    if (x.t >= g.t0 - 1e-12 && !started) {
      g.start = theta;
      started = true;
    }
    g.end = theta;
    g.t1 = x.t;
  }
  g.finite = std::isfinite(g.start.sum()) && std::isfinite(g.end.sum());
  for (int k = 0; k < 3; ++k) {
    const double growth = (g.end(k) - g.start(k)) / std::max(std::abs(g.start(k)), 1e-12);
    if (!std::isfinite(growth) || growth > g.worst) g.worst = growth, g.component = k;
  }
  return g;
}

ClaimResult ThetaClaim(const Samples& s, double from, double to, bool avoid, const std::string& window) {
  const Growth g = TailGrowth(s, from, to, avoid);
  ClaimResult c{"theta_hat bounded, converging",
                "over the last 10 % of " + window + ", each theta_hat entry grows by < 1 % of its value", "", ""};
  if (!g.finite || !std::isfinite(g.worst)) {
    c.measured = "theta_hat " + Vec(g.end) + " at " + Seconds(g.t1);
    c.verdict = "fails: runs away";
    return c;
  }
  c.measured = "largest " + Vec(g.end) + "; " + Seconds(g.t0) + "-" + Seconds(g.t1) + ": theta_hat" +
               std::to_string(g.component) + " " + Fmt("%.3g", g.start(g.component)) + " -> " +
               Fmt("%.3g", g.end(g.component)) + Fmt(" (+%.3g %%)", 100.0 * g.worst);
  c.verdict = g.worst < kGrowthBound                          ? "holds"
              : g.end.maxCoeff() > kRunaway * std::max(g.initial, 1e-12) ? "fails: runs away"
                                                                         : "fails: still growing";
  return c;
}

ClaimResult SmoothClaim(const Samples& s, double from, double to, const std::string& window) {
  const Chatter c = ChatterOver(s, from, to);
  return {"smooth command (not claimed)",
          "sign changes of the command (either component, beyond +-1e-6) over " + window + ", <= 1 per second",
          Fmt("%.3g sign changes per second", c.rate) + (c.rate > 0.0 ? Fmt(", jumps up to %.3g", c.jump) : "") +
              " (" + Seconds(from) + "-" + Seconds(to) + ")",
          c.rate <= kChatterBound ? "holds" : "fails: chatters"};
}

std::string FinalErrorsText(const RunRecord& r) {
  return Fmt("|l~| %.2g", std::abs(r.error("l", "final"))) + Fmt(", |psi~| %.2g rad", std::abs(r.error("psi", "final")));
}

// Simulation 1's claims, for the first-order law (with gamma_bar) and the baseline.
std::vector<ClaimResult> JudgeSim1(const RunRecord& r) {
  const auto& link = r.link();
  const Samples& s = r.samples;
  const double end = s.back().t;
  std::vector<ClaimResult> c;
  const double diverged = DivergenceTime(s, false);
  const bool settled = link["settling_time"].is_number();
  // The paper's "< 1 s" is at Lambda = 10; the error decays as exp(-Lambda t),
  // so a world with a smaller Lambda (the Bullet twin's 1) is given 10 / Lambda s.
  double lambda = 10.0;
  const YAML::Node law = YAML::Load(r.world.document)["formation"][0]["controller"];
  if (law["lambda"] && law["lambda"].IsSequence())
    lambda = std::min(law["lambda"][0].as<double>(), law["lambda"][1].as<double>());
  const double within = 10.0 / lambda;
  c.push_back({"errors -> 0 in < 1 s",
               "both errors inside their bands (2 % of the initial error or the tolerance) from T to the end; T < " +
                   Fmt("%.3g", within) + " s (1 s at the paper's Lambda = 10, 10 / Lambda s at another)",
               diverged >= 0.0 ? Fmt("the error norm passes 10x its initial value at %.2f s", diverged) : SettlingText(link),
               diverged >= 0.0 ? "fails: diverges"
                               : settled && link["settling_time"].get<double>() < within ? "holds" : "fails"});
  const double tol_l = r.error("l", "tolerance"), tol_psi = r.error("psi", "tolerance");
  const bool at_zero = std::abs(r.error("l", "final")) <= tol_l && std::abs(r.error("psi", "final")) <= tol_psi;
  c.push_back({"errors -> 0 (at the end)",
               "final |l~| <= " + Fmt("%.3g", tol_l) + " and |psi~| <= " + Fmt("%.3g", tol_psi) +
                   " rad (the tolerances: 0.1 % of l_d and 1 mrad with an ideal sensor, 3 sigma of a noisy one's noise)",
               FinalErrorsText(r) + " at " + Seconds(end), at_zero ? "holds" : "fails"});
  const double os_l = r.error("l", "overshoot_percent"), os_psi = r.error("psi", "overshoot_percent");
  c.push_back({"no overshoot", "each error crosses zero by < 2 % of its initial value",
               Fmt("l %.1f %%", os_l) + ", " + Fmt("psi %.1f %%", os_psi) + " of the initial error",
               os_l < 2.0 && os_psi < 2.0 ? "holds" : "fails"});
  if (link["controller"] == "first_order") {
    // gamma_bar against the value that nulls the error.
    double entered = 0.0;
    bool inside_at_end = false;
    for (const auto& x : s) {
      const double off = (x.adaptive.head<2>() - x.nulling).norm();
      inside_at_end = off <= kConvergedFraction * x.nulling.norm();
      if (!inside_at_end) entered = x.t;
    }
    const auto& last = s.back();
    const Eigen::Vector2d g = last.adaptive.head<2>();
    const double off = (g - last.nulling).norm() / std::max(last.nulling.norm(), 1e-12);
    const double t_tail = end * (1.0 - kTail);
    Eigen::Vector2d g_tail = g;
    for (const auto& x : s)
      if (x.t >= t_tail) {
        g_tail = x.adaptive.head<2>();
        break;
      }
    const double drift = (g - g_tail).norm() / std::max(end - t_tail, 1e-12);
    std::string measured = "at " + Seconds(end) + " " + Vec(g) + ", gamma_bar* " + Vec(last.nulling) +
                           Fmt(": off by %.3g %% of |gamma_bar*|", 100.0 * off) +
                           Fmt(", moving %.2g per s over the last 10 %%", drift);
    if (inside_at_end) measured += ", inside from " + Seconds(entered);
    c.push_back({"gamma_bar converges in ~20 s",
                 "|gamma_bar - gamma_bar*| <= 2 % of |gamma_bar*| from T <= 30 s to the end; gamma_bar* = G^-1 F (v1, w1) "
                 "nulls the error (u = -gamma_bar holds q' = 0 at q~ = 0)",
                 measured, !inside_at_end ? "fails: not converged" : entered <= 30.0 ? "holds" : "holds, slower"});
  }
  c.push_back(SmoothClaim(s, 0.5 * end, end, "the second half"));
  return c;
}

// Simulation 2's claims (second-order law and baseline).
std::vector<ClaimResult> JudgeSim2(const RunRecord& r) {
  const auto& link = r.link();
  const Samples& s = r.samples;
  const double end = s.back().t;
  std::vector<ClaimResult> c;
  const double diverged = DivergenceTime(s, false);
  const std::string stopped = r.stopped() ? "; " + r.stopped_text() : "";
  if (diverged >= 0.0) {
    c.push_back({"errors -> 0", "the error norm stays below 10x its initial value and both errors end inside their bands (2 % of the initial error or the tolerance)",
                 Fmt("the error norm passes 10x its initial value at %.2f s", diverged) + stopped, "fails: diverges"});
  } else {
    c.push_back({"errors -> 0", "the error norm stays below 10x its initial value and both errors end inside their bands (2 % of the initial error or the tolerance)",
                 SettlingText(link) + ", final " + FinalErrorsText(r) + stopped,
                 r.stopped() ? "fails: diverges" : link["settling_time"].is_number() ? "holds" : "fails"});
  }
  const double half = 0.5 * r.world.duration;
  double sum_l = 0.0, sum_psi = 0.0;
  int n = 0;
  for (const auto& x : s)
    if (x.t >= half) sum_l += x.error(0) * x.error(0), sum_psi += x.error(1) * x.error(1), ++n;
  const double rms_l = n ? std::sqrt(sum_l / n) : 0.0, rms_psi = n ? std::sqrt(sum_psi / n) : 0.0;
  const double bound_l = 1e-3 * r.world.links[0].desired(0);
  c.push_back({"sinusoidal path tracked",
               "RMS |l~| over the second half < " + Fmt("%.3g", bound_l) + " (0.1 % of l_d), RMS |psi~| < 1 mrad",
               r.stopped() ? r.stopped_text()
                           : Fmt("RMS |l~| %.2g", rms_l) + Fmt(", |psi~| %.2g rad over the second half", rms_psi),
               !r.stopped() && std::isfinite(rms_l + rms_psi) && rms_l < bound_l && rms_psi < 1e-3 ? "holds" : "fails"});
  if (link["controller"] == "second_order") c.push_back(ThetaClaim(s, 0.0, end, false, "the run"));
  c.push_back(SmoothClaim(s, 0.5 * end, end, "the second half"));
  return c;
}

// The first time in [from, to) after which both avoidance errors stay inside
// their bands for `hold` seconds (or to the end of the interval), or -1.
double SettledAndHeld(const Samples& s, double from, double to, const Eigen::Vector2d& band, double hold) {
  double inside_since = -1.0;
  for (const Recorder::Sample& x : s) {
    if (x.t < from || x.t >= to || !x.avoiding) continue;
    const bool inside = std::abs(x.avoid_error(0)) <= band(0) && std::abs(x.avoid_error(1)) <= band(1);
    if (!inside) {
      inside_since = -1.0;
      continue;
    }
    if (inside_since < 0.0) inside_since = x.t;
    if (x.t - inside_since >= hold - 1e-9) return inside_since;
  }
  return -1.0;
}

// Simulation 3's claims (leader-obstacle).
std::vector<ClaimResult> JudgeSim3(const RunRecord& r) {
  const auto& link = r.link();
  const Samples& samples = r.samples;
  const auto& switches = link["switches"];
  const bool adaptive = link["controller"] == "second_order";
  std::vector<ClaimResult> c;
  std::string switch_text;
  for (std::size_t k = 0; k < switches.size() && k < 4; ++k) {
    const auto& e = switches[k];
    switch_text += (switch_text.empty() ? "" : "; ") + std::string("to ") + e["to"].get<std::string>() + " at " +
                   Seconds(e["t"].get<double>()) + " (" + e["reason"].get<std::string>() + ")";
  }
  if (switches.size() > 4) switch_text += "; ... " + std::to_string(switches.size()) + " switches in all";
  c.push_back({"switches on the obstacle's entry and exit",
               "two switches: to l-l when the obstacle comes within the trigger range, back when it leaves",
               switch_text.empty() ? "no switch" : switch_text,
               switches.size() == 2 ? "holds" : switches.empty() ? "fails: never switched" : "fails: more switches"});

  const char* l_l_claims[] = {"errors -> 0 in < 4 s (settling ~3.5 s)", "no overshoot", "obstacle kept at its distance"};
  const char* l_l_criteria[] = {
      "both l-l errors inside their bands (2 % of the error at the switch or the tolerance) within 4 s of the "
      "switch and for 5 s (or to the exit)",
      "l23 crosses zero by < 2 % of its error at the switch; |l13~| (0 at the switch) stays inside its band",
      "|distance - l23_d| <= 2 % of l23_d from settling until the obstacle leaves"};
  auto all_l_l = [&](const std::string& measured, const std::string& verdict) {
    for (int k = 0; k < 3; ++k) c.push_back({l_l_claims[k], l_l_criteria[k], measured, verdict});
  };
  const double end = samples.back().t;
  const double t_in = switches.empty() ? end : switches[0]["t"].get<double>();
  const double t_out = switches.size() > 1 ? switches[1]["t"].get<double>() : end;
  const double diverged = DivergenceTime(samples, true);
  if (switches.empty()) {
    all_l_l("never avoided", "fails: never switched");
  } else if (diverged >= 0.0 && diverged < t_out) {
    all_l_l("l-l error norm passes 10x its value at the switch at " + Seconds(diverged) + " (" +
                Seconds(diverged - t_in) + " after it)",
            "fails: diverges");
  } else {
    const auto& avoid = link["avoid"];
    const Eigen::Vector2d band{avoid["errors"]["l13"]["band"].get<double>(), avoid["errors"]["l23"]["band"].get<double>()};
    const double held = std::min(5.0, t_out - t_in);
    const double settled = SettledAndHeld(samples, t_in, t_out, band, held);
    c.push_back({l_l_claims[0], l_l_criteria[0],
                 settled < 0 ? "never inside the bands for " + Seconds(held)
                             : "both inside their bands " + Seconds(settled - t_in) + " after the switch, for " +
                                   Seconds(held) + " or more",
                 settled >= 0 && settled - t_in < 4.0 ? "holds" : "fails"});
    const double entered = settled < 0 ? t_out - t_in : settled - t_in;
    // Overshoot while converging: from the switch to 5 s after settling.
    double past23 = 0.0, worst13 = 0.0;
    const double e23_0 = avoid["errors"]["l23"]["initial"].get<double>();
    for (const auto& x : samples) {
      if (!x.avoiding || x.t < t_in || x.t > t_in + entered + held) continue;
      past23 = std::max(past23, e23_0 >= 0.0 ? -x.avoid_error(1) : x.avoid_error(1));
      worst13 = std::max(worst13, std::abs(x.avoid_error(0)));
    }
    const double os23 = 100.0 * past23 / std::max(std::abs(e23_0), band(1));
    c.push_back({l_l_claims[1], l_l_criteria[1],
                 Fmt("l23 crosses zero by %.1f %% of its error at the switch", os23) +
                     Fmt("; |l13~| stays <= %.3g", worst13),
                 os23 < 2.0 && worst13 < band(0) ? "holds" : "fails"});
    double worst = 0.0;
    const double settle_by = t_in + std::max(entered, 0.0);
    const double l23_d = r.world.links[0].avoid->desired(1);
    for (const auto& x : samples)
      if (x.avoiding && x.t >= settle_by) worst = std::max(worst, std::abs(x.obstacle_distance - l23_d));
    if (settled < 0)  // nothing after settling to measure
      c.push_back({l_l_claims[2], l_l_criteria[2], "never settled while avoiding", "fails: not settled"});
    else
      c.push_back({l_l_claims[2], l_l_criteria[2],
                   Fmt("after settling |distance - l23_d| <= %.3g", worst) + " until the obstacle left",
                   worst < 0.02 * l23_d ? "holds" : "fails"});
  }
  // The avoidance: from the first switch in to the last switch out (or the end).
  double last_out = end;
  for (const auto& e : switches)
    if (e["to"] == "leader_follower") last_out = e["t"].get<double>();
  if (last_out <= t_in) last_out = end;
  if (adaptive) c.push_back(ThetaClaim(samples, t_in, last_out, true, "the avoidance (the l-l law's theta_hat)"));
  c.push_back(SmoothClaim(samples, t_in, last_out, "the avoidance"));
  c.push_back({"formation regained after the obstacle (not claimed)", "both l-psi errors end inside their bands",
               "l-psi " + SettlingText(link), link["settling_time"].is_number() ? "holds" : "fails"});
  return c;
}

// The graph formation (distance-based gradient law) of worlds/formations/.
std::vector<ClaimResult> JudgeGraph(const RunRecord& r) {
  const Samples& s = r.samples;
  const double end = s.back().t;
  std::vector<ClaimResult> c;
  double slowest = 0.0, worst_final = 0.0;
  bool all_settled = true;
  for (const auto& link : r.summary["links"]) {
    if (link["settling_time"].is_number()) slowest = std::max(slowest, link["settling_time"].get<double>());
    else all_settled = false;
    for (const auto& [q, e] : link["errors"].items())
      worst_final = std::max(worst_final, e["final"].is_number() ? std::abs(e["final"].get<double>()) : INFINITY);
  }
  c.push_back({"distances -> desired", "every link's distance errors inside their bands (2 % of the initial error or the sensor's 3 sigma + bias) from T to the end",
               (all_settled ? "every link settled by " + Seconds(slowest) : std::string("not every link settled")) +
                   Fmt(", final largest |d - d*| %.3g m", worst_final),
               r.stopped() ? "fails: diverges" : all_settled ? "holds" : "fails"});
  const double t_tail = end * (1.0 - kTail);
  Eigen::Vector2d at_tail = s.back().centroid;
  for (const auto& x : s)
    if (x.t >= t_tail) {
      at_tail = x.centroid;
      break;
    }
  const double drift = (s.back().centroid - at_tail).norm();
  c.push_back({"the formation comes to rest", "the robots' centroid moves < 1 cm over the last 10 % of the run",
               "centroid at " + Vec(s.back().centroid) + Fmt(" m, moved %.2g m over the last 10 %%", drift),
               drift < 0.01 ? "holds" : "fails"});
  c.push_back(SmoothClaim(s, 0.5 * end, end, "the second half"));
  return c;
}

// A change to a world's document, before the world parser reads it (so the
// run's DIR/world.yaml says what ran).
using DocumentChange = std::function<void(YAML::Node&)>;

// Sets `variant` in every link's controller and in an avoid's own controller.
DocumentChange SetVariant(const std::string& variant, DocumentChange more = nullptr) {
  return [variant, more](YAML::Node& root) {
    for (YAML::Node link : root["formation"]) {
      link["controller"]["variant"] = variant;
      if (link["avoid"] && link["avoid"]["controller"]) link["avoid"]["controller"]["variant"] = variant;
    }
    if (more) more(root);
  };
}

// Switches a law's adaptation off: `key` (gamma_bar_max of the first-order
// law, gamma of the second-order one; neither accepts 0) set to 1e-6 in every
// link's controller and in an avoid's own.
DocumentChange AdaptationOff(const std::string& key) {
  return [key](YAML::Node& root) {
    for (YAML::Node link : root["formation"]) {
      link["controller"][key] = "1e-6";
      if (link["avoid"] && link["avoid"]["controller"]) link["avoid"]["controller"][key] = "1e-6";
    }
  };
}

// Puts the Desai baseline with gains `lambda` in place of every link's law (and its avoid's).
DocumentChange UseDesai(double lambda) {
  return [lambda](YAML::Node& root) {
    auto law = [lambda] {
      YAML::Node n;
      n["type"] = "desai";
      n["lambda"].push_back(lambda);
      n["lambda"].push_back(lambda);
      return n;
    };
    for (YAML::Node link : root["formation"]) {
      link["controller"] = law();
      if (link["avoid"]) link["avoid"]["controller"] = law();
    }
  };
}

using Judge = std::function<std::vector<ClaimResult>(const RunRecord&)>;

// One row group of the report: a world under one law, judged at a ladder of steps.
struct Case {
  std::string family;  // the run's folder at the world's own step; at another step, family_dt<step>
  std::string label;   // the table's variant column
  std::string world_file;
  DocumentChange change;
  double dt0 = 0.0;  // the first step; 0: the world's own
  Judge judge;
  // Not empty: judged at the first step only, the converged column saying
  // why ("physics step; not studied").
  std::string fixed_step;
};

struct Section {
  std::string heading;
  std::vector<Case> cases;
  std::vector<std::string> after;  // the text under the table
};

int AvailableCores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  return std::max(1u, std::thread::hardware_concurrency());
}

// The runs of a reproduction, each made once however many cases ask for it
// (one family at one step), from any thread. The cases of one family share
// the world, its change and the judge; they may start at different steps.
class Runs {
 public:
  explicit Runs(const ReproductionOptions& options) : options_(options) {}

  std::vector<ClaimResult> Judged(const Case& c, double dt) {
    const std::pair<std::string, double> key{c.family, dt};
    std::promise<std::vector<ClaimResult>> promise;
    std::unique_lock<std::mutex> lock(mutex_);
    auto it = cache_.find(key);
    if (it != cache_.end()) {
      std::shared_future<std::vector<ClaimResult>> made = it->second;
      lock.unlock();
      return made.get();  // made, or being made by another thread
    }
    cache_.emplace(key, promise.get_future().share());
    lock.unlock();
    try {
      std::vector<ClaimResult> claims = Run(c, dt);
      promise.set_value(claims);
      return claims;
    } catch (...) {
      promise.set_exception(std::current_exception());
      throw;
    }
  }

  // How many runs were made, of how many engine steps in all.
  int runs() const { return runs_; }
  long long steps() const { return steps_; }

 private:
  std::vector<ClaimResult> Run(const Case& c, double dt) {
    const WorldSpec base = LoadWorldFile(c.world_file);
    const double own = base.time_step;
    YAML::Node root = YAML::Load(base.document);
    if (c.change) c.change(root);
    root["time_step"] = FormatNumber(dt);
    YAML::Emitter out;
    out << root;
    const std::string text = std::string(out.c_str()) + "\n";
    LoadOptions load;
    load.allow_large = true;  // dt / 100 of a 60 s run at 0.1 ms is 60 million steps
    RunRecord r;
    r.world = ParseWorld(text, c.world_file, load);
    std::string step = StepText(dt);
    step.resize(step.size() - 2);  // "1e-5", without " s"
    const std::string name = std::abs(dt - own) <= 1e-12 * own ? c.family : c.family + "_dt" + step;
    const auto start = std::chrono::steady_clock::now();
    Recorder recorder(dt);
    RunOptions ro;
    ro.out_dir = (fs::path(options_.out_dir) / name).string();
    ro.progress = false;
    ro.observers = {&recorder};
    ro.world_comment = "A run of `formation reproduce` (" + name + ").";
    r.summary = RunWorld(r.world, ro).summary;
    r.samples = std::move(recorder.samples);
    if (options_.progress) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::lock_guard<std::mutex> lock(print_mutex_);
      std::fprintf(stderr, "reproduce: %s (%s, %lld steps) in %.1f s\n", name.c_str(), StepText(dt).c_str(),
                   static_cast<long long>(RunSteps(r.world)), wall);
    }
    runs_ += 1;
    steps_ += RunSteps(r.world);
    return c.judge(r);
  }

  const ReproductionOptions& options_;
  std::mutex mutex_, print_mutex_;
  std::map<std::pair<std::string, double>, std::shared_future<std::vector<ClaimResult>>> cache_;
  std::atomic<int> runs_{0};
  std::atomic<long long> steps_{0};
};

std::string Cell(std::string text) {
  for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2)) text.replace(at, 1, "\\|");
  return text;
}

}  // namespace

std::string Reproduce(const ReproductionOptions& options) {
  const fs::path paper = options.worlds_dir;
  fs::path worlds = paper.lexically_normal();
  if (worlds.filename().empty()) worlds = worlds.parent_path();
  worlds = worlds.parent_path();  // worlds/paper -> worlds
  auto in_paper = [&](const char* file) { return (paper / file).string(); };
  auto far = [](YAML::Node& root) {  // four times farther off (40 units, 0.2 rad)
    YAML::Node place = root["robots"][1]["place"];
    place["l"] = "360";
    place["psi"] = "2*pi/3 - 0.2";
  };

  std::vector<Section> sections;
  sections.push_back({"Simulation 1: first-order law (17)-(18), l-psi, q_d = (200, 2 pi/3)", {}, {}});
  for (const char* v : {"published", "lyapunov"})
    sections.back().cases.push_back({std::string("sim1_") + v, v, in_paper("sim1_first_order.yaml"), SetVariant(v), 0.0, JudgeSim1, ""});
  sections.back().cases.push_back(
      {"sim1_desai", "desai (oracle)", in_paper("sim1_first_order.yaml"), UseDesai(10.0), 0.0, JudgeSim1, ""});
  sections.back().after = {
      "The leader drives straight at 10 units/s, so the gamma_bar that nulls the error is gamma_bar* = (-10, 0): u =",
      "-gamma_bar must be the leader's own speed. Both adaptive laws move towards it slowly: at l = 200 and d = 10 the",
      "psi row of G is small (d / l = 0.05), so gamma_bar adapts slowly in that direction, and a psi error of a few",
      "mrad remains (inside the 2 % settling band, outside the 1 mrad tolerance). Run longer, the published law's",
      "gamma_bar0 is -1.72 at 1000 s and -3.29 at 3000 s, with the psi error still 4 mrad. The Desai baseline, given",
      "the leader's speed, has no such residual."};

  sections.push_back({"Simulation 2: second-order law (22)-(28), l-psi, q_d = (400, 2 pi/3), sinusoidal leader", {}, {}});
  for (const char* v : {"published", "mapped"})
    sections.back().cases.push_back({std::string("sim2_") + v, v, in_paper("sim2_second_order.yaml"), SetVariant(v), 0.0, JudgeSim2, ""});
  sections.back().cases.push_back({"sim2_mapped", "mapped, from a 1 ms step", in_paper("sim2_second_order.yaml"),
                                   SetVariant("mapped"), 1e-3, JudgeSim2, ""});
  sections.back().cases.push_back({"sim2_mapped_far", "mapped, 4x initial error", in_paper("sim2_second_order.yaml"),
                                   SetVariant("mapped", far), 0.0, JudgeSim2, ""});
  sections.back().cases.push_back(
      {"sim2_desai", "desai (oracle)", in_paper("sim2_second_order.yaml"), UseDesai(1.0), 0.0, JudgeSim2, ""});
  sections.back().cases.push_back({"sim2_desai_far", "desai (oracle), 4x initial error", in_paper("sim2_second_order.yaml"),
                                   [far](YAML::Node& root) {
                                     UseDesai(1.0)(root);
                                     far(root);
                                   }, 0.0, JudgeSim2, ""});
  sections.back().after = {
      "The printed law feeds u = K r + V_R straight to the accelerations. Near the formation the loop gain is -G K,",
      "and with the follower behind the leader (cos g1 < 0, as at psi_d = 2 pi/3) G K has an eigenvalue of negative",
      "real part: the printed law's linear part is unstable. At 0.1 ms it diverges; at the smaller steps the robust",
      "term V_R, a relay whose height rho = s theta_hat keeps growing, holds the error bounded but away from zero, so",
      "the verdict that stands is that it does not converge. Through the measured G (`mapped`, u = G^-1 (K r + V_R))",
      "the loop gain is -K and the law converges. The divergence of `mapped` from a 1 ms step and from a 4x initial",
      "error is the integrator's: V_R is a relay of height rho as eps -> 0, a sampled relay chatters at the step, and",
      "the chatter feeds theta_hat (whose regressor s = (1, |e|, |e|^2) grows with the square of the error in the",
      "paper's units) until the loop runs away. At a tenth of the step the same start converges (the last column). The",
      "relay's chatter itself does not go away at any step (the smooth-command rows): with eps -> 0 V_R switches",
      "with the sign of r at the step rate (the jumps are in those rows). The Desai baseline (a velocity law given the",
      "leader's speed, Lambda = I, the decay rate of the sliding surface r = e' + e) has neither the relay nor",
      "theta_hat: it converges from both starts at every step, smoothly."};

  sections.push_back({"Simulation 3: second-order law, leader-obstacle, q_d = (l13, l23) = (400, 400)", {}, {}});
  for (const char* v : {"published", "mapped"})
    sections.back().cases.push_back({std::string("sim3_") + v, v, in_paper("sim3_leader_obstacle.yaml"), SetVariant(v), 0.0, JudgeSim3, ""});
  sections.back().cases.push_back(
      {"sim3_desai", "desai (oracle)", in_paper("sim3_leader_obstacle.yaml"), UseDesai(1.0), 0.0, JudgeSim3, ""});
  sections.back().after = {
      "While avoiding, the obstacle's approach and later its fall behind make the l-l geometry change. As the leader",
      "and the obstacle draw apart towards l13 + l23 = 800, the target approaches the singular point and then stops",
      "existing; the switching releases leader-obstacle mode there (cause infeasible_target, the switching row) instead",
      "of riding the singularity until the obstacle leaves the field of view. theta_hat, which only grows, climbs in",
      "those last seconds: `mapped` holds it nearly constant for most of the avoidance (the theta_hat row). The Desai baseline",
      "keeps l-l with the leader's and the obstacle's true speeds (Lambda = I); near the end of the avoidance the",
      "follower and its two leaders come close to aligned (the l-l model's singular point), and its command, moving",
      "between the damped and the plain inverse of G, jumps (its smooth-command row)."};

  // The twins of worlds/paper/twins/: each judged with its paper simulation's claims.
  auto in_twins = [&](const std::string& file) { return (paper / "twins" / file).string(); };
  const std::string noisy = "noisy sensor, seed 1; not studied";
  const std::string physics = "physics step; not studied";
  struct Twin {
    const char* sim;
    const char* file;
    const char* off_key;
    Judge judge;
  };
  const Twin twins[] = {{"sim1", "sim1_first_order", "gamma_bar_max", JudgeSim1},
                        {"sim2", "sim2_second_order", "gamma", JudgeSim2},
                        {"sim3", "sim3_leader_obstacle", "gamma", JudgeSim3}};
  sections.push_back({"Robust twins: noisy sensor and a constant disturbance (worlds/paper/twins/*_robust.yaml)", {}, {}});
  for (const Twin& t : twins) {
    const std::string file = in_twins(std::string(t.file) + "_robust.yaml");
    sections.back().cases.push_back({std::string(t.sim) + "_robust", std::string(t.sim) + " robust twin, adaptation on",
                                     file, nullptr, 0.0, t.judge, noisy});
    sections.back().cases.push_back({std::string(t.sim) + "_robust_off",
                                     std::string(t.sim) + " robust twin, adaptation off (" + t.off_key + " 1e-6)", file,
                                     AdaptationOff(t.off_key), 0.0, t.judge, noisy});
  }
  sections.back().after = {
      "Each simulation's world with a 100 Hz relative sensor (noise, 20 ms latency, 2 % dropouts; the TurtleBot3",
      "sensor of worlds/default.yaml in the paper's units) and a constant disturbance on the follower (speeds in",
      "simulation 1, accelerations in 2 and 3), in the paper's units on the kinematic engine; each file's header",
      "gives its choices. Adaptation off is the same world with the adaptation key at 1e-6 (the keys do not accept",
      "0): gamma_bar_max for the first-order law (gamma_bar held at 0, eq. (17) without its adaptive term), gamma",
      "for the second-order law (theta_hat held near theta_hat(0), so V_R keeps its initial bound). Errors are ground",
      "truth; the bands and tolerances are the noisy sensor's (3 sigma of its noise) where the paper world's are",
      "the ideal sensor's. These runs are judged at the world's step only, with seed 1: a smaller step changes the",
      "sampled noise (the random stream is drawn per step) as well as the integrator, so a step study would not",
      "separate the two. With adaptation on, the robust twins of simulations 2 and 3 lose the formation in their",
      "first second (in simulation 2 theta_hat reaches about 1e9) until the error passes the",
      "sensor's 1400-unit range and the law holds, theta_hat with it: their theta_hat and smooth-command rows judge",
      "a run already lost (simulation 3's avoidance never starts, an empty window)."};

  sections.push_back({"Bullet twins: TurtleBot3 burgers from URDF on Bullet, in metres (worlds/paper/twins/*_bullet.yaml)", {}, {}});
  sections.back().cases.push_back({"sim1_bullet", "sim1 Bullet twin (published, Lambda = 1)",
                                   in_twins("sim1_first_order_bullet.yaml"), nullptr, 0.0, JudgeSim1, physics});
  sections.back().cases.push_back({"sim2_bullet", "sim2 Bullet twin (mapped)", in_twins("sim2_second_order_bullet.yaml"),
                                   nullptr, 0.0, JudgeSim2, physics});
  sections.back().cases.push_back({"sim3_bullet", "sim3 Bullet twin (mapped)", in_twins("sim3_leader_obstacle_bullet.yaml"),
                                   nullptr, 0.0, JudgeSim3, physics});
  sections.back().after = {
      "Simulations 1-3 scaled to metres (lengths by 1/400, time unchanged) on TurtleBot3 burgers built from their",
      "URDF on Bullet (wheel joints driven by torque-limited velocity motors, casters, wheel contact and slip), with",
      "the burger's speed and acceleration limits and an ideal sensor; the obstacle of simulation 3 is a third",
      "burger on the paper's piecewise trajectory. Every band is in the world's own units: the tolerances are 0.1 %",
      "of the desired distance (1 mm for 1 m) and 1 mrad, the settling bands the larger of those and 2 % of the",
      "initial error, and the obstacle's distance 2 % of l23_d. Simulation 1's twin runs Lambda = 1 (at 10 the wheels stay saturated), so its",
      "settling claim is judged against 10 / Lambda = 10 s. The physics steps at 1 ms, the law at every step; the",
      "verdicts are at that step only: a smaller physics step changes the contact model, not only the integrator."};

  sections.push_back({"Baselines beside the paper's laws", {}, {}});
  sections.back().cases.push_back({"graph_square4", "distance_gradient (worlds/formations/distance_square4.yaml)",
                                   (worlds / "formations" / "distance_square4.yaml").string(), nullptr, 0.0, JudgeGraph, ""});
  sections.back().after = {
      "The graph formation law that ships, gradient distance-based control (Oh, Park and Ahn 2015) on four",
      "TurtleBot3 burgers in a complete graph with a 30 Hz sensor, millimetre noise and 2 % dropouts, judged on",
      "the same kind of criteria. It keeps distances only, so it converges to the square up to a rigid motion:",
      "\"to what\" is the distances' final errors and where the square came to rest."};

  if (!options.only.empty())
    for (Section& s : sections)
      s.cases.erase(std::remove_if(s.cases.begin(), s.cases.end(),
                                   [&](const Case& c) {
                                     return std::find(options.only.begin(), options.only.end(), c.family) ==
                                            options.only.end();
                                   }),
                    s.cases.end());

  // Judge every case, several at once; the longest first.
  Runs runs(options);
  std::vector<const Case*> cases;
  for (const Section& s : sections)
    for (const Case& c : s.cases) cases.push_back(&c);
  std::vector<std::vector<ConvergedClaim>> judged(cases.size());
  std::vector<std::size_t> order(cases.size());
  std::iota(order.begin(), order.end(), 0);
  auto first_steps = [&](std::size_t i) {
    const WorldSpec w = LoadWorldFile(cases[i]->world_file);
    return w.duration / (cases[i]->dt0 > 0.0 ? cases[i]->dt0 : w.time_step);
  };
  std::vector<double> cost(cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) cost[i] = first_steps(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  const auto start = std::chrono::steady_clock::now();
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    for (std::size_t k; (k = next++) < order.size();) {
      const std::size_t i = order[k];
      try {
        const Case& c = *cases[i];
        const double dt0 = c.dt0 > 0.0 ? c.dt0 : LoadWorldFile(c.world_file).time_step;
        if (!c.fixed_step.empty()) {
          for (const ClaimResult& r : runs.Judged(c, dt0))
            judged[i].push_back({r, dt0, false, StepText(dt0) + " (" + c.fixed_step + ")"});
          continue;
        }
        StepStudyOptions so;
        so.max_steps = options.max_steps;
        judged[i] = Converge(StudySteps(dt0, [&](double dt) { return runs.Judged(c, dt); }, so));
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  const int jobs = std::max(1, std::min<int>(options.jobs > 0 ? options.jobs : AvailableCores(),
                                             static_cast<int>(cases.size())));
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options.progress)
    std::fprintf(stderr, "reproduce: %d runs, %lld steps, in %.0f s (%d at once)\n", runs.runs(), runs.steps(), wall, jobs);

  std::ostringstream out;
  auto line = [&](const std::string& text) { out << text << "\n"; };
  line("# Reproduction of the paper's simulations");
  line("");
  line("Generated by `formation reproduce` (do not edit by hand). Each of the paper's three simulations runs from its");
  line("world file in `worlds/paper/` (every choice the paper leaves open is written there) on the ideal kinematic");
  line("engine, under every variant of its law and under the Desai baseline; errors are ground truth. Each also has");
  line("two twins in `worlds/paper/twins/`, judged with the same claims: a robust twin (noisy sensor and a constant");
  line("disturbance, with adaptation on and off) and a Bullet twin (TurtleBot3 burgers in metres); the last section");
  line("sets each claim's verdicts in the paper world and its twins side by side.");
  line("");
  line("**Integration and control rate.** The kinematic engine holds each command over a step: a speed command");
  line("(first-order law, Desai) moves the robot along the exact arc of those speeds; an acceleration command");
  line("(second-order law) changes the speeds linearly over the step and moves the robot along the arc of their mean.");
  line("The laws run at every engine step (`control_rate: 0`) on an ideal sensor that samples at every step (`rate: 0`;");
  line("its rate estimates are differences of successive samples), so a smaller step is also a faster controller and");
  line("sensor: the step study below converges the whole sampled-data loop towards the continuous-time law the paper");
  line("analyses.");
  line("");
  const std::string cap = "dt/" + FormatNumber(std::pow(10.0, options.max_steps - 1));
  line("**Step convergence.** Every claim is judged at the world's step dt and at dt/10, and at a step ten times");
  line("smaller again only while some claim of that run changed its verdict between the last two steps, up to " + cap + ":");
  line("a verdict that differs between the last two steps judged is reported as still changing. The verdict is reported");
  line("at the largest step from which it no longer changes (\"converged at dt\", with the smaller steps that agree and");
  line("the coarser steps that did not), and the measured figure is that step's. A run at one step serves every claim");
  line("and every row that needs it. The twins (below) are judged at their world's step only. The claims' runs take");
  line("about 80 s of processor time (the twins' 9 runs about 20 s of it), the regions of attraction (their own");
  line("section) about 7 minutes more: 4.5 minutes of wall time in all with `--jobs 2` on a 2-core machine.");
  line("Each run's `log.csv` and `summary.json` (the figures' data) are in `" + options.out_dir + "/<run>/`");
  line("(`<run>_dt<step>/` at a step other than the world's own; logs at 100 rows per simulated second at every step).");
  line("");
  line("**Criteria.** Each row names its criterion. The bounds used:");
  line("- *Settled at T*: inside the band from T to the end of the run, the band being the larger of 2 % of the initial");
  line("  error and the tolerance (with the paper's ideal sensors, 0.1 % of a desired distance or 1 mrad); \"errors ->");
  line("  0 (at the end)\" asks for the tolerance itself. *Diverges*: the error norm passes 10x its initial value (or a");
  line("  state or command stops being finite, which stops the run).");
  line("- *Converges* (gamma_bar): to the value that nulls the error, gamma_bar* = G^-1 F (v1, w1) from the true");
  line("  geometry and the leader's true speeds (the first-order law's u = -gamma_bar at q~ = 0 then holds q' = 0),");
  line("  within 2 % of |gamma_bar*|; the drift over the last 10 % of the run is reported beside it.");
  line("- *Bounded, converging* (theta_hat, which only grows): over the last 10 % of the window each entry grows by");
  line("  less than 1 % of its value; the largest value and the growth are reported. Failing that, \"runs away\" when");
  line("  its largest entry has passed 1000x the largest entry of theta_hat(0), else \"still growing\".");
  line("- *Smooth command*: the command's sign changes (either component, counted where it is beyond +-1e-6 on both");
  line("  sides) over the window, at most 1 per second, with the largest jump of a component across a change; a");
  line("  sampled relay chatters at up to one change per step.");
  line("- The recorder behind these samples the run every 1 ms of simulated time (every step when the step is");
  line("  coarser), at the same instants at every step; settling, overshoot and final errors come from the run's");
  line("  metrics at every step.");

  std::size_t index = 0;
  std::map<std::string, const std::vector<ConvergedClaim>*> by_family;  // at the world's own step
  for (const Section& s : sections)
    for (const Case& c : s.cases) {
      if (c.dt0 == 0.0 && !by_family.count(c.family)) by_family[c.family] = &judged[index];
      ++index;
    }
  index = 0;
  for (const Section& s : sections) {
    if (s.cases.empty()) continue;
    line("");
    line("## " + s.heading);
    line("");
    line("| claim | variant | criterion | measured (at the converged step) | verdict | converged at dt |");
    line("|---|---|---|---|---|---|");
    for (const Case& c : s.cases) {
      for (const ConvergedClaim& claim : judged[index])
        line("| " + Cell(claim.result.claim) + " | " + Cell(c.label) + " | " + Cell(claim.result.criterion) + " | " +
             Cell(claim.result.measured) + " | " + Cell(claim.result.verdict) + " | " + Cell(claim.converged_at) + " |");
      ++index;
    }
    line("");
    for (const std::string& t : s.after) line(t);
  }

  if (options.appendix) {
    line("");
    for (const std::string& t : options.appendix()) line(t);
  }

  // Which claims survive: each simulation's claims, in the paper world and its twins.
  line("");
  line("## Which claims survive");
  line("");
  line("Each claim's verdict in the paper world (kinematic, ideal sensor; the variant the twins run) beside its");
  line("robust twin with adaptation on and off and its Bullet twin, from the tables above (the paper world's at its");
  line("converged step, the twins' at the world's step).");
  const struct {
    const char* sim;
    const char* paper;  // the paper world's variant the twins run
  } columns[] = {{"sim1", "sim1_published"}, {"sim2", "sim2_mapped"}, {"sim3", "sim3_mapped"}};
  for (const auto& sim : columns) {
    const std::string name = sim.sim;
    const std::string families[] = {sim.paper, name + "_robust", name + "_robust_off", name + "_bullet"};
    std::vector<std::string> claims;
    for (const std::string& f : families)
      if (by_family.count(f))
        for (const ConvergedClaim& c : *by_family[f])
          if (std::find(claims.begin(), claims.end(), c.result.claim) == claims.end()) claims.push_back(c.result.claim);
    if (claims.empty()) continue;
    line("");
    line("Simulation " + name.substr(3) + " (paper world: " + std::string(sim.paper).substr(5) + "):");
    line("");
    line("| claim | paper world (kinematic, ideal) | robust twin, adaptation on | robust twin, adaptation off | Bullet twin |");
    line("|---|---|---|---|---|");
    for (const std::string& claim : claims) {
      std::string row = "| " + Cell(claim) + " |";
      for (const std::string& f : families) {
        std::string verdict = "not run";
        if (by_family.count(f))
          for (const ConvergedClaim& c : *by_family[f])
            if (c.result.claim == claim) verdict = c.result.verdict;
        row += " " + Cell(verdict) + " |";
      }
      line(row);
    }
  }
  line("");
  line("`formation reproduce` made " + std::to_string(runs.runs()) + " runs, " + FormatNumber(static_cast<double>(runs.steps())) +
       " engine steps in all.");

  const std::string text = out.str();
  WriteFileAtomically(options.report_path, text);
  return text;
}

}  // namespace formation
