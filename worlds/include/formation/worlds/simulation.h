// A world assembled and running: the engine, each follower's sensor and
// controller, each leader's trajectory. One tick is a named pipeline:
//   Sense -> Control -> Actuate -> Observe -> Integrate
// Observe records the tick (ground truth at t, the measurement and the
// command decided at t) before Integrate advances the engine to t + dt.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "formation/controllers/controller.h"
#include "formation/engine/engine.h"
#include "formation/engine/relative_sensor.h"
#include "formation/engine/trajectory.h"
#include "formation/worlds/world_spec.h"

namespace formation {

// Everything one formation link did at the current tick.
struct LinkTick {
  Eigen::Vector2d q_measured = Eigen::Vector2d::Zero();  // last q the controller used
  Eigen::Vector2d error_measured = Eigen::Vector2d::Zero();  // q_measured - q_d
  Eigen::Vector2d error_true = Eigen::Vector2d::Zero();      // ground-truth q - q_d
  Command command;
  ControlStatus status = ControlStatus::kHoldNoSample;
  bool saturated = false;
};

struct LinkRuntime {
  LinkSpec spec;
  int follower = -1;
  int leaders[2] = {-1, -1};
  double d = 0.0;
  std::unique_ptr<Controller> controller;
  ControllerState state;
  std::unique_ptr<RelativeSensor> sensor;
  LinkTick tick;
  std::vector<std::string> adaptive_names;
  std::vector<std::string> q_names;  // "l", "psi" or "l13", "l23"
};

class Simulation;

// Called at every tick's Observe stage (logging, metrics, rendering).
class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void Observe(const Simulation& sim) = 0;
};

class Simulation {
 public:
  // Throws WorldError (bad spec) or std::invalid_argument (bad values).
  explicit Simulation(const WorldSpec& world);

  // One tick: sense, control, actuate, observe (each observer in order);
  // then integrate, unless this is the last tick of the run.
  void Tick(const std::vector<TickObserver*>& observers, bool last = false);
  // Runs the whole duration: steps_total() integrations, steps_total() + 1 observations.
  void Run(const std::vector<TickObserver*>& observers);
  long long steps_total() const { return steps_total_; }
  long long tick_index() const { return tick_; }
  double time() const { return engine_->time(); }

  const WorldSpec& world() const { return world_; }
  const Engine& engine() const { return *engine_; }
  const std::vector<LinkRuntime>& links() const { return links_; }
  int robot_index(const std::string& name) const;

 private:
  void Sense();
  void Control();
  void Actuate();
  void Integrate();
  void ObserveTruth();

  WorldSpec world_;
  std::unique_ptr<Engine> engine_;
  std::vector<std::unique_ptr<Trajectory>> trajectories_;  // per robot, null if none
  std::vector<Command> commands_;                          // per robot, this tick
  std::vector<LinkRuntime> links_;
  long long steps_total_ = 0;
  long long control_stride_ = 1;
  long long tick_ = 0;
};

}  // namespace formation
