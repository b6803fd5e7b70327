#include "formation/worlds/reproduction.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <sstream>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "formation/core/geometry.h"
#include "formation/worlds/run.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

// The config of a shipped world's law, which the reproduction knows.
template <class T>
const T& Config(const ControllerSpec& spec) {
  const T* config = spec.As<T>();
  if (!config) throw std::logic_error("reproduction: unexpected law '" + spec.type() + "'");
  return *config;
}

namespace fs = std::filesystem;

// What one run did, sampled at every tick of its first link.
class Recorder final : public TickObserver {
 public:
  struct Sample {
    double t;
    Eigen::Vector2d error;        // primary formation, ground truth
    Eigen::Vector2d avoid_error;  // leader-obstacle formation (while avoiding)
    bool avoiding;
    Eigen::Matrix<double, ControllerState::kMaxAdaptive, 1> adaptive, avoid_adaptive;
    double obstacle_distance;  // follower C to the avoided obstacle (while avoiding)
  };
  void Observe(const Simulation& sim) override {
    const LinkRuntime& link = sim.links().front();
    Sample s;
    s.t = sim.time();
    s.error = link.primary.error_true;
    s.avoiding = link.avoiding();
    s.avoid_error = link.avoid ? Eigen::Vector2d(link.avoid->error_true) : Eigen::Vector2d::Zero();
    s.adaptive = link.primary.state.adaptive;
    s.avoid_adaptive = link.avoid ? link.avoid->state.adaptive : s.adaptive;
    s.obstacle_distance = std::numeric_limits<double>::quiet_NaN();
    if (s.avoiding) {
      const Pose2 f = ReferencePoint(sim.engine().State(link.follower).pose, link.d);
      const Pose2 o = sim.engine().State(link.obstacles[link.switching.obstacle]).pose;
      s.obstacle_distance = std::hypot(f.x - o.x, f.y - o.y);
    }
    samples.push_back(s);
  }
  std::vector<Sample> samples;
};

std::string Fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}
std::string Seconds(double t) { return Fmt("%.2f s", t); }
bool Finite(const Eigen::Vector2d& v) { return std::isfinite(v(0)) && std::isfinite(v(1)); }

struct Run {
  std::string name, variant, world_file;
  WorldSpec world;
  nlohmann::json summary;
  Recorder recorder;
};

// Divergence: the first time the error norm exceeds 10x its initial norm (or
// stops being finite), or -1.
double DivergenceTime(const std::vector<Recorder::Sample>& s, bool avoid) {
  double e0 = -1.0;  // the error norm when the formation was first kept
  for (const Recorder::Sample& x : s) {
    if (avoid && !x.avoiding) continue;
    if (e0 < 0.0) e0 = std::max((avoid ? x.avoid_error : x.error).norm(), 1e-9);
    const Eigen::Vector2d& e = avoid ? x.avoid_error : x.error;
    if (!Finite(e) || e.norm() > 10.0 * e0) return x.t;
  }
  return -1.0;
}

// The time after which the adaptive parameters (entries [from, to)) stay
// within 2 % of their final values (relative to the largest final magnitude).
double AdaptiveSettling(const std::vector<Recorder::Sample>& s, int from, int to, bool avoid) {
  const auto& last = avoid ? s.back().avoid_adaptive : s.back().adaptive;
  const double scale = std::max(1e-12, last.segment(from, to - from).cwiseAbs().maxCoeff());
  double settled = 0.0;
  for (const auto& x : s) {
    const auto& a = avoid ? x.avoid_adaptive : x.adaptive;
    if (((a - last).segment(from, to - from).cwiseAbs().maxCoeff()) > 0.02 * scale) settled = x.t;
  }
  return settled;
}

// theta_hat beyond this is taken as running away (the paper's theta_hat(0) is (1, 2, 3)).
constexpr double kUnbounded = 1e6;

// The first time in [from, to) after which both avoidance errors stay inside
// their bands for `hold` seconds (or to the end of the interval), or -1.
double SettledAndHeld(const std::vector<Recorder::Sample>& s, double from, double to, const Eigen::Vector2d& band,
                      double hold) {
  double inside_since = -1.0;
  for (const Recorder::Sample& x : s) {
    if (x.t < from || x.t >= to || !x.avoiding) continue;
    const bool inside = std::abs(x.avoid_error(0)) <= band(0) && std::abs(x.avoid_error(1)) <= band(1);
    if (!inside) {
      inside_since = -1.0;
      continue;
    }
    if (inside_since < 0.0) inside_since = x.t;
    if (x.t - inside_since >= hold) return inside_since;
  }
  return -1.0;
}

class Report {
 public:
  void Heading(const std::string& text) { out_ << "\n## " << text << "\n\n"; }
  void Text(const std::string& text) { out_ << text << "\n"; }
  void TableStart() {
    out_ << "| claim | variant | measured | verdict |\n|---|---|---|---|\n";
  }
  void Row(const std::string& claim, const std::string& variant, const std::string& measured,
           const std::string& verdict) {
    out_ << "| " << claim << " | " << variant << " | " << measured << " | " << verdict << " |\n";
  }
  std::string str() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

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

}  // namespace

std::string Reproduce(const ReproductionOptions& options) {
  std::vector<std::unique_ptr<Run>> runs;
  auto run = [&](const std::string& name, const std::string& file, const std::string& variant,
                 const DocumentChange& change) -> Run& {
    auto r = std::make_unique<Run>();
    r->name = name;
    r->variant = variant;
    r->world_file = (fs::path(options.worlds_dir) / file).string();
    std::string text = LoadWorldFile(r->world_file).document;
    if (change) {
      YAML::Node root = YAML::Load(text);
      change(root);
      YAML::Emitter out;
      out << root;
      text = std::string(out.c_str()) + "\n";
    }
    r->world = ParseWorld(text, r->world_file);
    if (options.progress) std::fprintf(stderr, "reproduce: %s\n", name.c_str());
    RunOptions ro;
    ro.out_dir = (fs::path(options.out_dir) / name).string();
    ro.progress = options.progress;
    ro.observers = {&r->recorder};
    ro.world_comment = "A run of `formation reproduce` (" + name + ").";
    r->summary = RunWorld(r->world, ro).summary;
    runs.push_back(std::move(r));
    return *runs.back();
  };

  Report report;
  report.Text("# Reproduction of the paper's simulations");
  report.Text("");
  report.Text("Generated by `formation reproduce` (do not edit by hand). Each of the paper's three");
  report.Text("simulations runs from its world file in `worlds/paper/` (every choice the paper leaves");
  report.Text("open is written there) on the ideal kinematic engine, under every variant of its law.");
  report.Text("Errors are ground truth. \"Settled at T\" means inside the band from T to the end of the run,");
  report.Text("the band being the larger of 2 % of the initial error and the tolerance (with the paper's ideal");
  report.Text("sensors, 0.1 % of a desired distance or 1 mrad); \"not settled\" means outside it at the end.");
  report.Text("A run whose state or command stops being finite stops there, as diverged. Each run's `log.csv`");
  report.Text("and `summary.json` (the figures' data) are in `" + options.out_dir + "/<run>/`.");

  // Simulation 1: first order.
  report.Heading("Simulation 1: first-order law (17)-(18), l-psi, q_d = (200, 2 pi/3)");
  report.TableStart();
  for (const char* name : {"published", "lyapunov"}) {
    Run& r = run(std::string("sim1_") + name, "sim1_first_order.yaml", name, SetVariant(name));
    const auto& link = r.summary["links"][0];
    const bool settled = link["settling_time"].is_number();
    report.Row("errors -> 0 in < 1 s", name, SettlingText(link),
               settled && link["settling_time"].get<double>() < 1.0 ? "holds" : "fails");
    const double os_l = link["errors"]["l"]["overshoot_percent"].get<double>();
    const double os_psi = link["errors"]["psi"]["overshoot_percent"].get<double>();
    const bool no_overshoot = os_l < 2.0 && os_psi < 2.0;
    report.Row("no overshoot", name, Fmt("l %.1f %%", os_l) + ", " + Fmt("psi %.1f %%", os_psi) + " of the initial error",
               no_overshoot ? "holds" : "fails");
    const double g_settle = AdaptiveSettling(r.recorder.samples, 0, 2, false);
    const auto& g = r.recorder.samples.back().adaptive;
    report.Row("gamma_bar converges in ~20 s", name,
               "within 2 % of its final (" + Fmt("%.3g", g(0)) + ", " + Fmt("%.3g", g(1)) + ") from " +
                   Seconds(g_settle),
               g_settle < r.world.duration * 0.9 ? (g_settle <= 30.0 ? "holds" : "holds, slower") : "fails (still moving)");
    const double final_psi = std::abs(link["errors"]["psi"]["final"].get<double>());
    report.Row("residual error (not claimed)", name,
               Fmt("|l~| %.2g", std::abs(link["errors"]["l"]["final"].get<double>())) + Fmt(", |psi~| %.2g rad", final_psi),
               "");
  }
  report.Text("");
  report.Text("The published adaptive law (18) and the corrected `lyapunov` form (see the README) behave");
  report.Text("alike here: at l = 200 and d = 10 the psi row of G is small (d / l = 0.05), so gamma_bar");
  report.Text("adapts slowly in that direction and a small psi error remains for the whole run.");

  // Simulation 2: second order, leader-follower.
  report.Heading("Simulation 2: second-order law (22)-(28), l-psi, q_d = (400, 2 pi/3), sinusoidal leader");
  report.TableStart();
  auto sim2_rows = [&](Run& r, const std::string& label) {
    const auto& link = r.summary["links"][0];
    const double diverged = DivergenceTime(r.recorder.samples, false);
    if (diverged >= 0.0) {
      std::string stopped;
      if (r.summary["status"] == "diverged")
        stopped = "; the run stopped as diverged at " + Seconds(r.summary["stopped_at"].get<double>()) + " (" +
                  r.summary["detail"].get<std::string>() + ")";
      report.Row("errors -> 0", label, "error norm passes 10x its initial value at " + Seconds(diverged) + stopped,
                 "fails: diverges");
      return;
    }
    report.Row("errors -> 0", label,
               SettlingText(link) + Fmt(", final |l~| %.2g", std::abs(link["errors"]["l"]["final"].get<double>())) +
                   Fmt(", |psi~| %.2g rad", std::abs(link["errors"]["psi"]["final"].get<double>())),
               link["settling_time"].is_number() ? "holds" : "fails");
    const double rms_tail = [&] {
      double sum = 0.0;
      int n = 0;
      for (const auto& s : r.recorder.samples)
        if (s.t >= 0.5 * r.world.duration) sum += s.error(0) * s.error(0), ++n;
      return n ? std::sqrt(sum / n) : 0.0;
    }();
    report.Row("sinusoidal path tracked", label, Fmt("RMS |l~| over the second half %.2g", rms_tail),
               rms_tail < 1e-3 * r.world.links[0].desired(0) ? "holds" : "fails");
    const auto& th = r.recorder.samples.back().adaptive;
    const double th_settle = AdaptiveSettling(r.recorder.samples, 0, 3, false);
    report.Row("theta_hat bounded", label,
               "final (" + Fmt("%.3g", th(0)) + ", " + Fmt("%.3g", th(1)) + ", " + Fmt("%.3g", th(2)) +
                   "), constant from " + Seconds(th_settle),
               std::isfinite(th.maxCoeff()) && th.head<3>().maxCoeff() < kUnbounded ? "holds" : "fails: runs away");
  };
  for (const char* name : {"published", "mapped"}) {
    Run& r = run(std::string("sim2_") + name, "sim2_second_order.yaml", name, SetVariant(name));
    sim2_rows(r, name);
  }
  {
    Run& r = run("sim2_mapped_1ms", "sim2_second_order.yaml", "mapped",
                 SetVariant("mapped", [](YAML::Node& root) { root["time_step"] = "0.001"; }));
    sim2_rows(r, "mapped, 1 ms step");
  }
  {
    // Start four times farther off (40 units, 0.2 rad).
    Run& r = run("sim2_mapped_far", "sim2_second_order.yaml", "mapped", SetVariant("mapped", [](YAML::Node& root) {
                   YAML::Node place = root["robots"][1]["place"];
                   place["l"] = "360";
                   place["psi"] = "2*pi/3 - 0.2";
                 }));
    sim2_rows(r, "mapped, 4x initial error");
  }
  report.Text("");
  report.Text("The printed law feeds u = K r + V_R straight to the accelerations. Near the formation the");
  report.Text("loop gain is -G K, and with the follower behind the leader (cos g1 < 0, as at psi_d = 2 pi/3)");
  report.Text("G K has an eigenvalue of negative real part: the printed law diverges, as the table shows.");
  report.Text("Through the measured G (`mapped`, u = G^-1 (K r + V_R)) the loop gain is -K and the law");
  report.Text("converges. Two limits of the law itself show in the extra rows: V_R is a relay of height");
  report.Text("rho in the limit eps -> 0, and at a 1 ms step its chatter feeds theta_hat; and s = (1, |e|,");
  report.Text("|e|^2) in the paper's units makes rho grow with the square of a large initial error.");

  // Simulation 3: leader-obstacle.
  report.Heading("Simulation 3: second-order law, leader-obstacle, q_d = (l13, l23) = (400, 400)");
  report.TableStart();
  for (const char* name : {"published", "mapped"}) {
    Run& r = run(std::string("sim3_") + name, "sim3_leader_obstacle.yaml", name, SetVariant(name));
    const auto& link = r.summary["links"][0];
    const auto& samples = r.recorder.samples;
    const auto& switches = link["switches"];
    std::string switch_text;
    for (std::size_t k = 0; k < switches.size() && k < 4; ++k) {
      const auto& e = switches[k];
      switch_text += (switch_text.empty() ? "" : "; ") + std::string("to ") + e["to"].get<std::string>() + " at " +
                     Seconds(e["t"].get<double>()) + " (" + e["reason"].get<std::string>() + ")";
    }
    if (switches.size() > 4) switch_text += "; ... " + std::to_string(switches.size()) + " switches in all";
    report.Row("switches on the obstacle's entry and exit", name,
               switch_text.empty() ? "no switch" : switch_text,
               switches.size() == 2 ? "holds" : (switches.empty() ? "fails: never switched" : "see measured"));
    if (switches.empty()) continue;
    const double t_in = switches[0]["t"].get<double>();
    const double diverged = DivergenceTime(samples, true);
    if (diverged >= 0.0 && diverged < (switches.size() > 1 ? switches[1]["t"].get<double>() : 1e300)) {
      report.Row("errors -> 0 in < 4 s", name,
                 "l-l error norm passes 10x its value at the switch at " + Seconds(diverged) + " (" +
                     Seconds(diverged - t_in) + " after it)",
                 "fails: diverges");
      continue;
    }
    const auto& avoid = link["avoid"];
    const double t_out = switches.size() > 1 ? switches[1]["t"].get<double>() : r.world.duration;
    const Eigen::Vector2d band{avoid["errors"]["l13"]["band"].get<double>(), avoid["errors"]["l23"]["band"].get<double>()};
    const double held = std::min(5.0, t_out - t_in);
    const double settled = SettledAndHeld(samples, t_in, t_out, band, held);
    report.Row("errors -> 0 in < 4 s (settling ~3.5 s)", name,
               settled < 0 ? "never inside the bands for " + Seconds(held)
                           : "both inside their bands " + Seconds(settled - t_in) + " after the switch, for " +
                                 Seconds(held) + " or more",
               settled >= 0 && settled - t_in < 4.0 ? "holds" : "fails");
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
    report.Row("no overshoot", name,
               Fmt("l23 crosses zero by %.1f %% of its error at the switch", os23) +
                   Fmt("; |l13~| (0 at the switch) stays <= %.3g", worst13),
               os23 < 2.0 && worst13 < band(0) ? "holds" : "fails");
    // Distance kept to the obstacle while settled.
    double worst = 0.0;
    const double settle_by = t_in + std::max(entered, 0.0);
    for (const auto& s : samples)
      if (s.avoiding && s.t >= settle_by) worst = std::max(worst, std::abs(s.obstacle_distance - r.world.links[0].avoid->desired(1)));
    report.Row("obstacle kept at its distance", name,
               Fmt("after settling |distance - 400| <= %.3g", worst) + " until the obstacle left",
               worst < 0.02 * r.world.links[0].avoid->desired(1) ? "holds" : "fails");
    const auto& th = samples.back().avoid_adaptive;
    report.Row("theta_hat bounded, converging", name,
               "final (" + Fmt("%.3g", th(0)) + ", " + Fmt("%.3g", th(1)) + ", " + Fmt("%.3g", th(2)) + ")",
               std::isfinite(th.maxCoeff()) && th.head<3>().maxCoeff() < kUnbounded ? "holds" : "fails: runs away");
    report.Row("formation regained after the obstacle (not claimed)", name, "l-psi " + SettlingText(link),
               link["settling_time"].is_number() ? "" : "not within the run");
  }
  report.Text("");
  report.Text("While avoiding, the obstacle's approach and later its fall behind make the l-l geometry");
  report.Text("change; the error grows again just before the obstacle leaves the sensor's field of view,");
  report.Text("which the \"obstacle kept at its distance\" row reports.");

  std::string text = report.str();
  WriteFileAtomically(options.report_path, text);
  return text;
}

}  // namespace formation
