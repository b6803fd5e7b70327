#include "formation/worlds/simulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "formation/engine/kinematic_engine.h"
#include "formation/worlds/engines.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

WorldSpec DefaultWorld() { return LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/default_kinematic.yaml"); }

std::string LogOf(const WorldSpec& w) {
  Simulation sim(w);
  CsvLogger logger(sim);
  sim.Run({&logger});
  return logger.text();
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
  return cells;
}

// A law that always stops the follower, with one adaptive parameter.
class StopLaw final : public Controller {
 public:
  explicit StopLaw(FormationKind kind) : kind_(kind) {}
  FormationKind kind() const override { return kind_; }
  Command::Mode command_mode() const override { return Command::Mode::kVelocity; }
  ControllerState InitialState() const override { return {}; }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override { return {{"stops", "1", "steps taken"}}; }
  ControlOutput Update(const ControlInput&, ControllerState& state) const override {
    state.adaptive(0) += 1.0;
    ControlOutput out;
    out.q = FormationVector::Zero(2);  // as the link's q has (l, psi)
    return out;
  }

 private:
  FormationKind kind_;
};

TEST(Simulation, ReplaceControllerPutsAnotherLawInTheTick) {
  WorldSpec w = DefaultWorld();
  w.duration = 2.0;
  Simulation sim(w);
  EXPECT_THROW(sim.ReplaceController("r3", std::make_unique<StopLaw>(FormationKind::kLPsi)), std::invalid_argument);
  EXPECT_THROW(sim.ReplaceController("r1", std::make_unique<StopLaw>(FormationKind::kLPsi)), WorldError);
  EXPECT_THROW(sim.ReplaceController("nobody", std::make_unique<StopLaw>(FormationKind::kLPsi)), WorldError);
  sim.ReplaceController("r2", std::make_unique<StopLaw>(FormationKind::kLPsi));
  CsvLogger logger(sim);
  const Pose2 start = sim.engine().State(sim.robot_index("r2")).pose;
  sim.Run({&logger});
  const Pose2 end = sim.engine().State(sim.robot_index("r2")).pose;
  EXPECT_EQ(start.x, end.x);
  EXPECT_EQ(start.y, end.y);
  EXPECT_GT(sim.links()[0].primary.state.adaptive(0), 10.0);  // called at each fresh sample
  EXPECT_NE(logger.text().find("r2.stops"), std::string::npos);
  EXPECT_THROW(sim.ReplaceController("r2", std::make_unique<StopLaw>(FormationKind::kLPsi)), std::invalid_argument);
}

TEST(Simulation, SameSeedGivesIdenticalLogBytes) {
  WorldSpec w = DefaultWorld();
  w.duration = 10.0;
  const std::string a = LogOf(w), b = LogOf(w);
  EXPECT_EQ(std::hash<std::string>{}(a), std::hash<std::string>{}(b));
  EXPECT_TRUE(a == b);
  w.seed += 1;  // the default world has a noisy sensor: another seed, another run
  EXPECT_NE(LogOf(w), a);
}

// Ground truth is worked out only at the ticks that read it: a log alone
// (truth at its own rate) is, byte for byte, the log written beside the
// metrics (truth at every tick); an observer that reads none leaves it as it
// was; and a run with no observer still ends with its last tick's truth.
TEST(Simulation, GroundTruthIsWorkedOutAtTheTicksThatReadIt) {
  WorldSpec w = DefaultWorld();
  w.duration = 5.0;
  Simulation alone(w);
  CsvLogger log_alone(alone);
  alone.Run({&log_alone});
  Simulation with_metrics(w);
  CsvLogger log_with_metrics(with_metrics);
  MetricsObserver metrics(with_metrics);
  with_metrics.Run({&log_with_metrics, &metrics});
  EXPECT_EQ(log_alone.text(), log_with_metrics.text());

  struct EveryTenth final : TickObserver {
    bool ReadsTruth(const Simulation& sim) const override { return sim.tick_index() % 10 == 0; }
    void Observe(const Simulation& sim) override {
      const double e = sim.links()[0].primary.error_true(0);
      if (sim.tick_index() % 10 == 0) {
        changes += e != last ? 1 : 0;
        last = e;
      } else if (e != last) {
        ++stale_broken;
      }
    }
    double last = std::numeric_limits<double>::quiet_NaN();
    int changes = 0, stale_broken = 0;
  } tenth;
  Simulation sparse(w);
  sparse.Run({&tenth});
  EXPECT_EQ(tenth.stale_broken, 0);
  EXPECT_GT(tenth.changes, 40);

  Simulation bare(w);
  bare.Run({});
  for (std::size_t i = 0; i < bare.links().size(); ++i)
    EXPECT_EQ(bare.links()[i].primary.error_true, with_metrics.links()[i].primary.error_true) << i;
}

TEST(Simulation, LogHasTheDocumentedColumnsAndRate) {
  WorldSpec w = DefaultWorld();
  w.duration = 2.0;
  w.log_rate = 100.0;
  const std::string log = LogOf(w);
  std::stringstream in(log);
  std::string header;
  std::getline(in, header);
  const std::vector<std::string> cols = Split(header);
  for (const char* name : {"t", "r1.x", "r1.y", "r1.theta", "r1.v", "r1.w", "r3.w", "r2.l", "r2.psi", "r2.l_err",
                           "r2.psi_err_true", "r2.gamma_bar0", "r2.gamma_bar1", "r2.status", "r3.l13", "r3.l23",
                           "r3.l23_err", "r3.u0", "r3.u1"}) {
    EXPECT_NE(std::find(cols.begin(), cols.end(), name), cols.end()) << name;
  }
  EXPECT_EQ(cols.front(), "t");
  std::size_t rows = 0;
  std::string last;
  for (std::string line; std::getline(in, line); ++rows) {
    EXPECT_EQ(Split(line).size(), cols.size());
    last = line;
  }
  EXPECT_EQ(rows, 201u);  // 0, 0.01, ..., 2.0
  EXPECT_DOUBLE_EQ(std::stod(Split(last)[0]), 2.0);
}

// Counts statuses and checks that every held command equals the one before.
class HoldChecker final : public TickObserver {
 public:
  void Observe(const Simulation& sim) override {
    const LinkRuntime& t = sim.links()[0];
    ++counts[static_cast<int>(t.status)];
    if (t.status == ControlStatus::kHold || t.status == ControlStatus::kHoldNoSample) {
      if (t.command.a != previous.a || t.command.b != previous.b) ++held_changed;
    }
    previous = t.command;
  }
  long long counts[8] = {};
  long long held_changed = 0;
  Command previous;
};

TEST(Simulation, DropoutsHoldTheLastCommandAndAreLogged) {
  WorldSpec w = DefaultWorld();
  w.duration = 5.0;
  for (RobotSpec& r : w.robots)
    if (r.sensor) {
      r.sensor->dropout_probability = 0.3;
      r.sensor->rate_hz = 0.0;  // a sample every step, delivered at once: every hold is a dropout
      r.sensor->latency = 0.0;
    }
  Simulation sim(w);
  HoldChecker checker;
  CsvLogger logger(sim);
  sim.Run({&checker, &logger});
  const double ticks = 5001.0;
  const double dropped = static_cast<double>(checker.counts[static_cast<int>(ControlStatus::kHoldNoSample)]);
  EXPECT_NEAR(dropped / ticks, 0.3, 0.03);
  EXPECT_EQ(checker.counts[static_cast<int>(ControlStatus::kHold)], 0);
  EXPECT_EQ(checker.held_changed, 0);
  EXPECT_NE(logger.text().find(",hold_no_sample"), std::string::npos);
}

TEST(Simulation, ASlowSensorHoldsBetweenSamples) {
  WorldSpec w = DefaultWorld();
  w.duration = 2.0;
  for (RobotSpec& r : w.robots)
    if (r.sensor) {
      r.sensor->rate_hz = 20.0;
      r.sensor->latency = 0.0;
      r.sensor->dropout_probability = 0.0;
    }
  Simulation sim(w);
  HoldChecker checker;
  sim.Run({&checker});
  // 2 s at 20 Hz: 41 samples; the other ticks hold.
  EXPECT_EQ(checker.counts[static_cast<int>(ControlStatus::kOk)], 41);
  EXPECT_EQ(checker.counts[static_cast<int>(ControlStatus::kHold)], 2001 - 41);
  EXPECT_EQ(checker.held_changed, 0);
}

TEST(Simulation, LatencyDelaysTheFirstCommand) {
  WorldSpec w = DefaultWorld();
  w.duration = 0.2;
  for (RobotSpec& r : w.robots)
    if (r.sensor) {
      *r.sensor = SensorConfig{};
      r.sensor->latency = 0.05;
    }
  Simulation sim(w);
  HoldChecker checker;
  sim.Run({&checker});
  // Nothing is delivered before t = 0.05 s: 50 ticks without any sample,
  // which the status says (hold_no_sample, not hold: there is nothing to hold).
  EXPECT_EQ(checker.counts[static_cast<int>(ControlStatus::kHoldNoSample)], 50);
  EXPECT_EQ(checker.counts[static_cast<int>(ControlStatus::kHold)], 0);
}


// The paper's printed second-order law, 390 units behind a leader at 20
// units/s, desired (400, pi), d = 20, 1 ms step: it diverges.
WorldSpec DivergingWorld() {
  return ParseWorld(R"(engine: kinematic
time_step: 0.001
duration: 60
robots:
  - name: leader
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 20}
  - name: f
    place: {relative_to: leader, l: 390, psi: pi}
    d: 20
    sensor: {}
formation:
  - follower: f
    leader: leader
    desired: {l: 400, psi: pi}
    controller: {type: second_order, variant: published}
)",
                    "diverging.yaml");
}

TEST(Simulation, ANonFiniteCommandStopsTheRunAsDiverged) {
  Simulation sim(DivergingWorld());
  MetricsObserver metrics(sim);
  sim.Run({&metrics});
  const RunOutcome& o = sim.outcome();
  EXPECT_EQ(o.status, RunStatus::kDiverged);
  EXPECT_TRUE(o.stopped());
  EXPECT_LT(o.t, 60.0);
  EXPECT_DOUBLE_EQ(sim.time(), o.t);  // not integrated past the tick that stopped it
  EXPECT_EQ(o.detail, "f: the command is not finite");
  EXPECT_EQ(sim.links()[0].status, ControlStatus::kNonFinite);
  const nlohmann::json summary = metrics.Summary(sim);
  EXPECT_EQ(summary["status"], "diverged");
  EXPECT_DOUBLE_EQ(summary["stopped_at"].get<double>(), o.t);
  EXPECT_TRUE(summary["links"][0]["settling_time"].is_null());
}

TEST(Simulation, AnErrorBeyondItsBoundStopsTheRunEarlier) {
  WorldSpec w = DivergingWorld();
  Simulation free_run(w);
  free_run.Run({});
  w.metrics.max_error["l"] = 100.0;
  Simulation bounded(w);
  bounded.Run({});
  EXPECT_EQ(bounded.outcome().status, RunStatus::kDiverged);
  EXPECT_LT(bounded.outcome().t, free_run.outcome().t);
  EXPECT_EQ(bounded.outcome().detail.rfind("f: |l error| ", 0), 0u) << bounded.outcome().detail;
  EXPECT_NE(bounded.outcome().detail.find(" > max_error 100"), std::string::npos);
  EXPECT_GT(std::abs(bounded.links()[0].primary.error_true(0)), 100.0);
}

// A body whose ground truth stops being finite (an engine that blew up):
// the run stops, and the links that see it say so in their status.
class PoisonedEngine final : public Engine {
 public:
  PoisonedEngine(double dt, std::vector<BodySpec> bodies, double at) : inner_(dt, bodies), at_(at) {}
  int num_bodies() const override { return inner_.num_bodies(); }
  double time() const override { return inner_.time(); }
  double time_step() const override { return inner_.time_step(); }
  void ApplyCommand(int body, const Command& c) override { inner_.ApplyCommand(body, c); }
  void Step() override { inner_.Step(); }
  BodyState State(int body) const override {
    BodyState s = inner_.State(body);
    if (body == 0 && time() >= at_ - 1e-12) s.pose.x = std::numeric_limits<double>::quiet_NaN();
    return s;
  }
  Odometry ReadOdometry(int body) const override { return inner_.ReadOdometry(body); }
  bool Saturated(int body) const override { return inner_.Saturated(body); }

 private:
  KinematicEngine inner_;
  double at_;
};

TEST(Simulation, ANonFiniteStateStopsTheRunAndTheLinksSaySo) {
  WorldSpec w = DefaultWorld();
  w.duration = 2.0;
  std::vector<BodySpec> bodies;
  for (const RobotSpec& r : w.robots) bodies.push_back(r.body);
  Simulation sim(w, std::make_unique<PoisonedEngine>(w.time_step, bodies, 0.5));
  CsvLogger logger(sim);
  sim.Run({&logger});
  EXPECT_EQ(sim.outcome().status, RunStatus::kDiverged);
  EXPECT_NEAR(sim.outcome().t, 0.5, 1e-9);
  EXPECT_EQ(sim.outcome().detail, "r1: the state is not finite");
  for (const LinkRuntime& link : sim.links()) EXPECT_EQ(link.status, ControlStatus::kNonFinite);  // both see r1
  // The log's last row: the stopping tick, with its NaN and the status beside it.
  const std::string& log = logger.text();
  const std::string last = log.substr(log.rfind('\n', log.size() - 2) + 1);
  EXPECT_NEAR(std::stod(last), 0.5, 1e-9);
  EXPECT_EQ(Split(last)[1], "nan") << last;
  EXPECT_NE(last.find(",non_finite"), std::string::npos) << last;
}

TEST(Simulation, ALatencyLongerThanTheRunNeverDeliversAndSaysSo) {
  WorldSpec w = DefaultWorld();
  w.duration = 1.0;
  for (RobotSpec& r : w.robots)
    if (r.sensor) r.sensor->latency = 2.0;
  EXPECT_EQ(WorldWarnings(w).size(), 2u);  // r2 and r3
  Simulation sim(w);
  HoldChecker checker;
  MetricsObserver metrics(sim);
  sim.Run({&checker, &metrics});
  EXPECT_EQ(checker.counts[static_cast<int>(ControlStatus::kHoldNoSample)], 1001);
  EXPECT_EQ(sim.outcome().status, RunStatus::kCompleted);
  const nlohmann::json summary = metrics.Summary(sim);
  EXPECT_EQ(summary["status"], "never_sensed");
  EXPECT_EQ(summary["detail"], "no usable sample of the leaders ever reached the law of r2, r3");
  for (const LinkRuntime& link : sim.links()) EXPECT_FALSE(link.primary.measured);
}

// A graph formation: four robots keep their six distances by the gradient
// law alone (worlds/formations/distance_square4.yaml) and settle into the square.
TEST(Simulation, GraphFormationConvergesToItsDistances) {
  const WorldSpec w = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/formations/distance_square4.yaml");
  Simulation sim(w);
  CsvLogger logger(sim);
  double initial = 0.0, late = 0.0;
  struct Watch final : TickObserver {
    double* initial;
    double* late;
    double after;
    void Observe(const Simulation& s) override {
      for (const LinkRuntime& link : s.links()) {
        const double e = link.primary.error_true.cwiseAbs().maxCoeff();
        if (s.tick_index() == 0) *initial = std::max(*initial, e);
        if (s.time() >= after) *late = std::max(*late, e);
      }
    }
  } watch;
  watch.initial = &initial;
  watch.late = &late;
  watch.after = w.duration - 5.0;
  sim.Run({&logger, &watch});
  EXPECT_GT(initial, 0.15);  // it starts well off the square
  EXPECT_LT(late, 0.01);     // and holds every distance within 1 cm over the last 5 s
  ASSERT_EQ(sim.links().size(), 4u);
  EXPECT_EQ(sim.links()[0].primary.q_names, (std::vector<std::string>{"l_b", "l_c", "l_d"}));
  const std::string header = logger.text().substr(0, logger.text().find('\n'));
  EXPECT_NE(header.find(",a.l_c,a.l_d,a.l_b_err,"), std::string::npos) << header;
  // The same world and seed, the same bytes.
  Simulation again(w);
  CsvLogger logger2(again);
  again.Run({&logger2});
  EXPECT_TRUE(logger.text() == logger2.text());
}

// An engine of one's own registers by name and world files use it: here the
// kinematic engine again, counting its steps, registered by this test alone.
TEST(Simulation, ARegisteredEngineIsNamedByWorldFilesAndRuns) {
  static int steps = 0;
  class CountingEngine final : public Engine {
   public:
    explicit CountingEngine(std::unique_ptr<Engine> inner) : inner_(std::move(inner)) {}
    int num_bodies() const override { return inner_->num_bodies(); }
    double time() const override { return inner_->time(); }
    double time_step() const override { return inner_->time_step(); }
    void ApplyCommand(int body, const Command& c) override { inner_->ApplyCommand(body, c); }
    void Step() override {
      ++steps;
      inner_->Step();
    }
    BodyState State(int body) const override { return inner_->State(body); }
    Odometry ReadOdometry(int body) const override { return inner_->ReadOdometry(body); }
    bool Saturated(int body) const override { return inner_->Saturated(body); }

   private:
    std::unique_ptr<Engine> inner_;
  };
  RegisterEngine("counting", [](const WorldSpec& w) -> std::unique_ptr<Engine> {
    WorldSpec plain = w;
    plain.engine = "kinematic";
    return std::make_unique<CountingEngine>(MakeEngine(plain));
  });
  std::string text = "engine: counting\nduration: 0.5\nrobots:\n  - {name: a, pose: [0, 0, 0], trajectory: {type: constant, v: 0.1}}\n";
  const WorldSpec w = ParseWorld(text, "engine.yaml");
  Simulation sim(w);
  sim.Run({});
  EXPECT_EQ(steps, 500);
  EXPECT_NEAR(sim.engine().State(0).pose.x, 0.05, 1e-12);
  try {
    ParseWorld("engine: countng\nduration: 1\nrobots: [{name: a, pose: [0, 0, 0]}]\n", "engine.yaml");
    ADD_FAILURE() << "accepted an unknown engine";
  } catch (const WorldError& e) {
    EXPECT_NE(std::string(e.what()).find("engine.yaml:1: engine: unknown engine 'countng' (known: bullet, counting, kinematic)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace formation
