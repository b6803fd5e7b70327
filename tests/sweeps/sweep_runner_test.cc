// The runner: serial and parallel runs give the same bytes, finished runs are
// kept and skipped, a stop abandons runs in flight, a folder of another sweep
// is refused, and a run's kept world file repeats the run.
#include "formation/sweeps/sweep_runner.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "formation/worlds/build_info.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"
#include "sweep_test_util.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using testing::RunFiles;
using testing::Slurp;

class SweepRunner : public testing::TempDirTest {
 protected:
  SweepRunReport Run(const SweepSpec& s, const std::string& out, int jobs, int shard = 0, int shards = 1) {
    SweepRunOptions o;
    o.out_dir = (dir_ / out).string();
    o.jobs = jobs;
    o.shard = shard;
    o.shards = shards;
    o.progress = false;
    return RunSweep(s, o);
  }
  // Run records without their wall times.
  std::map<std::string, nlohmann::json> Records(const std::string& out) {
    std::map<std::string, nlohmann::json> records;
    for (const auto& [name, text] : RunFiles(dir_ / out)) {
      nlohmann::json j = nlohmann::json::parse(text);
      j.erase("wall_seconds");
      records[name] = j;
    }
    return records;
  }
};

TEST_F(SweepRunner, SerialAndParallelGiveTheSameResults) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  const SweepRunReport serial = Run(s, "serial", 1);
  const SweepRunReport parallel = Run(s, "parallel", 2);
  EXPECT_EQ(serial.ran, 8u);
  EXPECT_EQ(parallel.ran, 8u);
  EXPECT_FALSE(parallel.interrupted);
  EXPECT_EQ(serial.failed, parallel.failed);
  EXPECT_EQ(Records("serial"), Records("parallel"));
  EXPECT_EQ(Records("serial").size(), 8u);
  EXPECT_EQ(Slurp(dir_ / "serial" / "results.csv"), Slurp(dir_ / "parallel" / "results.csv"));
  EXPECT_EQ(Slurp(dir_ / "serial" / "summary.md"), Slurp(dir_ / "parallel" / "summary.md"));
  EXPECT_EQ(Slurp(dir_ / "serial" / "sweep.json"), Slurp(dir_ / "parallel" / "sweep.json"));
  // One CSV row per run, after the header.
  const std::string csv = Slurp(dir_ / "serial" / "results.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);
  EXPECT_EQ(csv.rfind("id,point,repetition,seed,latency,law,controllers,status,pass,failure,", 0), 0u)
      << csv.substr(0, 200);
}

TEST_F(SweepRunner, RecordsCarryTheVerdictAndTheMetrics) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  const nlohmann::ordered_json r = RunOne(s, 5);
  EXPECT_EQ(r["id"], 5);
  EXPECT_EQ(r["point"], 2);
  EXPECT_EQ(r["repetition"], 1);
  EXPECT_EQ(r["seed"], std::to_string(RunSeed(11, 2, 1)));  // a string: no JSON reader loses bits
  EXPECT_EQ(r["status"], "ok");
  EXPECT_EQ(r["values"]["latency"], "0.05");
  EXPECT_EQ(r["values"]["law"], "{type: first_order, variant: published}");
  EXPECT_EQ(r["controllers"], "first_order/published");
  EXPECT_TRUE(r["pass"].is_boolean());
  EXPECT_DOUBLE_EQ(r["simulated"].get<double>(), 3.0);
  ASSERT_EQ(r["links"].size(), 2u);
  EXPECT_TRUE(r["links"][0]["errors"].contains("psi"));
  EXPECT_TRUE(r["max_error_after"].contains("r3.l23"));
  nlohmann::ordered_json again = RunOne(s, 5);
  again.erase("wall_seconds");
  nlohmann::ordered_json first = r;
  first.erase("wall_seconds");
  EXPECT_EQ(first, again);
}

TEST_F(SweepRunner, FinishedRunsAreKeptAndSkipped) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  Run(s, "reference", 2);
  const SweepRunReport half = Run(s, "resumed", 2, /*shard=*/1, /*shards=*/2);
  EXPECT_EQ(half.selected, 4u);
  EXPECT_EQ(half.ran, 4u);
  EXPECT_EQ(RunFiles(dir_ / "resumed").size(), 4u);
  // A temporary file a killed writer left behind is cleaned up.
  testing::WriteText(dir_ / "resumed" / "runs" / "2.json.tmp.999.0", "{\"partial");
  const SweepRunReport rest = Run(s, "resumed", 2);
  EXPECT_EQ(rest.already_done, 4u);
  EXPECT_EQ(rest.ran, 4u);
  EXPECT_EQ(Records("resumed"), Records("reference"));
  EXPECT_EQ(Slurp(dir_ / "resumed" / "results.csv"), Slurp(dir_ / "reference" / "results.csv"));
  const SweepRunReport nothing = Run(s, "resumed", 2);
  EXPECT_EQ(nothing.ran, 0u);
  EXPECT_EQ(nothing.already_done, 8u);
}

TEST_F(SweepRunner, AStopWritesNothingMoreAndTheSweepResumes) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  std::atomic<bool> stop{true};
  SweepRunOptions o;
  o.out_dir = (dir_ / "stopped").string();
  o.progress = false;
  o.stop = &stop;
  const SweepRunReport r = RunSweep(s, o);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.ran, 0u);
  EXPECT_TRUE(RunFiles(dir_ / "stopped").empty());
  EXPECT_FALSE(fs::exists(dir_ / "stopped" / "results.csv"));
  EXPECT_TRUE(RunOne(s, 0, {.logs_dir = "", .stop = &stop}).is_null());
  stop = false;
  EXPECT_EQ(RunSweep(s, o).ran, 8u);
}

TEST_F(SweepRunner, AFolderOfAnotherSweepIsRefused) {
  const SweepSpec a = LoadSweepFile(testing::WriteSmallSweep(dir_, 2));
  Run(a, "out", 2);
  const SweepSpec b = LoadSweepFile(testing::WriteSmallSweep(dir_, 3));
  try {
    Run(b, "out", 2);
    FAIL();
  } catch (const WorldError& e) {
    EXPECT_NE(std::string(e.what()).find("holds the results of another sweep"), std::string::npos) << e.what();
  }
}

TEST_F(SweepRunner, KeptLogsHoldAWorldFileThatRepeatsTheRun) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_, 1, 2.0));
  SweepRunOptions o;
  o.out_dir = (dir_ / "logs").string();
  o.progress = false;
  o.keep_logs = true;
  o.jobs = 2;
  RunSweep(s, o);
  const fs::path run = dir_ / "logs" / "logs" / "3";
  ASSERT_TRUE(fs::exists(run / "log.csv"));
  ASSERT_TRUE(fs::exists(run / "summary.json"));
  const WorldSpec world = LoadWorldFile((run / "world.yaml").string());
  EXPECT_EQ(world.seed, RunSeed(11, 3, 0));
  Simulation sim(world);
  CsvLogger logger(sim);
  sim.Run({&logger});
  EXPECT_EQ(logger.text(), Slurp(run / "log.csv"));
}


// A sweep folder records the build that started it; a resume by another
// build is said, and recorded beside it.
TEST_F(SweepRunner, AResumeByAnotherBuildIsSaidAndRecorded) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  EXPECT_TRUE(Run(s, "out", 2, 0, 2).warnings.empty());
  const fs::path meta_path = dir_ / "out" / "sweep.json";
  nlohmann::json meta = nlohmann::json::parse(Slurp(meta_path));
  EXPECT_TRUE(SameBuild(meta["build"]));
  EXPECT_TRUE(meta["seed"].is_string());
  meta["build"]["commit"] = "0123456789abcdef0123456789abcdef01234567";
  testing::WriteText(meta_path, meta.dump(2));
  const SweepRunReport resumed = Run(s, "out", 2);
  ASSERT_EQ(resumed.warnings.size(), 1u);
  EXPECT_NE(resumed.warnings[0].find("was started by formation " + ThisBuild().version +
                                     " (commit 0123456789abcdef0123456789abcdef01234567"),
            std::string::npos)
      << resumed.warnings[0];
  EXPECT_NE(resumed.warnings[0].find("resumed by " + BuildText()), std::string::npos) << resumed.warnings[0];
  meta = nlohmann::json::parse(Slurp(meta_path));
  ASSERT_EQ(meta["resumed_by"].size(), 1u);
  EXPECT_TRUE(SameBuild(meta["resumed_by"][0]));
  EXPECT_NE(Slurp(dir_ / "out" / "summary.md").find("; resumed by " + BuildText()), std::string::npos);
}

// A run that diverges fails as diverged, with its status, even without a
// max_error in the criteria; results.csv and its schema say so.
TEST_F(SweepRunner, ARunThatDivergesFailsWithItsStatus) {
  testing::WriteText(dir_ / "diverging.yaml", R"(engine: kinematic
time_step: 0.001
duration: 30
robots:
  - {name: leader, pose: [0, 0, 0], trajectory: {type: constant, v: 20}}
  - {name: f, place: {relative_to: leader, l: 390, psi: pi}, d: 20, sensor: {}}
formation:
  - {follower: f, leader: leader, desired: {l: 400, psi: pi}, controller: {type: second_order, variant: published}}
)");
  testing::WriteText(dir_ / "s.yaml", "base: diverging.yaml\naxes:\n  - name: variant\n"
                                      "    path: formation[*].controller.variant\n    values: [published, mapped]\n");
  const SweepSpec s = LoadSweepFile((dir_ / "s.yaml").string());
  Run(s, "out", 2);
  const nlohmann::json published = nlohmann::json::parse(Slurp(dir_ / "out" / "runs" / "0.json"));
  EXPECT_EQ(published["status"], "diverged");
  EXPECT_FALSE(published["pass"].get<bool>());
  EXPECT_EQ(published["failure"], "diverged");
  EXPECT_LT(published["failure_time"].get<double>(), 30.0);
  EXPECT_NE(published["detail"].get<std::string>().find("f: the command is not finite"), std::string::npos);
  EXPECT_TRUE(published["settling_time"].is_null());
  const nlohmann::json mapped = nlohmann::json::parse(Slurp(dir_ / "out" / "runs" / "1.json"));
  EXPECT_EQ(mapped["status"], "ok");
  EXPECT_TRUE(mapped["pass"].get<bool>());
  const std::string csv = Slurp(dir_ / "out" / "results.csv");
  EXPECT_NE(csv.find(",second_order/published,diverged,false,diverged,"), std::string::npos) << csv;
  const nlohmann::json schema = nlohmann::json::parse(Slurp(dir_ / "out" / "results.schema.json"));
  EXPECT_EQ(schema["fields"].size(), static_cast<std::size_t>(std::count(csv.begin(), csv.begin() + csv.find('\n'), ',') + 1));
}

// Every file under `dir` whose name holds ".tmp", by path relative to it.
std::vector<std::string> TemporaryFiles(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.path().filename().string().find(".tmp") != std::string::npos)
      found.push_back(fs::relative(entry.path(), dir).string());
  std::sort(found.begin(), found.end());
  return found;
}

// A run, then a resume, leave no temporary file; and a resume removes those
// that killed writers left (results.schema.json.tmp.<pid>.<n>, ...) in the
// folder and in runs/, whichever shard wrote them, but no file of another
// naming, and none while another process is writing the folder.
TEST_F(SweepRunner, AResumeLeavesNoTemporaryFile) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  const fs::path out = dir_ / "out";
  Run(s, "out", 2, /*shard=*/0, /*shards=*/2);
  EXPECT_EQ(TemporaryFiles(out), std::vector<std::string>{});
  Run(s, "out", 2);
  EXPECT_EQ(TemporaryFiles(out), std::vector<std::string>{});
  const std::string reference = Slurp(out / "results.schema.json");

  const std::vector<std::string> stale = {"results.schema.json.tmp.4242.0", "results.csv.tmp.4242.1",
                                          "summary.md.tmp.17.3", "sweep.json.tmp.9.0", "runs/3.json.tmp.4242.2",
                                          "runs/4.json.tmp.5.0"};
  const std::vector<std::string> foreign = {"notes.tmp", "results.csv.tmp.mine", "runs/x.json.tmp.1.2"};
  for (const std::string& name : stale) testing::WriteText(out / name, "{\"partial");
  for (const std::string& name : foreign) testing::WriteText(out / name, "kept");
  const std::vector<std::string> only_foreign = {"notes.tmp", "results.csv.tmp.mine", "runs/x.json.tmp.1.2"};
  const SweepRunReport resumed = Run(s, "out", 2);
  EXPECT_EQ(resumed.already_done, 8u);
  EXPECT_EQ(TemporaryFiles(out), only_foreign);
  EXPECT_EQ(Slurp(out / "results.schema.json"), reference);
  EXPECT_EQ(Slurp(out / "notes.tmp"), "kept");

  // Another writer of the folder (a shard, say) may be writing the top-level
  // ones: they stay while it holds the folder's lock; a shard removes those
  // of its own runs only.
  for (const std::string& name : stale) testing::WriteText(out / name, "{\"partial");
  const int other = ::open((out / ".sweep.lock").c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(other, 0);
  ASSERT_EQ(::flock(other, LOCK_SH), 0);
  Run(s, "out", 2, /*shard=*/1, /*shards=*/2);
  EXPECT_EQ(TemporaryFiles(out),
            (std::vector<std::string>{"notes.tmp", "results.csv.tmp.4242.1", "results.csv.tmp.mine",
                                      "results.schema.json.tmp.4242.0", "runs/4.json.tmp.5.0", "runs/x.json.tmp.1.2",
                                      "summary.md.tmp.17.3", "sweep.json.tmp.9.0"}));
  ::close(other);
  Run(s, "out", 2);
  EXPECT_EQ(TemporaryFiles(out), only_foreign);
  EXPECT_EQ(Slurp(out / "notes.tmp"), "kept");
}

}  // namespace
}  // namespace formation
