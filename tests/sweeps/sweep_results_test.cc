// Results from run records: the CSV and the summary tables, and merging the
// shards of a sweep into what one unsharded run gives.
#include "formation/sweeps/sweep_results.h"

#include <gtest/gtest.h>

#include "formation/sweeps/sweep_runner.h"
#include "formation/worlds/world_file.h"
#include "sweep_test_util.h"

namespace formation {
namespace {

using testing::RunFiles;
using testing::Slurp;
using Json = nlohmann::ordered_json;

class SweepResults : public testing::TempDirTest {
 protected:
  void Run(const SweepSpec& s, const std::string& out, int shard = 0, int shards = 1) {
    SweepRunOptions o;
    o.out_dir = (dir_ / out).string();
    o.shard = shard;
    o.shards = shards;
    o.progress = false;
    RunSweep(s, o);
  }
};

TEST_F(SweepResults, MergedShardsEqualTheUnshardedSweep) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_, 3));
  Run(s, "whole");
  for (int i = 0; i < 3; ++i) Run(s, "shard" + std::to_string(i), i, 3);
  EXPECT_EQ(RunFiles(dir_ / "shard1").size(), 4u);  // ids 1, 4, 7, 10 of 12
  EXPECT_NE(Slurp(dir_ / "shard1" / "summary.md").find("4 of 12 runs"), std::string::npos);
  const SweepResultsReport r = MergeSweepResults(
      {(dir_ / "shard0").string(), (dir_ / "shard1").string(), (dir_ / "shard2").string()}, (dir_ / "merged").string());
  EXPECT_EQ(r.present, 12u);
  EXPECT_TRUE(r.missing.empty());
  EXPECT_EQ(Slurp(dir_ / "merged" / "results.csv"), Slurp(dir_ / "whole" / "results.csv"));
  EXPECT_EQ(Slurp(dir_ / "merged" / "summary.md"), Slurp(dir_ / "whole" / "summary.md"));
  EXPECT_EQ(RunFiles(dir_ / "merged").size(), 12u);
  // Merging again, or a shard twice, changes nothing.
  MergeSweepResults({(dir_ / "shard0").string(), (dir_ / "shard0").string()}, (dir_ / "merged").string());
  EXPECT_EQ(Slurp(dir_ / "merged" / "results.csv"), Slurp(dir_ / "whole" / "results.csv"));
}

TEST_F(SweepResults, MergeReportsMissingRunsAndRefusesOtherSweeps) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_, 2));
  Run(s, "shard0", 0, 2);
  const SweepResultsReport r = MergeSweepResults({(dir_ / "shard0").string()}, (dir_ / "merged").string());
  EXPECT_EQ(r.present, 4u);
  EXPECT_EQ(r.missing, (std::vector<std::size_t>{1, 3, 5, 7}));
  EXPECT_NE(Slurp(dir_ / "merged" / "summary.md").find("**Incomplete:** 4 runs missing (ids 1, 3, 5, 7)"),
            std::string::npos);
  const SweepSpec other = LoadSweepFile(testing::WriteSmallSweep(dir_, 3));
  Run(other, "other", 0, 2);
  EXPECT_THROW(MergeSweepResults({(dir_ / "shard0").string(), (dir_ / "other").string()}, (dir_ / "m2").string()),
               WorldError);
  EXPECT_THROW(MergeSweepResults({(dir_ / "nothing").string()}, (dir_ / "m3").string()), WorldError);
}

TEST_F(SweepResults, TablesGroupByAxisValueAndByLaw) {
  Json meta = {{"name", "t"}, {"runs", 4}, {"points", 2}, {"repetitions", 2}, {"seed", 1}, {"sampling", "grid"},
               {"base", "/x/default.yaml"},
               {"axes", Json::array({{{"name", "gain"}, {"paths", {"a"}}, {"labels", {"low", "high"}}}})},
               {"criteria", {{"after", 1.0}, {"band", {{"l", 0.1}}}, {"max_error", nullptr}, {"min_separation", 0.0}}}};
  auto run = [](int id, const char* gain, bool pass, const char* failure, Json settling, double distance) {
    return Json{{"id", id}, {"point", id / 2}, {"repetition", id % 2}, {"seed", 7}, {"values", {{"gain", gain}}},
                {"controllers", "desai/oracle"}, {"pass", pass}, {"failure", failure}, {"detail", "a, \"quoted\""},
                {"failure_time", nullptr}, {"band_settling_time", settling}, {"final_distance_error", distance},
                {"final_bearing_error", nullptr}, {"min_separation", 0.5}, {"max_error_after", {{"b.l", 0.01}}},
                {"links", Json::array()}};
  };
  const std::vector<Json> runs = {run(0, "low", true, "", 1.0, 0.01), run(1, "low", true, "", 3.0, 0.03),
                                  run(2, "high", false, "band", nullptr, 0.2), run(3, "high", true, "", 2.0, 0.02)};
  const std::string md = SummaryMarkdown(meta, runs);
  EXPECT_NE(md.find("| low | 2 | 2 | 100 % | – | 2 | 0.02 | – |"), std::string::npos) << md;
  // A run that never settled counts as later than any: "not settled" is the median here.
  EXPECT_NE(md.find("| high | 2 | 1 | 50 % | band 1 | not settled | 0.11 | – |"), std::string::npos) << md;
  EXPECT_NE(md.find("| desai/oracle | 4 | 3 | 75 % | band 1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("Passed: 3 of 4 (75 %)"), std::string::npos) << md;
  const std::string csv = ResultsCsv(meta, runs);
  // Never settled: an empty cell (no value), as in every table the testbed writes.
  EXPECT_NE(csv.find("\n2,1,0,7,high,desai/oracle,,false,band,,,,0.2,,0.5,0.01,\"a, \"\"quoted\"\"\"\n"),
            std::string::npos)
      << csv;
  // The schema comes from the same columns as the header.
  const nlohmann::json schema = nlohmann::json::parse(ResultsSchema(meta, runs));
  const std::string header = csv.substr(0, csv.find('\n'));
  std::string names;
  for (const auto& f : schema["fields"]) names += (names.empty() ? "" : ",") + f["name"].get<std::string>();
  EXPECT_EQ(names, header);
  EXPECT_EQ(schema["missingValues"], nlohmann::json::array({""}));
  for (const auto& f : schema["fields"]) {
    if (f["name"] == "band_settling_time") {
      EXPECT_EQ(f["unit"], "s");
    }
    if (f["name"] == "final_bearing_error") {
      EXPECT_EQ(f["unit"], "rad");
    }
    if (f["name"] == "id") {
      EXPECT_EQ(f["type"], "integer");
    }
    if (f["name"] == "pass") {
      EXPECT_EQ(f["type"], "boolean");
    }
  }
}

// A physics engine's channels (wheel slip, ...) become two columns each; a
// run without them (another engine, an older record) leaves them empty.
TEST_F(SweepResults, EngineChannelsBecomeColumns) {
  Json meta = {{"name", "t"}, {"runs", 2}, {"points", 2}, {"repetitions", 1}, {"seed", 1}, {"sampling", "grid"},
               {"base", "/x/b.yaml"}, {"axes", Json::array({{{"name", "mu"}, {"paths", {"a"}}, {"labels", {"1", "0.1"}}}})},
               {"criteria", {{"after", 0.0}, {"band", Json::object()}, {"max_error", nullptr}, {"min_separation", 0.0}}}};
  auto run = [](int id, const char* mu) {
    return Json{{"id", id}, {"point", id}, {"repetition", 0}, {"seed", 7}, {"values", {{"mu", mu}}},
                {"controllers", "desai/oracle"}, {"pass", true}, {"failure", ""}, {"detail", ""},
                {"failure_time", nullptr}, {"band_settling_time", 0.0}, {"final_distance_error", 0.0},
                {"final_bearing_error", 0.0}, {"min_separation", 0.5}, {"max_error_after", Json::object()},
                {"links", Json::array()}};
  };
  Json slipping = run(1, "0.1");
  slipping["engine_channels"] = {{"r2.wheel0.slip_ratio", {{"mean_abs", 0.25}, {"max_abs", 1.0}}},
                                 {"r2.wheel0.lateral_slip", {{"mean_abs", 0.001}, {"max_abs", 0.02}}}};
  const std::string csv = ResultsCsv(meta, {run(0, "1"), slipping});
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_NE(header.find(",r2.wheel0.slip_ratio.mean_abs,r2.wheel0.slip_ratio.max_abs,"
                        "r2.wheel0.lateral_slip.mean_abs,r2.wheel0.lateral_slip.max_abs,detail"),
            std::string::npos)
      << header;
  EXPECT_NE(csv.find("\n0,0,0,7,1,desai/oracle,,true,,,,0,0,0,0.5,,,,,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n1,1,0,7,0.1,desai/oracle,,true,,,,0,0,0,0.5,0.25,1,0.001,0.02,\n"), std::string::npos) << csv;
  // The channels' units come with the records (summary.json's engine_channels).
  slipping["engine_channels"]["r2.wheel0.lateral_slip"]["unit"] = "m/s";
  const nlohmann::json schema = nlohmann::json::parse(ResultsSchema(meta, {run(0, "1"), slipping}));
  bool found = false;
  for (const auto& f : schema["fields"])
    if (f["name"] == "r2.wheel0.lateral_slip.max_abs") {
      EXPECT_EQ(f["unit"], "m/s");
      found = true;
    }
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace formation
