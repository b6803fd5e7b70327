// A world assembled and running: the engine, each follower's sensor and
// controller, each leader's trajectory. One tick is a named pipeline:
//   Sense -> Control -> Actuate -> Judge -> Observe -> Integrate
// Judge decides whether the run can go on (every state, command and error
// finite and within the world's bounds, every robot upright); Observe
// records the tick (ground truth at t, the measurement and the command
// decided at t) before Integrate advances the engine to t + dt. A run that
// Judge stops is observed once more, at the tick that stopped it, and ends.
// Ground truth (each link's error_true and saturated) is worked out only at
// the ticks that read it: those where an observer says it does
// (TickObserver::ReadsTruth; the metrics at every tick, the log at its own
// rate), every tick when metrics.max_error bounds an error, the last tick
// and the tick that stops a run. Judge checks the errors at those ticks.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formation/controllers/controller.h"
#include "formation/controllers/switching.h"
#include "formation/engine/engine.h"
#include "formation/engine/relative_sensor.h"
#include "formation/engine/trajectory.h"
#include "formation/worlds/world_spec.h"

namespace formation {

// One formation a link can keep: its model, desired q, law and law state,
// and what it measured at the current tick.
struct ModeRuntime {
  FormationKind kind = FormationKind::kLPsi;
  FormationVector desired;  // (l, psi), (l13, l23) or one distance per neighbour
  std::unique_ptr<Controller> controller;
  ControllerState state;
  std::vector<std::string> q_names;  // "l", "psi"; "l13", "l23"; or "l_NEIGHBOUR" per neighbour
  std::vector<std::string> adaptive_names;
  bool measured = false;  // the law has used a measurement (q_measured and error_measured are set)
  FormationVector q_measured;      // last q the law used
  FormationVector error_measured;  // q_measured - q_d
  bool rate_measured = false;      // q_rate is set (the sensor has had two samples)
  FormationVector q_rate;          // last q' from the sensor's rate estimates
  FormationVector error_true;      // ground-truth q - q_d (0 while inactive), at the ticks that read it
};

struct LinkRuntime {
  LinkSpec spec;
  int follower = -1;
  std::vector<int> leaders;    // bodies of the leaders or neighbours, in the link's order
  std::vector<int> obstacles;  // bodies watched for leader-obstacle switching
  double d = 0.0;
  std::unique_ptr<RelativeSensor> sensor;  // targets: leaders, then obstacles
  ModeRuntime primary;                     // the link's own formation
  std::optional<ModeRuntime> avoid;        // l-l with (leader, obstacle), when configured
  SwitchingState switching;
  std::vector<SwitchEvent> switches;
  std::vector<SwitchEvent> refusals;        // entries into leader-obstacle refused (infeasible target)
  std::optional<SwitchCause> last_cause;    // of the latest switch or refusal
  // From the last sample the switching used: FeasibilityMargin of the
  // obstacle avoided (in leader-follower mode, of the nearest obstacle seen);
  // none unless the sample showed both it and the leader.
  std::optional<double> feasibility_margin;
  // In leader-obstacle mode, |sin(g2 - g1)| = |det G| / d of the sample the
  // l-l law used (0: singular; the laws damp G^-1 below their singular_sine).
  std::optional<double> singularity_margin;
  // This tick:
  Command command;
  ControlStatus status = ControlStatus::kHoldNoSample;
  bool saturated = false;  // with the ground truth (at the ticks that read it)

  bool avoiding() const { return switching.mode == FormationMode::kLeaderObstacle; }
  const ModeRuntime& active() const { return avoiding() ? *avoid : primary; }
  ModeRuntime& active() { return avoiding() ? *avoid : primary; }
};

// How a run stands: running, or why it ended.
enum class RunStatus : std::uint8_t {
  kRunning,
  kCompleted,   // the whole duration was simulated
  kDiverged,    // a state, command or error became non-finite, or an error passed its bound
  kTippedOver,  // a robot leaned further than metrics.max_tilt from upright (physics engines)
};
std::string_view ToString(RunStatus status);  // "running", "completed", "diverged", "tipped_over"

struct RunOutcome {
  RunStatus status = RunStatus::kRunning;
  double t = 0.0;      // s, when it ended
  std::string detail;  // what stopped it, e.g. "r2: the command is not finite"
  bool stopped() const { return status == RunStatus::kDiverged || status == RunStatus::kTippedOver; }
};

class Simulation;

// Called at every tick's Observe stage (logging, metrics, rendering).
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void Observe(const Simulation& sim) = 0;
  // Whether this tick's Observe reads the links' ground truth (error_true,
  // saturated): asked before Judge, at the tick's time and index. The
  // simulation works the truth out only at ticks that need it.
  virtual bool ReadsTruth(const Simulation& /*sim*/) const { return true; }
};

class Simulation {
 public:
  // Throws WorldError (bad spec) or std::invalid_argument (bad values).
  explicit Simulation(const WorldSpec& world);
  // With an engine built elsewhere (e.g. a physics engine for the same
  // bodies, in the order of world.robots). Its time step must equal the world's.
  Simulation(const WorldSpec& world, std::unique_ptr<Engine> engine);

  // One tick: sense, control, actuate, judge, observe (each observer in
  // order); then integrate, unless this is the last tick of the run or
  // Judge has stopped it (outcome().stopped()).
  void Tick(const std::vector<TickObserver*>& observers, bool last = false);
  // Runs the whole duration (steps_total() integrations, steps_total() + 1
  // observations), or until Judge stops it.
  void Run(const std::vector<TickObserver*>& observers);
  const RunOutcome& outcome() const { return outcome_; }
  long long steps_total() const { return steps_total_; }
  long long tick_index() const { return tick_; }
  double time() const { return engine_->time(); }

  const WorldSpec& world() const { return world_; }
  const Engine& engine() const { return *engine_; }
  const std::vector<LinkRuntime>& links() const { return links_; }
  int robot_index(const std::string& name) const;

  // Puts `controller` in place of the law of `follower`'s own formation (not
  // its avoidance law), with the controller's initial state and adaptive
  // names. Before the first tick only; the formation kind must be the same.
  // Throws WorldError for an unknown follower, std::invalid_argument otherwise.
  void ReplaceController(const std::string& follower, std::unique_ptr<Controller> controller);

 private:
  void Sense();
  void Control();
  void Actuate();
  void Integrate();
  void ObserveTruth();
  void Judge(bool with_truth);  // with_truth: this tick's ground truth is worked out; check the errors too

  WorldSpec world_;
  std::unique_ptr<Engine> engine_;
  std::vector<std::unique_ptr<Trajectory>> trajectories_;  // per robot, null if none
  std::vector<Command> commands_;                          // per robot, this tick
  std::vector<LinkRuntime> links_;
  std::vector<BodyState> targets_;  // Sense's, per link in turn
  ControlInput input_;              // Control's, filled in place per link in turn
  int input_targets_ = 0;           // targets of input_.measurement written so far
  long long steps_total_ = 0;
  long long control_stride_ = 1;
  long long tick_ = 0;
  RunOutcome outcome_;
};

}  // namespace formation
