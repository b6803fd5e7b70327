#include "formation/worlds/simulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "formation/worlds/run_outputs.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

WorldSpec DefaultWorld() { return LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/default.yaml"); }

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
  std::vector<std::string> AdaptiveNames() const override { return {"stops"}; }
  ControlOutput Update(const ControlInput&, ControllerState& state) const override {
    state.adaptive(0) += 1.0;
    return {};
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
  // Nothing is delivered before t = 0.05 s: 50 ticks without a sample.
  EXPECT_EQ(checker.counts[static_cast<int>(ControlStatus::kHold)], 50);
}

}  // namespace
}  // namespace formation
