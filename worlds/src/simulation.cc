#include "formation/worlds/simulation.h"

#include <cmath>
#include <stdexcept>

#include "formation/controllers/geometry.h"
#include "formation/engine/kinematic_engine.h"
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

}  // namespace

Simulation::Simulation(const WorldSpec& world) : world_(world) {
  ValidateWorld(world_);
  std::vector<BodySpec> bodies;
  for (const RobotSpec& r : world_.robots) bodies.push_back(r.body);
  if (world_.engine != "kinematic")
    throw WorldError(world_.source + ": unknown engine '" + world_.engine + "' (known: kinematic)");
  engine_ = std::make_unique<KinematicEngine>(world_.time_step, bodies);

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
    for (std::size_t k = 0; k < spec.leaders.size(); ++k) link.leaders[k] = robot_index(spec.leaders[k]);
    const RobotSpec& follower = world_.robots[link.follower];
    link.d = follower.d;
    link.controller = spec.controller.make(spec.kind, spec.desired, link.d);
    link.state = link.controller->InitialState();
    link.sensor = std::make_unique<RelativeSensor>(*follower.sensor, follower.d,
                                                   MixSeed(world_.seed, static_cast<std::uint64_t>(link.follower)));
    link.adaptive_names = link.controller->AdaptiveNames();
    link.q_names = spec.kind == FormationKind::kLPsi ? std::vector<std::string>{"l", "psi"}
                                                     : std::vector<std::string>{"l13", "l23"};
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

void Simulation::Sense() {
  const double t = engine_->time();
  for (LinkRuntime& link : links_) {
    BodyState targets[2];
    const int n = link.spec.kind == FormationKind::kLPsi ? 1 : 2;
    for (int k = 0; k < n; ++k) targets[k] = engine_->State(link.leaders[k]);
    link.sensor->Sample(t, engine_->State(link.follower), std::span<const BodyState>(targets, n));
  }
}

void Simulation::Control() {
  const double t = engine_->time();
  const double dt = engine_->time_step();
  for (std::size_t i = 0; i < trajectories_.size(); ++i)
    if (trajectories_[i]) commands_[i] = trajectories_[i]->Next(t, dt, engine_->State(static_cast<int>(i)));
  if (tick_ % control_stride_ != 0) return;
  for (LinkRuntime& link : links_) {
    ControlInput in;
    in.t = t;
    in.odometry = engine_->ReadOdometry(link.follower);
    in.measurement = link.sensor->Deliver(t);
    const ControlOutput out = link.controller->Update(in, link.state);
    link.tick.command = out.command;
    link.tick.status = out.status;
    if (out.status == ControlStatus::kOk || out.status == ControlStatus::kNearSingular ||
        out.status == ControlStatus::kTooClose) {
      link.tick.q_measured = out.q;
      Eigen::Vector2d e = out.q - link.spec.desired;
      if (link.spec.kind == FormationKind::kLPsi) e(1) = WrapAngle(e(1));
      link.tick.error_measured = e;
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
    Eigen::Vector2d q;
    if (link.spec.kind == FormationKind::kLPsi) {
      const LPsiGeometry g = LPsiFromPoses(engine_->State(link.leaders[0]).pose, f, link.d);
      q = {g.l, g.psi};
    } else {
      const LLGeometry g =
          LLFromPoses(engine_->State(link.leaders[0]).pose, engine_->State(link.leaders[1]).pose, f, link.d);
      q = {g.l13, g.l23};
    }
    Eigen::Vector2d e = q - link.spec.desired;
    if (link.spec.kind == FormationKind::kLPsi) e(1) = WrapAngle(e(1));
    link.tick.error_true = e;
    link.tick.saturated = engine_->Saturated(link.follower);
  }
}

void Simulation::Integrate() { engine_->Step(); }

void Simulation::Tick(const std::vector<TickObserver*>& observers, bool last) {
  Sense();
  Control();
  Actuate();
  ObserveTruth();
  for (TickObserver* o : observers) o->Observe(*this);
  if (!last) {
    Integrate();
    ++tick_;
  }
}

void Simulation::Run(const std::vector<TickObserver*>& observers) {
  for (long long k = 0; k < steps_total_; ++k) Tick(observers);
  Tick(observers, /*last=*/true);
}

}  // namespace formation
