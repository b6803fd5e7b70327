#include "formation/worlds/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <limits>
#include <stdexcept>

#include "formation/core/geometry.h"
#include "formation/engine/kinematic_engine.h"
#include "formation/worlds/engines.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

// SplitMix64: decorrelates the seeds of the sensors drawn from one world seed.
std::uint64_t MixSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

long long StepsFor(double duration, double dt) { return std::llround(duration / dt); }

std::vector<std::string> QNames(const LinkSpec& spec, FormationKind kind) {
  if (kind == FormationKind::kLPsi) return {"l", "psi"};
  if (kind == FormationKind::kLL) return {"l13", "l23"};
  std::vector<std::string> names;
  for (const std::string& n : spec.leaders) names.push_back("l_" + n);
  return names;
}

ModeRuntime MakeMode(const std::string& follower, const LinkContext& context, std::vector<std::string> q_names,
                     const ControllerSpec& spec) {
  ModeRuntime mode;
  mode.kind = context.kind;
  mode.desired = context.desired;
  try {
    mode.controller = spec.Make(context);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("formation link of '" + follower + "': controller " + spec.type() + ": " + e.what());
  }
  mode.state = mode.controller->InitialState();
  mode.adaptive_names = mode.controller->AdaptiveNames();
  mode.q_names = std::move(q_names);
  const int n = static_cast<int>(mode.q_names.size());
  mode.q_measured = FormationVector::Zero(n);
  mode.error_measured = FormationVector::Zero(n);
  mode.error_true = FormationVector::Zero(n);
  return mode;
}

// The law's copy of a delivery, in place: its header and the targets the
// sensor saw; the `written` targets beyond them, left by an earlier link,
// are cleared, so `to` is the delivery itself.
void CopyDelivery(const RelativeMeasurement& from, RelativeMeasurement& to, int& written) {
  to.stamp = from.stamp;
  to.fresh = from.fresh;
  to.num_targets = from.num_targets;
  std::copy_n(from.targets, from.num_targets, to.targets);
  for (int i = from.num_targets; i < written; ++i) to.targets[i] = TargetObservation{};
  written = from.num_targets;
}

FormationVector FormationError(FormationKind kind, const FormationVector& q, const FormationVector& desired) {
  FormationVector e = q - desired;
  if (kind == FormationKind::kLPsi) e(1) = WrapAngle(e(1));
  return e;
}

}  // namespace

namespace {

std::map<std::string, EngineFactory>& Engines() {
  static std::map<std::string, EngineFactory> engines = {
      {"kinematic",
       [](const WorldSpec& world) -> std::unique_ptr<Engine> {
         std::vector<BodySpec> bodies;
         for (const RobotSpec& r : world.robots) bodies.push_back(r.body);
         return std::make_unique<KinematicEngine>(world.time_step, bodies);
       }},
  };
  return engines;
}

}  // namespace

void RegisterEngine(const std::string& name, EngineFactory factory) { Engines()[name] = std::move(factory); }

bool IsKnownEngine(const std::string& name) { return name == "bullet" || Engines().count(name) > 0; }

std::string KnownEngines() {
  std::set<std::string> names = {"bullet"};
  for (const auto& [name, factory] : Engines()) names.insert(name);
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::unique_ptr<Engine> MakeEngine(const WorldSpec& world) {
  auto it = Engines().find(world.engine);
  if (it == Engines().end()) {
    std::string known;
    for (const auto& [name, factory] : Engines()) known += (known.empty() ? "" : ", ") + name;
    throw WorldError(world.source + ": engine '" + world.engine + "' is not available in this program (available: " +
                     known + ")");
  }
  return it->second(world);
}

Simulation::Simulation(const WorldSpec& world) : Simulation(world, MakeEngine(world)) {}

Simulation::Simulation(const WorldSpec& world, std::unique_ptr<Engine> engine)
    : world_(world), engine_(std::move(engine)) {
  ValidateWorld(world_);
  if (!engine_ || engine_->num_bodies() != static_cast<int>(world_.robots.size()))
    throw std::invalid_argument("the engine must hold exactly the world's robots, in order");
  if (std::abs(engine_->time_step() - world_.time_step) > 1e-15)
    throw std::invalid_argument("the engine's time step differs from the world's");

  for (const RobotSpec& r : world_.robots) {
    trajectories_.push_back(r.trajectory ? std::visit([](const auto& s) { return MakeTrajectory(s); }, *r.trajectory)
                                         : nullptr);
  }
  commands_.resize(world_.robots.size());
  for (std::size_t i = 0; i < world_.robots.size(); ++i)
    commands_[i] = {Command::Mode::kVelocity, world_.robots[i].body.v0, world_.robots[i].body.w0};

  for (const LinkSpec& spec : world_.links) {
    LinkRuntime link;
    link.spec = spec;
    link.follower = robot_index(spec.follower);
    for (const std::string& leader : spec.leaders) link.leaders.push_back(robot_index(leader));
    const RobotSpec& follower = world_.robots[link.follower];
    link.d = follower.d;
    LinkContext context;
    context.kind = spec.kind;
    context.d = link.d;
    if (spec.kind == FormationKind::kGraph) {
      context.desired = Eigen::Map<const Eigen::VectorXd>(spec.distances.data(), static_cast<Eigen::Index>(spec.distances.size()));
      for (int k : link.leaders) context.neighbour_d.push_back(world_.robots[k].d);
    } else {
      context.desired = spec.desired;
    }
    link.primary = MakeMode(spec.follower, context, QNames(spec, spec.kind), spec.controller);
    if (spec.avoid) {
      for (const std::string& o : spec.avoid->obstacles) link.obstacles.push_back(robot_index(o));
      LinkContext avoid;
      avoid.kind = FormationKind::kLL;
      avoid.d = link.d;
      avoid.desired = spec.avoid->desired;
      link.avoid = MakeMode(spec.follower, avoid, QNames(spec, FormationKind::kLL), spec.avoid->controller);
    }
    link.sensor = std::make_unique<RelativeSensor>(*follower.sensor, follower.d,
                                                   MixSeed(world_.seed, static_cast<std::uint64_t>(link.follower)));
    link.command = link.primary.state.last_command;
    links_.push_back(std::move(link));
  }

  steps_total_ = StepsFor(world_.duration, world_.time_step);
  if (world_.control_rate > 0.0) {
    control_stride_ = std::max<long long>(1, std::llround(1.0 / (world_.control_rate * world_.time_step)));
  }
}

int Simulation::robot_index(const std::string& name) const {
  for (std::size_t i = 0; i < world_.robots.size(); ++i)
    if (world_.robots[i].body.name == name) return static_cast<int>(i);
  throw WorldError(world_.source + ": unknown robot '" + name + "'");
}

void Simulation::ReplaceController(const std::string& follower, std::unique_ptr<Controller> controller) {
  if (!controller) throw std::invalid_argument("ReplaceController: no controller");
  if (tick_ != 0) throw std::invalid_argument("ReplaceController: the run has started");
  const int index = robot_index(follower);
  for (LinkRuntime& link : links_) {
    if (link.follower != index) continue;
    if (controller->kind() != link.primary.kind)
      throw std::invalid_argument("ReplaceController: '" + follower + "' keeps a formation of another kind");
    link.primary.controller = std::move(controller);
    link.primary.state = link.primary.controller->InitialState();
    link.primary.adaptive_names = link.primary.controller->AdaptiveNames();
    if (!link.avoiding()) link.command = link.primary.state.last_command;
    return;
  }
  throw WorldError(world_.source + ": robot '" + follower + "' is not a follower");
}

void Simulation::Sense() {
  const double t = engine_->time();
  for (LinkRuntime& link : links_) {
    targets_.clear();
    for (int k : link.leaders) targets_.push_back(engine_->State(k));
    for (int o : link.obstacles) targets_.push_back(engine_->State(o));
    link.sensor->Sample(t, engine_->State(link.follower), targets_);
  }
}

void Simulation::Control() {
  const double t = engine_->time();
  const double dt = engine_->time_step();
  for (std::size_t i = 0; i < trajectories_.size(); ++i)
    if (trajectories_[i]) commands_[i] = trajectories_[i]->Next(t, dt, engine_->State(static_cast<int>(i)));
  if (tick_ % control_stride_ != 0) return;
  for (LinkRuntime& link : links_) {
    const RelativeMeasurement& seen = link.sensor->Deliver(t);  // in place, until the next Sense
    const int num_leaders = static_cast<int>(link.leaders.size());

    // Switching decides on fresh samples of the leader and the obstacles only.
    if (link.avoid && seen.fresh) {
      const std::span<const TargetObservation> obstacles(seen.targets + num_leaders, link.obstacles.size());
      const TargetObservation& leader = seen.targets[0];
      const LeaderObstacleTarget target = link.spec.avoid->target();
      if (auto event = UpdateSwitching(link.spec.avoid->switching, target, t, leader, obstacles, link.switching)) {
        link.last_cause = event->cause;
        if (event->refused) {
          link.refusals.push_back(*event);
        } else {
          // The mode entered keeps its own adaptive state; it restarts its
          // update clock and holds the command in force until its first update.
          ModeRuntime& entered = link.active();
          entered.state.last_update = std::numeric_limits<double>::quiet_NaN();
          entered.state.last_command = link.command;
          link.switches.push_back(*event);
        }
      }
      int watched = link.switching.obstacle;  // the one avoided, else the nearest seen
      if (watched < 0)
        for (std::size_t i = 0; i < obstacles.size(); ++i)
          if (obstacles[i].ok() && (watched < 0 || obstacles[i].range < obstacles[watched].range))
            watched = static_cast<int>(i);
      link.feasibility_margin.reset();
      if (watched >= 0 && leader.ok() && obstacles[watched].ok())
        link.feasibility_margin = FeasibilityMargin(LeaderObstacleDistance(leader, obstacles[watched]), target);
    }

    ModeRuntime& mode = link.active();
    ControlInput& in = input_;
    in.t = t;
    in.odometry = engine_->ReadOdometry(link.follower);
    CopyDelivery(seen, in.measurement, input_targets_);
    in.oracle = LeaderOracle{};
    int oracle_bodies[2] = {link.leaders[0], num_leaders > 1 ? link.leaders[1] : -1};
    if (link.avoiding()) {
      // l-l with (leader, obstacle as a virtual leader).
      in.measurement.num_targets = 2;
      in.measurement.targets[1] = seen.targets[num_leaders + link.switching.obstacle];
      oracle_bodies[1] = link.obstacles[link.switching.obstacle];
    } else {
      in.measurement.num_targets = num_leaders;
    }
    if (mode.controller->uses_oracle()) {
      in.oracle.valid = true;
      for (int k = 0; k < 2; ++k)
        if (oracle_bodies[k] >= 0) in.oracle.leaders[k] = {engine_->State(oracle_bodies[k]).v, engine_->State(oracle_bodies[k]).w};
    }
    const ControlOutput out = mode.controller->Update(in, mode.state);
    link.singularity_margin.reset();
    if (link.avoiding() && in.measurement.targets[0].ok() && in.measurement.targets[1].ok()) {
      const LLGeometry g = LLFromObservations(in.measurement.targets[0], in.measurement.targets[1]);
      link.singularity_margin = std::abs(std::sin(g.gamma2 - g.gamma1));
    }
    link.command = out.command;
    link.status = out.status;
    if (out.status == ControlStatus::kOk || out.status == ControlStatus::kNearSingular ||
        out.status == ControlStatus::kTooClose || out.status == ControlStatus::kNonFinite) {
      if (out.q.size() != mode.desired.size())
        throw std::runtime_error("formation link of '" + link.spec.follower + "': law '" +
                                 (link.avoiding() ? link.spec.avoid->controller : link.spec.controller).type() +
                                 "' reported q with " + std::to_string(out.q.size()) + " entries, expected " +
                                 std::to_string(mode.desired.size()));
      mode.measured = true;
      mode.q_measured = out.q;
      mode.error_measured = FormationError(mode.kind, out.q, mode.desired);
      if (out.q_rate_valid) {
        mode.rate_measured = true;
        mode.q_rate = out.q_rate;
      }
    }
    commands_[link.follower] = out.command;
  }
}

void Simulation::Actuate() {
  for (std::size_t i = 0; i < commands_.size(); ++i) engine_->ApplyCommand(static_cast<int>(i), commands_[i]);
}

void Simulation::ObserveTruth() {
  for (LinkRuntime& link : links_) {
    const Pose2 f = engine_->State(link.follower).pose;
    const Pose2 leader = engine_->State(link.leaders[0]).pose;
    FormationVector q;
    if (link.spec.kind == FormationKind::kLPsi) {
      const LPsiGeometry g = LPsiFromPoses(leader, f, link.d);
      q = Eigen::Vector2d{g.l, g.psi};
    } else if (link.spec.kind == FormationKind::kLL) {
      const LLGeometry g = LLFromPoses(leader, engine_->State(link.leaders[1]).pose, f, link.d);
      q = Eigen::Vector2d{g.l13, g.l23};
    } else {
      // Distances between reference points C, as a graph law keeps them.
      const Pose2 c = ReferencePoint(f, link.d);
      q.resize(static_cast<Eigen::Index>(link.leaders.size()));
      for (std::size_t k = 0; k < link.leaders.size(); ++k) {
        const Pose2 n = ReferencePoint(engine_->State(link.leaders[k]).pose, world_.robots[link.leaders[k]].d);
        q(static_cast<Eigen::Index>(k)) = std::hypot(n.x - c.x, n.y - c.y);
      }
    }
    link.primary.error_true = FormationError(link.primary.kind, q, link.primary.desired);
    if (link.avoid) {
      link.avoid->error_true.setZero();
      if (link.avoiding()) {
        const Pose2 obstacle = engine_->State(link.obstacles[link.switching.obstacle]).pose;
        const LLGeometry g = LLFromPoses(leader, obstacle, f, link.d);
        link.avoid->error_true = FormationError(FormationKind::kLL, Eigen::Vector2d{g.l13, g.l23}, link.avoid->desired);
      }
    }
    link.saturated = engine_->Saturated(link.follower);
  }
}

namespace {

// Three significant digits, for messages.
std::string Short(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v);
  return buffer;
}

bool Finite(const BodyState& s) {
  return std::isfinite(s.pose.x) && std::isfinite(s.pose.y) && std::isfinite(s.pose.theta) && std::isfinite(s.v) &&
         std::isfinite(s.w);
}

}  // namespace

std::string_view ToString(RunStatus status) {
  switch (status) {
    case RunStatus::kRunning: return "running";
    case RunStatus::kCompleted: return "completed";
    case RunStatus::kDiverged: return "diverged";
    case RunStatus::kTippedOver: return "tipped_over";
  }
  return "unknown";
}

void Simulation::Judge(bool with_truth) {
  if (outcome_.stopped()) return;
  const double t = engine_->time();
  auto stop = [&](RunStatus status, const std::string& detail) {
    if (outcome_.stopped()) return;
    outcome_ = {status, t, detail};
  };
  // Non-finite ground truth: the links that see the body say so in their status.
  for (int i = 0; i < engine_->num_bodies(); ++i) {
    if (Finite(engine_->State(i))) continue;
    stop(RunStatus::kDiverged, world_.robots[i].body.name + ": the state is not finite");
    for (LinkRuntime& link : links_)
      if (link.follower == i || std::find(link.leaders.begin(), link.leaders.end(), i) != link.leaders.end())
        link.status = ControlStatus::kNonFinite;  // every leader or neighbour, however many the link has
  }
  for (LinkRuntime& link : links_) {
    const std::string& f = link.spec.follower;
    if (!std::isfinite(link.command.a) || !std::isfinite(link.command.b)) {
      link.status = ControlStatus::kNonFinite;
      stop(RunStatus::kDiverged, f + ": the command is not finite");
    }
    if (!with_truth) continue;
    for (const ModeRuntime* mode : {&link.primary, link.avoiding() ? &*link.avoid : nullptr}) {
      if (!mode) continue;
      auto prefix = [&] { return mode == &link.primary ? f + ": " : f + ": avoid."; };  // for messages only
      for (int k = 0; k < 2; ++k) {
        const double e = mode->error_true(k);
        const std::string& q = mode->q_names[k];
        if (!std::isfinite(e)) {
          link.status = ControlStatus::kNonFinite;
          stop(RunStatus::kDiverged, prefix() + q + " error is not finite");
          continue;
        }
        auto bound = world_.metrics.max_error.find(q);
        if (bound != world_.metrics.max_error.end() && std::abs(e) > bound->second)
          stop(RunStatus::kDiverged,
               prefix() + "|" + q + " error| " + Short(std::abs(e)) + " > max_error " + Short(bound->second));
      }
    }
  }
  for (int i = 0; i < engine_->num_bodies(); ++i) {
    const double tilt = engine_->Tilt(i);
    if (tilt > world_.metrics.max_tilt && !world_.robots[i].obstacle)  // the robot's spec only when it leans
      stop(RunStatus::kTippedOver, world_.robots[i].body.name + ": tilted " + Short(tilt) +
                                       " rad from upright (> max_tilt " + Short(world_.metrics.max_tilt) + " rad)");
  }
}

void Simulation::Integrate() { engine_->Step(); }

void Simulation::Tick(const std::vector<TickObserver*>& observers, bool last) {
  Sense();
  Control();
  Actuate();
  // Ground truth only at the ticks that read it: an observer's, a max_error
  // bound's, the last one's, and the one that stops a run.
  bool truth = last || !world_.metrics.max_error.empty();
  for (std::size_t i = 0; i < observers.size() && !truth; ++i) truth = observers[i]->ReadsTruth(*this);
  if (truth) ObserveTruth();
  Judge(truth);
  if (!truth && outcome_.stopped()) ObserveTruth();
  if (last && !outcome_.stopped()) outcome_ = {RunStatus::kCompleted, engine_->time(), ""};
  for (TickObserver* o : observers) o->Observe(*this);
  if (!last && !outcome_.stopped()) {
    Integrate();
    ++tick_;
  }
}

void Simulation::Run(const std::vector<TickObserver*>& observers) {
  for (long long k = 0; k < steps_total_ && !outcome_.stopped(); ++k) Tick(observers);
  if (!outcome_.stopped()) Tick(observers, /*last=*/true);
}

}  // namespace formation
