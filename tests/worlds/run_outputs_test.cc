// The log and the summary: the schema is the header's own table; measured
// columns stay empty until there is a measurement; the logged rate
// estimates are finite differences of the logged measurements; the
// settling band is the larger of a fraction of the initial error and a
// tolerance.
#include "formation/worlds/run_outputs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "formation/core/geometry.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

WorldSpec DefaultWorld() {
  return LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/default_kinematic.yaml");
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t Column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Table Parse(const std::string& csv) {
  Table t;
  std::stringstream lines(csv);
  bool first = true;
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    for (std::size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1)
      cells.push_back(line.substr(start, comma - start));
    cells.push_back(line.substr(start));
    if (first) t.header = cells;
    else t.rows.push_back(cells);
    first = false;
  }
  return t;
}

std::string LogOf(const WorldSpec& w) {
  Simulation sim(w);
  CsvLogger logger(sim);
  sim.Run({&logger});
  return logger.text();
}

TEST(RunOutputs, TheSchemaIsTheHeadersOwnTable) {
  Simulation sim(DefaultWorld());
  const std::vector<TableColumn> columns = LogColumns(sim);
  const nlohmann::json schema = nlohmann::json::parse(TableSchemaJson(columns));
  ASSERT_EQ(schema["fields"].size(), CsvLogger::Header(sim).size());
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const auto& f = schema["fields"][i];
    EXPECT_EQ(f["name"], CsvLogger::Header(sim)[i]);
    EXPECT_FALSE(f["description"].get<std::string>().empty()) << f["name"];
    EXPECT_TRUE(f["type"] == "number" || f["type"] == "string") << f["name"];
  }
  EXPECT_EQ(schema["missingValues"], nlohmann::json::array({""}));
  std::map<std::string, std::string> unit;
  for (const auto& f : schema["fields"]) unit[f["name"]] = f["unit"];
  EXPECT_EQ(unit["t"], "s");
  EXPECT_EQ(unit["r1.x"], "m");
  EXPECT_EQ(unit["r1.theta"], "rad");
  EXPECT_EQ(unit["r2.v"], "m/s");
  EXPECT_EQ(unit["r2.w"], "rad/s");
  EXPECT_EQ(unit["r2.psi_err_true"], "rad");
  EXPECT_EQ(unit["r2.psi_rate"], "rad/s");
  EXPECT_EQ(unit["r3.l23_rate"], "m/s");
  EXPECT_EQ(unit["r2.gamma_bar0"], "m/s");
  EXPECT_EQ(unit["r2.u1"], "rad/s");
  EXPECT_EQ(unit["r2.status"], "");
  // The header the logger writes is the table's names.
  const std::string text = CsvLogger(sim).text();
  EXPECT_EQ(text, CsvHeader(columns));
}

TEST(RunOutputs, MeasuredColumnsAreEmptyUntilTheFirstSample) {
  WorldSpec w = DefaultWorld();
  w.duration = 0.2;
  w.log_rate = 1000.0;
  for (RobotSpec& r : w.robots)
    if (r.sensor) {
      *r.sensor = SensorConfig{};
      r.sensor->latency = 0.05;  // a sample every step, delivered 50 ms later
    }
  const Table t = Parse(LogOf(w));
  for (const std::string f : {"r2.l", "r2.psi", "r2.l_err", "r2.psi_err", "r3.l13", "r3.l23_err"}) {
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      const double time = std::stod(t.rows[i][0]);
      EXPECT_EQ(t.rows[i][t.Column(f)].empty(), time < 0.05 - 1e-9) << f << " at " << time;
    }
  }
  // Rates need two samples: one step later.
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const double time = std::stod(t.rows[i][0]);
    EXPECT_EQ(t.rows[i][t.Column("r2.l_rate")].empty(), time < 0.051 - 1e-9) << time;
    EXPECT_NE(t.rows[i][t.Column("r2.l_err_true")], "");  // ground truth is always there
  }
}

// The audit of q': at each new sample that follows the previous one by one
// sample period, the logged rate is the difference of the logged
// measurements over that period (the sensor's own differences, with no
// filter), for l, psi (wrapped) and l13, l23. (Across a dropout of one of
// an l-l link's two leaders the law holds while the sensor's track of the
// other goes on, so there the rate spans the sensor's last sample, which
// the log does not show.)
TEST(RunOutputs, LoggedRatesAreFiniteDifferencesOfTheLoggedMeasurements) {
  WorldSpec w = DefaultWorld();
  w.duration = 6.0;
  w.log_rate = 1000.0;  // every step
  for (RobotSpec& r : w.robots)
    if (r.sensor) {
      r.sensor->rate_hz = 50.0;
      r.sensor->latency = 0.02;
      r.sensor->rate_filter_tau = 0.0;
    }
  const Table t = Parse(LogOf(w));
  int audited = 0;
  for (const std::string& q : {std::string("r2.l"), std::string("r2.psi"), std::string("r3.l13"), std::string("r3.l23")}) {
    const std::size_t value = t.Column(q), rate = t.Column(q + "_rate");
    double last_value = NAN, last_time = NAN;
    for (const auto& row : t.rows) {
      if (row[value].empty()) continue;
      const double v = std::stod(row[value]), time = std::stod(row[0]);
      if (std::isnan(last_value)) {
        last_value = v;
        last_time = time;
        continue;
      }
      if (v == last_value) continue;  // between samples (or a dropout): held
      double dv = v - last_value;
      if (q == "r2.psi") dv = WrapAngle(dv);
      const double dt = time - last_time;
      last_value = v;
      last_time = time;
      ASSERT_FALSE(row[rate].empty()) << q << " at " << time;
      if (std::abs(dt - 0.02) > 1e-9) continue;  // a dropout in between
      EXPECT_NEAR(std::stod(row[rate]), dv / dt, 1e-6 * std::max(1.0, std::abs(dv / dt))) << q << " at " << time;
      ++audited;
    }
  }
  EXPECT_GT(audited, 4 * 250);  // 300 samples a quantity in 6 s at 50 Hz, 2 % dropped
}

TEST(RunOutputs, TheSettlingBandIsTheLargerOfAFractionOfTheInitialErrorAndATolerance) {
  WorldSpec w = DefaultWorld();
  w.duration = 5.0;
  w.metrics.settling_fraction = 0.1;
  w.metrics.settling_tolerance["l"] = 0.05;
  Simulation sim(w);
  MetricsObserver metrics(sim);
  sim.Run({&metrics});
  const nlohmann::json summary = metrics.Summary(sim);
  const auto& r2 = summary["links"][0]["errors"];
  EXPECT_DOUBLE_EQ(r2["l"]["tolerance"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(r2["l"]["band"].get<double>(), std::max(0.05, 0.1 * std::abs(r2["l"]["initial"].get<double>())));
  // psi from the sensor's noise: 3 sigma of bearing and heading together.
  const double psi_tolerance = 3.0 * std::hypot(0.005, 0.01);
  EXPECT_NEAR(r2["psi"]["tolerance"].get<double>(), psi_tolerance, 1e-15);
  EXPECT_DOUBLE_EQ(r2["psi"]["band"].get<double>(),
                   std::max(psi_tolerance, 0.1 * std::abs(r2["psi"]["initial"].get<double>())));
  // l13, l23: 3 sigma of the range noise (5 mm).
  EXPECT_NEAR(summary["links"][1]["errors"]["l23"]["tolerance"].get<double>(), 0.015, 1e-15);
  EXPECT_EQ(summary["metrics"]["settling_fraction"], 0.1);
  EXPECT_EQ(summary["metrics"]["settling_tolerance"]["l"], 0.05);
}

// An ideal sensor: the floor, 0.1 % of the desired distance and 1 mrad.
TEST(RunOutputs, AnIdealSensorsToleranceIsTheFloor) {
  WorldSpec w = DefaultWorld();
  w.duration = 0.1;
  for (RobotSpec& r : w.robots)
    if (r.sensor) *r.sensor = SensorConfig{};
  Simulation sim(w);
  MetricsObserver metrics(sim);
  sim.Run({&metrics});
  const nlohmann::json e = metrics.Summary(sim)["links"][0]["errors"];
  EXPECT_DOUBLE_EQ(e["l"]["tolerance"].get<double>(), 0.5e-3);
  EXPECT_DOUBLE_EQ(e["psi"]["tolerance"].get<double>(), 1e-3);
}

// A link that avoids obstacles: after F.mode, the cause of the latest switch
// and the two margins, which with an ideal sensor are the ground truth's;
// the summary's switches carry their cause and the margins' minimum. The
// paper's simulation 3, up to just after its release at 37.18 s.
TEST(RunOutputs, SwitchingColumnsCarryTheReasonAndTheMargins) {
  WorldSpec w = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/paper/sim3_leader_obstacle.yaml");
  w.duration = 37.5;
  Simulation sim(w);
  const std::vector<TableColumn> columns = LogColumns(sim);
  std::vector<std::string> names;
  for (const TableColumn& c : columns) names.push_back(c.name);
  const auto mode = std::find(names.begin(), names.end(), "follower.mode");
  ASSERT_NE(mode, names.end());
  ASSERT_LT(mode + 4, names.end());
  EXPECT_EQ(*(mode + 1), "follower.mode_reason");
  EXPECT_EQ(*(mode + 2), "follower.avoid.feasibility_margin");
  EXPECT_EQ(*(mode + 3), "follower.avoid.singularity_margin");
  EXPECT_EQ(*(mode + 4), "follower.avoid.l13");
  const std::size_t at = static_cast<std::size_t>(mode - names.begin());
  EXPECT_EQ(columns[at + 1].type, "string");
  EXPECT_EQ(columns[at + 2].unit, "m");
  EXPECT_EQ(columns[at + 3].unit, "1");
  for (std::size_t k = at + 1; k <= at + 3; ++k) EXPECT_FALSE(columns[k].description.empty()) << names[k];

  CsvLogger logger(sim);
  MetricsObserver metrics(sim);
  sim.Run({&logger, &metrics});
  const Table t = Parse(logger.text());
  const std::size_t c_mode = t.Column("follower.mode"), c_reason = t.Column("follower.mode_reason"),
                    c_feasible = t.Column("follower.avoid.feasibility_margin"),
                    c_singular = t.Column("follower.avoid.singularity_margin");
  std::size_t audited = 0;
  std::set<std::string> reasons;
  for (const std::vector<std::string>& row : t.rows) {
    const double time = std::stod(row[0]);
    reasons.insert(row[c_reason]);
    if (time < 4.33) {
      EXPECT_EQ(row[c_reason], "") << time;
    }
    if (row[c_mode] != "leader_obstacle") {
      EXPECT_EQ(row[c_singular], "") << time;
      continue;
    }
    EXPECT_EQ(row[c_reason], "trigger_range") << time;
    // Ground truth: l13 + l23 - |leader - obstacle|, and |sin| of the angle at C between them.
    const auto cell = [&](const std::string& name) { return std::stod(row[t.Column(name)]); };
    const Pose2 leader{cell("leader.x"), cell("leader.y"), cell("leader.theta")};
    const Pose2 obstacle{cell("obstacle.x"), cell("obstacle.y"), cell("obstacle.theta")};
    const Pose2 follower{cell("follower.x"), cell("follower.y"), cell("follower.theta")};
    const double distance = std::hypot(leader.x - obstacle.x, leader.y - obstacle.y);
    EXPECT_NEAR(std::stod(row[c_feasible]), std::min(distance, 800.0 - distance), 1e-6) << time;
    const LLGeometry g = LLFromPoses(leader, obstacle, follower, 20.0);
    EXPECT_NEAR(std::stod(row[c_singular]), std::abs(std::sin(g.gamma2 - g.gamma1)), 1e-9) << time;
    ++audited;
  }
  EXPECT_GT(audited, 3280u);  // 4.33 to 37.18 s at 100 Hz
  EXPECT_EQ(reasons, (std::set<std::string>{"", "trigger_range", "infeasible_target"}));

  const nlohmann::json link = metrics.Summary(sim)["links"][0];
  ASSERT_EQ(link["switches"].size(), 2u);
  EXPECT_EQ(link["switches"][0]["cause"], "trigger_range");
  EXPECT_EQ(link["switches"][1]["cause"], "infeasible_target");
  EXPECT_EQ(link["switches"][1]["reason"].get<std::string>().rfind("infeasible_target: ", 0), 0u);
  EXPECT_EQ(link["refusal_count"], 0);
  EXPECT_TRUE(link["refusals"].empty());
  const nlohmann::json& avoid = link["avoid"];
  EXPECT_EQ(avoid["feasibility_margin"], 0.8);
  // Down to (nearly) -0.8 just before the release; |sin| at its smallest then too.
  EXPECT_GT(avoid["min_feasibility_margin"].get<double>(), -0.8);
  EXPECT_LT(avoid["min_feasibility_margin"].get<double>(), -0.79);
  EXPECT_NEAR(avoid["min_feasibility_margin_at"].get<double>(), link["switches"][1]["t"].get<double>(), 1e-3);
  EXPECT_GT(avoid["min_singularity_margin"].get<double>(), 0.04);
  EXPECT_LT(avoid["min_singularity_margin"].get<double>(), 0.05);
  // The same world twice: the same log, byte for byte.
  WorldSpec again = w;
  EXPECT_EQ(LogOf(again), logger.text());
}

TEST(RunOutputs, SettlingTextSaysSettledOrWhatIsLeft) {
  nlohmann::json link = {{"settled", true}, {"settling_time", 12.3456}};
  EXPECT_EQ(SettlingText(link), "settled at 12.346 s");
  link = {{"settled", false},
          {"settling_time", nullptr},
          {"errors",
           {{"l13", {{"settling_time", 1.0}, {"final", 0.001}, {"band", 0.015}}},
            {"l23", {{"settling_time", nullptr}, {"final", -0.0234}, {"band", 0.015}}}}}};
  EXPECT_EQ(SettlingText(link), "not settled (error 0.0234 at the end, outside the l23 band of 0.015)");
}

}  // namespace
}  // namespace formation
