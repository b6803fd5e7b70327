// `formation sweep` as a user (or Slurm) meets it, through real processes of
// the built program: bad sweep files get one line and a non-zero exit; a
// sweep killed mid-way (SIGKILL or SIGINT) and run again completes with no
// run lost or duplicated; the emitted sbatch script run as Slurm would run
// its array tasks (environment set, separate processes), then merged, gives
// the unsharded result; and, where slurmctld and slurmd can be started, the
// same through a real single-node Slurm.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sweep_test_util.h"

extern char** environ;

namespace formation {
namespace {

namespace fs = std::filesystem;
using testing::RunFiles;
using testing::Slurp;
using Clock = std::chrono::steady_clock;

struct Result {
  int exit_code = -1;  // -N: killed by signal N
  std::string output;  // stdout and stderr
};

// Starts `argv` with `env` added to this process's environment, its stdout
// and stderr into `output`; with `block_sigint`, SIGINT blocked at its start.
pid_t Spawn(const std::vector<std::string>& argv, const std::string& output,
            const std::vector<std::string>& env = {}, bool block_sigint = false) {
  std::vector<std::string> environment(env);
  for (char** e = environ; *e; ++e) environment.emplace_back(*e);
  std::vector<char*> args, envp;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  for (const std::string& e : environment) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  if (block_sigint) {
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    posix_spawnattr_setsigmask(&attributes, &mask);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK);
  }
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &actions, &attributes, args.data(), envp.data());
  posix_spawnattr_destroy(&attributes);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

int Wait(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1000;
  return WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? -WTERMSIG(status) : -1000;
}

// Wait, but killing the process (SIGKILL) when it has not ended within
// `limit`: returns -1001 then.
int WaitAtMost(pid_t pid, std::chrono::milliseconds limit) {
  const auto deadline = Clock::now() + limit;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (Clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1001;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? -WTERMSIG(status) : -1000;
}

class SweepCommand : public testing::TempDirTest {
 protected:
  Result Run(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
    std::vector<std::string> argv = {FORMATION_CLI};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::string out = (dir_ / ("output." + std::to_string(outputs_++))).string();
    Result r;
    const pid_t pid = Spawn(argv, out, env);
    if (pid < 0) return r;
    r.exit_code = Wait(pid);
    r.output = Slurp(out);
    return r;
  }
  static std::size_t Count(const std::string& s, char c) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), c)); }
  static std::size_t JsonFiles(const fs::path& dir) {
    std::size_t n = 0;
    for (const auto& [name, text] : RunFiles(dir)) n += name.size() > 5 && name.substr(name.size() - 5) == ".json";
    return n;
  }
  // A sweep long enough to be interrupted: 60 runs of 20 s.
  std::string LongSweep() { return testing::WriteSmallSweep(dir_, /*reps=*/15, /*duration=*/20.0); }

  // Starts the long sweep into `out`, waits until a few runs are recorded,
  // sends `signal`, and returns how the process ended.
  int Interrupt(const std::string& sweep, const fs::path& out, int signal) {
    const pid_t pid = Spawn({FORMATION_CLI, "sweep", sweep, "--out", out.string(), "--jobs", "2"},
                            (dir_ / "interrupted.out").string());
    EXPECT_GT(pid, 0);
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while (JsonFiles(out) < 5 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    int status = 0;
    EXPECT_EQ(waitpid(pid, &status, WNOHANG), 0) << "the sweep ended before it could be interrupted";
    kill(pid, signal);
    return Wait(pid);
  }
  // Every record in out/runs/ is whole JSON, and the run is not complete.
  void ExpectWholeRecordsOfAPartialSweep(const fs::path& out) {
    std::size_t records = 0;
    for (const auto& [name, text] : RunFiles(out)) {
      if (name.find(".tmp") != std::string::npos) continue;  // a write in flight, never a record
      ++records;
      EXPECT_FALSE(nlohmann::json::parse(text, nullptr, false).is_discarded()) << name;
    }
    EXPECT_GE(records, 5u);
    EXPECT_LT(records, 60u);
    EXPECT_FALSE(fs::exists(out / "results.csv"));
  }
  void ExpectSameResults(const fs::path& a, const fs::path& b) {
    EXPECT_EQ(Slurp(a / "results.csv"), Slurp(b / "results.csv"));
    EXPECT_EQ(Slurp(a / "summary.md"), Slurp(b / "summary.md"));
  }

  int outputs_ = 0;
};

TEST_F(SweepCommand, HelpListsTheSweepCommand) {
  const Result top = Run({"--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.output.find("sweep"), std::string::npos);
  const Result help = Run({"sweep", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* option : {"--out", "--jobs", "--shard", "--shards", "--emit-slurm", "--merge", "--keep-logs"})
    EXPECT_NE(help.output.find(option), std::string::npos) << option;
}

TEST_F(SweepCommand, BadSweepFilesAreOneLineNamingFileLineAndKey) {
  const std::string base = "base: " + testing::SourceFile("worlds/default_kinematic.yaml") + "\n";
  struct Case {
    const char* name;
    std::string text;
    std::string expected;  // after "FILE:"
  };
  const std::vector<Case> cases = {
      {"unknown_axis", base + "axes:\n  - name: latency\n    path: robots[name=r9].sensor.latency\n    values: [0]\n",
       "4: axes[0].path: unknown axis: 'robots[name=r9].sensor.latency' selects nothing"},
      {"empty_range", base + "axes:\n  - path: robots[sensor].sensor.latency\n    range: {from: 0, to: 0.1, steps: 0}\n",
       "4: axes[0].range: empty range (steps: 0)"},
      {"unknown_law", base + "axes:\n  - name: law\n    path: formation[*].controller\n    values:\n      - {type: pid}\n",
       "6: axes[0].values[0] (law = {type: pid}): "},
  };
  for (const Case& c : cases) {
    const fs::path file = dir_ / (std::string(c.name) + ".yaml");
    testing::WriteText(file, c.text);
    const Result r = Run({"sweep", file.string(), "--out", (dir_ / "out").string()});
    EXPECT_EQ(r.exit_code, 1) << c.name;
    EXPECT_EQ(Count(r.output, '\n'), 1u) << c.name << ": " << r.output;
    EXPECT_EQ(r.output.rfind("formation: error: " + file.string() + ":" + c.expected, 0), 0u) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "out" / "runs")) << c.name;
  }
  const Result law = Run({"sweep", (dir_ / "unknown_law.yaml").string(), "--dry-run"});
  EXPECT_NE(law.output.find("formation[0].controller.type: unknown controller 'pid'"), std::string::npos) << law.output;
  const Result missing = Run({"sweep", (dir_ / "nope.yaml").string(), "--out", (dir_ / "o").string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("nope.yaml: cannot open the sweep file"), std::string::npos);
  const Result shards = Run({"sweep", testing::WriteSmallSweep(dir_), "--out", (dir_ / "o").string(), "--shards", "2"});
  EXPECT_EQ(shards.exit_code, 2);  // a usage error: --shards without --shard outside Slurm
  EXPECT_NE(shards.output.find("SLURM_ARRAY_TASK_ID"), std::string::npos) << shards.output;
}

// On engine: bullet each run's wheel slip and applied disturbance reach
// results.csv: a force axis on the campaign's base world, 2 s runs.
TEST_F(SweepCommand, BulletRunsCarrySlipAndDisturbanceIntoResults) {
  const std::string sweep = (dir_ / "push.yaml").string();
  testing::WriteText(sweep, "base: " + testing::SourceFile("worlds/bullet/robustness_base.yaml") +
                                "\nset: {duration: 2}\naxes:\n  - name: push\n"
                                "    path: robots[name=r2].disturbance\n"
                                "    values: [{force_y: 0}, {force_y: 3, force_y_amplitude: 0}]\n"
                                "    labels: ['0', '3']\n");
  const Result r = Run({"sweep", sweep, "--out", (dir_ / "out").string(), "--jobs", "1", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = Slurp(dir_ / "out" / "results.csv");
  std::vector<std::string> header, rows[2];
  std::stringstream lines(csv);
  std::string line;
  auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::stringstream s(text);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
    if (!text.empty() && text.back() == ',') cells.emplace_back();
    return cells;
  };
  std::getline(lines, line);
  header = split(line);
  for (auto& row : rows) {
    std::getline(lines, line);
    row = split(line);
  }
  auto cell = [&](int run, const std::string& column) -> std::string {
    const auto at = std::find(header.begin(), header.end(), column);
    if (at == header.end()) return "(no column " + column + ")";
    const auto i = static_cast<std::size_t>(at - header.begin());
    return i < rows[run].size() ? rows[run][i] : "(short row)";
  };
  // Slip of every robot's wheels, in both runs.
  for (int run : {0, 1}) {
    EXPECT_GT(std::stod(cell(run, "r2.wheel0.slip_ratio.mean_abs")), 0.0) << csv;
    EXPECT_GE(std::stod(cell(run, "r3.wheel1.slip_ratio.max_abs")), 0.0) << csv;
    EXPECT_GE(std::stod(cell(run, "r2.wheel1.lateral_slip.max_abs")), 0.0) << csv;
  }
  // The force only where one was applied: 3 N to r2's left.
  EXPECT_EQ(cell(0, "r2.disturbance.force_y.max_abs"), "") << csv;
  EXPECT_EQ(cell(1, "r2.disturbance.force_y.max_abs"), "3") << csv;
  EXPECT_NEAR(std::stod(cell(1, "r2.disturbance.force_y.mean_abs")), 3.0, 0.01) << csv;
  EXPECT_EQ(cell(1, "r2.disturbance.force_x.max_abs"), "0") << csv;
}

// A run kept with --keep-logs repeats from its world.yaml, from any folder:
// the sweep's overrides and seed are in it, and the paths that were relative
// to the base world (a URDF, a package_path) are absolute.
TEST_F(SweepCommand, AKeptRunRepeatsFromItsWorldFileInAnotherFolder) {
  const fs::path w = dir_ / "w";
  fs::create_directories(w / "robots");
  fs::copy_file(testing::SourceFile("robots/turtlebot3/urdf/turtlebot3_burger.urdf"), w / "robots" / "burger.urdf");
  fs::create_directory_symlink(testing::SourceFile("robots/turtlebot3"), w / "tb3");
  testing::WriteText(w / "base.yaml",
                     "engine: bullet\ncontrol_rate: 100\nduration: 5\nlog_rate: 50\n"
                     "package_path: [turtlebot3_description=tb3]\nrobots:\n"
                     "  - {name: r1, urdf: robots/burger.urdf, drive: {wheel_effort: 1.4}, pose: [0, 0, 0],\n"
                     "     trajectory: {type: constant, v: 0.1}}\n"
                     "  - {name: r2, urdf: robots/burger.urdf, drive: {wheel_effort: 1.4}, pose: [-0.6, 0.1, 0],\n"
                     "     d: 0.05, sensor: {rate: 30, noise: {range: 0.005}}}\nformation:\n"
                     "  - {follower: r2, leader: r1, desired: {l: 0.5, psi: pi}, controller: {type: first_order}}\n");
  const std::string sweep = (dir_ / "s.yaml").string();
  testing::WriteText(sweep, "base: w/base.yaml\nset: {duration: 1}\naxes:\n  - name: latency\n"
                            "    path: robots[sensor].sensor.latency\n    values: [0, 0.05]\n");
  const Result r = Run({"sweep", sweep, "--out", (dir_ / "out").string(), "--keep-logs", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const fs::path run = dir_ / "out" / "logs" / "1";
  const std::string world = Slurp(run / "world.yaml");
  EXPECT_NE(world.find("latency: 0.05"), std::string::npos) << world;
  EXPECT_NE(world.find("\nduration: 1\n"), std::string::npos) << world;
  EXPECT_NE(world.find("urdf: " + (w / "robots" / "burger.urdf").string()), std::string::npos) << world;
  const nlohmann::json record = nlohmann::json::parse(Slurp(dir_ / "out" / "runs" / "1.json"));
  EXPECT_NE(world.find("\nseed: " + record["seed"].get<std::string>() + "\n"), std::string::npos) << world;
  std::FILE* again = popen(("cd / && " + std::string(FORMATION_CLI) + " run " + (run / "world.yaml").string() +
                            " --quiet --out " + (dir_ / "again").string() + " --allow-folder " + w.string() + " 2>&1")
                               .c_str(),
                           "r");
  ASSERT_NE(again, nullptr);
  char buffer[512];
  std::string said;
  while (std::fgets(buffer, sizeof buffer, again)) said += buffer;
  ASSERT_EQ(pclose(again), 0) << said;
  EXPECT_EQ(Slurp(dir_ / "again" / "log.csv"), Slurp(run / "log.csv"));
  EXPECT_TRUE(fs::exists(run / "log.schema.json"));
}

// A finished sweep folder whose runs/ and logs/ were replaced by links (a
// folder from someone else, say): resuming it is one line and exit 1, and
// nothing is written into, or removed from, where the links point.
TEST_F(SweepCommand, AResumeRefusesLinksAtRunsAndLogs) {
  const std::string sweep = testing::WriteSmallSweep(dir_, /*reps=*/1, /*duration=*/2.0);
  const fs::path out = dir_ / "out";
  const Result first = Run({"sweep", sweep, "--out", out.string(), "--keep-logs", "--quiet"});
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const fs::path runs_victim = dir_ / "victim_runs", logs_victim = dir_ / "victim_logs";
  testing::WriteText(runs_victim / "precious.txt", "mine");
  fs::copy(out / "logs", logs_victim, fs::copy_options::recursive);  // run folders, which a resume replaces
  testing::WriteText(logs_victim / "2" / "precious.txt", "mine");
  fs::remove_all(out / "runs");
  fs::remove_all(out / "logs");
  fs::create_directory_symlink(runs_victim, out / "runs");
  fs::create_directory_symlink(logs_victim, out / "logs");
  auto listing = [](const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) names.push_back(entry.path().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  const std::vector<std::string> runs_before = listing(runs_victim), logs_before = listing(logs_victim);

  const Result both = Run({"sweep", sweep, "--out", out.string(), "--keep-logs", "--quiet"});
  EXPECT_EQ(both.exit_code, 1) << both.output;
  EXPECT_EQ(both.output, "formation: error: " + (out / "runs").string() +
                             ": is a symbolic link; refusing to write through it\n");
  // runs/ a real folder again: logs/ is refused the same way.
  fs::remove(out / "runs");
  fs::create_directory(out / "runs");
  const Result logs = Run({"sweep", sweep, "--out", out.string(), "--keep-logs", "--quiet"});
  EXPECT_EQ(logs.exit_code, 1) << logs.output;
  EXPECT_EQ(logs.output, "formation: error: " + (out / "logs").string() +
                             ": is a symbolic link; refusing to write through it\n");
  EXPECT_EQ(listing(runs_victim), runs_before);
  EXPECT_EQ(listing(logs_victim), logs_before);
  EXPECT_EQ(Slurp(runs_victim / "precious.txt"), "mine");
  EXPECT_EQ(Slurp(logs_victim / "2" / "precious.txt"), "mine");
  EXPECT_TRUE(fs::is_empty(out / "runs"));

  // The same for a merge into a folder whose runs/ is a link, and for the
  // Slurm scripts' slurm/ and shards/.
  const fs::path merged = dir_ / "merged";
  fs::create_directories(merged);
  fs::create_directory_symlink(runs_victim, merged / "runs");
  const Result merge = Run({"sweep", "--merge", out.string(), "--out", merged.string(), "--quiet"});
  EXPECT_EQ(merge.exit_code, 1) << merge.output;
  EXPECT_EQ(merge.output, "formation: error: " + (merged / "runs").string() +
                              ": is a symbolic link; refusing to write through it\n");
  for (const char* sub : {"slurm", "shards"}) {
    SCOPED_TRACE(sub);
    const fs::path emitted = dir_ / (std::string("emitted_") + sub);
    fs::create_directories(emitted);
    fs::create_directory_symlink(runs_victim, emitted / sub);
    const Result slurm = Run({"sweep", sweep, "--out", emitted.string(), "--emit-slurm", "--shards", "2"});
    EXPECT_EQ(slurm.exit_code, 1) << slurm.output;
    EXPECT_EQ(slurm.output, "formation: error: " + (emitted / sub).string() +
                                ": is a symbolic link; refusing to write through it\n");
  }
  EXPECT_EQ(listing(runs_victim), runs_before);
}

// A base world outside the sweep file's folder and the shipped worlds/ is
// read only with the user's leave: --allow-folder or FORMATION_ALLOW_FOLDERS.
TEST_F(SweepCommand, ABaseOutsideTheSweepFilesFolderNeedsAllowFolder) {
  const fs::path other = fs::canonical(dir_) / "other";
  testing::WriteText(other / "base.yaml", Slurp(testing::SourceFile("worlds/default_kinematic.yaml")));
  const std::string sweep = (dir_ / "sweeps" / "s.yaml").string();
  testing::WriteText(sweep, "base: ../other/base.yaml\n");
  const Result refused = Run({"sweep", sweep, "--dry-run"});
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_EQ(Count(refused.output, '\n'), 1u) << refused.output;
  EXPECT_EQ(refused.output.rfind("formation: error: " + sweep + ":1: base: '../other/base.yaml' is " +
                                     (other / "base.yaml").string() + ", outside the sweep file's folder ",
                                 0),
            0u)
      << refused.output;
  EXPECT_NE(refused.output.find("pass --allow-folder " + other.string()), std::string::npos) << refused.output;
  const Result flag = Run({"sweep", sweep, "--dry-run", "--allow-folder", other.string()});
  EXPECT_EQ(flag.exit_code, 0) << flag.output;
  const Result variable = Run({"sweep", sweep, "--dry-run"}, {"FORMATION_ALLOW_FOLDERS=" + other.string()});
  EXPECT_EQ(variable.exit_code, 0) << variable.output;
}

TEST_F(SweepCommand, KilledSweepResumesWithNoRunLostOrDuplicated) {
  const std::string sweep = LongSweep();
  ASSERT_EQ(Run({"sweep", sweep, "--out", (dir_ / "reference").string(), "--quiet"}).exit_code, 0);
  ASSERT_EQ(JsonFiles(dir_ / "reference"), 60u);

  EXPECT_EQ(Interrupt(sweep, dir_ / "killed", SIGKILL), -SIGKILL);
  ExpectWholeRecordsOfAPartialSweep(dir_ / "killed");
  const Result resumed = Run({"sweep", sweep, "--out", (dir_ / "killed").string()});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("found done"), std::string::npos) << resumed.output;
  EXPECT_EQ(JsonFiles(dir_ / "killed"), 60u);
  EXPECT_EQ(RunFiles(dir_ / "killed").size(), 60u);  // no temporary file left
  ExpectSameResults(dir_ / "killed", dir_ / "reference");
}

TEST_F(SweepCommand, InterruptedSweepSaysHowToResumeAndDoes) {
  const std::string sweep = LongSweep();
  ASSERT_EQ(Run({"sweep", sweep, "--out", (dir_ / "reference").string(), "--quiet", "--jobs", "1"}).exit_code, 0);

  EXPECT_EQ(Interrupt(sweep, dir_ / "stopped", SIGINT), 128 + SIGINT);
  const std::string said = Slurp(dir_ / "interrupted.out");
  EXPECT_NE(said.find("interrupted"), std::string::npos) << said;
  EXPECT_NE(said.find("run the same command again to resume"), std::string::npos) << said;
  ExpectWholeRecordsOfAPartialSweep(dir_ / "stopped");
  EXPECT_EQ(RunFiles(dir_ / "stopped").size(), JsonFiles(dir_ / "stopped"));  // runs in flight left nothing
  ASSERT_EQ(Run({"sweep", sweep, "--out", (dir_ / "stopped").string(), "--quiet"}).exit_code, 0);
  EXPECT_EQ(JsonFiles(dir_ / "stopped"), 60u);
  ExpectSameResults(dir_ / "stopped", dir_ / "reference");
}

// SIGINT at any moment of `formation sweep`, from its start-up (reading a
// sweep of 600 points takes a while) through its runs, ends it with 128 + 2,
// never by the signal itself, and leaves no folder or a resumable one with
// no temporary file. The processes sent a signal at a fixed delay start with
// SIGINT blocked: one that arrives before the program has run a line of its
// own (while the dynamic loader works, say) is held, not fatal, and must be
// taken as soon as the command starts; later ones take the same path as
// with an unblocked start. The others start as usual and are sent SIGINT
// 100 and 200 ms after the start (well past the loader, while the sweep is
// read), once the folder is created, and once runs are recorded.
TEST_F(SweepCommand, SigintAtAnyMomentExitsWith130AndLeavesAResumableFolder) {
  const std::string sweep = (dir_ / "wide.yaml").string();
  testing::WriteText(sweep, "base: " + testing::SourceFile("worlds/default_kinematic.yaml") +
                                "\nset: {duration: 0.2}\naxes:\n  - name: latency\n"
                                "    path: robots[sensor].sensor.latency\n"
                                "    range: {from: 0, to: 0.1, steps: 300}\n  - name: law\n"
                                "    path: formation[*].controller\n    values:\n"
                                "      - {type: first_order, variant: published}\n      - {type: desai}\n");
  const std::string kFolder = "folder", kRecords = "records";
  const std::vector<std::string> moments = {"0",  "2",   "5",    "10",   "20",    "40",
                                            "80", "160", "320", "u100", "u200", kFolder, kRecords};
  fs::path last;
  for (const std::string& moment : moments) {
    const fs::path out = dir_ / ("out_" + moment);
    const std::string said = (dir_ / ("said_" + moment)).string();
    const bool blocked = std::isdigit(static_cast<unsigned char>(moment[0]));
    const pid_t pid =
        Spawn({FORMATION_CLI, "sweep", sweep, "--out", out.string(), "--jobs", "2"}, said, {}, blocked);
    ASSERT_GT(pid, 0);
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    if (blocked || moment[0] == 'u')
      std::this_thread::sleep_for(std::chrono::milliseconds(std::stoi(moment.substr(blocked ? 0 : 1))));
    while (moment == kFolder && !fs::exists(out / "sweep.json") && Clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    while (moment == kRecords && JsonFiles(out) < 3 && Clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    kill(pid, SIGINT);
    EXPECT_EQ(WaitAtMost(pid, std::chrono::seconds(10)), 128 + SIGINT) << "SIGINT at " << moment << ": " << Slurp(said);
    if (!fs::exists(out)) continue;
    last = out;
    for (const auto& entry : fs::recursive_directory_iterator(out))
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    for (const auto& [name, text] : RunFiles(out))
      EXPECT_FALSE(nlohmann::json::parse(text, nullptr, false).is_discarded()) << out << ": " << name;
  }
  ASSERT_FALSE(last.empty());
  // The folder resumes (a few of its runs, to keep the test short).
  const Result resumed = Run({"sweep", sweep, "--out", last.string(), "--shards", "100", "--shard", "0", "--quiet"});
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_GE(JsonFiles(last), 6u);
}

TEST_F(SweepCommand, SbatchArrayTasksRunAsSlurmWouldThenMergeEqualTheUnshardedSweep) {
  const std::string sweep = testing::WriteSmallSweep(dir_, /*reps=*/3);
  ASSERT_EQ(Run({"sweep", sweep, "--out", (dir_ / "whole").string(), "--quiet"}).exit_code, 0);
  const fs::path out = dir_ / "cluster";
  const Result emitted = Run({"sweep", sweep, "--out", out.string(), "--emit-slurm", "--shards", "3",
                              "--cpus-per-task", "1"});
  ASSERT_EQ(emitted.exit_code, 0) << emitted.output;
  EXPECT_NE(emitted.output.find("sbatch --dependency=afterany:$jid"), std::string::npos) << emitted.output;
  // Each array task in its own process, at once, with the variables Slurm sets.
  std::vector<pid_t> tasks;
  for (int i = 0; i < 3; ++i)
    tasks.push_back(Spawn({"bash", (out / "sweep.sbatch").string()}, (dir_ / ("task" + std::to_string(i))).string(),
                          {"SLURM_ARRAY_TASK_ID=" + std::to_string(i), "SLURM_ARRAY_JOB_ID=4242",
                           "SLURM_JOB_ID=" + std::to_string(4243 + i), "SLURM_CPUS_PER_TASK=1"}));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Wait(tasks[static_cast<std::size_t>(i)]), 0) << Slurp(dir_ / ("task" + std::to_string(i)));
  EXPECT_EQ(JsonFiles(out / "shards" / "1"), 4u);  // ids 1, 4, 7, 10 of 12
  const pid_t merge = Spawn({"bash", (out / "merge.sbatch").string()}, (dir_ / "merge").string());
  ASSERT_EQ(Wait(merge), 0) << Slurp(dir_ / "merge");
  ExpectSameResults(out, dir_ / "whole");
  EXPECT_EQ(JsonFiles(out), 12u);
}

// The same through the program, with a sweep file named
// $'inj\ntouch PWNED\nx.yaml' in a folder whose name holds $(...), quotes
// and a newline, and an output folder whose name holds $(...), backquotes
// and ';': both scripts run the sweep and its merge from a scratch folder and
// create nothing else, and the submit line the command prints, pasted into
// bash with a stub sbatch on PATH, gives sbatch each script's path whole.
TEST_F(SweepCommand, EmittedScriptsAndSubmitLineRunNothingFromNames) {
  const fs::path folder = dir_ / "in $(touch INJ_A) 'q' \"dq\"\n`touch INJ_B`";
  fs::create_directories(folder);
  const fs::path sweep = folder / "inj\ntouch PWNED\nx.yaml";
  fs::rename(testing::WriteSmallSweep(folder, /*reps=*/1), sweep);
  const fs::path out = dir_ / "out$(touch${IFS}INJ_C)`touch${IFS}INJ_D`;touch${IFS}INJ_E";
  const Result emitted = Run({"sweep", sweep.string(), "--out", out.string(), "--emit-slurm", "--shards", "1"});
  ASSERT_EQ(emitted.exit_code, 0) << emitted.output;
  const fs::path scratch = dir_ / "scratch";
  fs::create_directories(scratch);
  for (const char* script : {"sweep.sbatch", "merge.sbatch"}) {
    const pid_t pid = Spawn({"bash", "-c", "cd \"$1\" && exec bash \"$2\"", "bash", scratch.string(),
                             (out / script).string()},
                            (dir_ / (std::string(script) + ".said")).string(), {"SLURM_ARRAY_TASK_ID=0"});
    EXPECT_EQ(Wait(pid), 0) << script << ": " << Slurp(dir_ / (std::string(script) + ".said"));
  }
  EXPECT_EQ(JsonFiles(out), 4u);
  EXPECT_TRUE(fs::exists(out / "results.csv"));

  const fs::path stubs = dir_ / "stubs";
  testing::WriteText(stubs / "sbatch", "#!/bin/bash\nprintf '%s\\0' \"$@\" >> \"$RECORD\"\necho 42\n");
  fs::permissions(stubs / "sbatch", fs::perms::owner_all);
  const std::size_t at = emitted.output.find("  jid=");
  ASSERT_NE(at, std::string::npos) << emitted.output;
  const std::string submit = emitted.output.substr(at, emitted.output.find('\n', at) - at);
  const std::string record = (dir_ / "sbatch.args").string();
  const pid_t pid = Spawn({"bash", "-c", "cd \"$1\" && PATH=\"$2:$PATH\" && eval \"$3\"", "bash", scratch.string(),
                           stubs.string(), submit},
                          (dir_ / "submit.said").string(), {"RECORD=" + record});
  EXPECT_EQ(Wait(pid), 0) << submit << ": " << Slurp(dir_ / "submit.said");
  const std::string args = Slurp(record);
  EXPECT_EQ(args, std::string("--parsable") + '\0' + (out / "sweep.sbatch").string() + '\0' +
                      "--dependency=afterany:42" + '\0' + (out / "merge.sbatch").string() + '\0')
      << submit;

  EXPECT_TRUE(fs::is_empty(scratch));
  for (const auto& entry : fs::recursive_directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.rfind("INJ", 0) != 0 && name != "PWNED") << "injected: " << entry.path();
  }
}

// A real single-node Slurm: munged, slurmctld and slurmd started here with a
// configuration of their own (ports, spool and state in the test's folder),
// the array submitted with sbatch --wait, then the merge job. Skipped when
// Slurm or munge is not installed, its daemons do not come up, or
// FORMATION_SKIP_SLURM_TEST is set.
class RealSlurm : public SweepCommand {
 protected:
  static bool Have(const char* program) {
    return std::system(("command -v " + std::string(program) + " >/dev/null 2>&1").c_str()) == 0;
  }
  void TearDown() override {
    for (auto it = daemons_.rbegin(); it != daemons_.rend(); ++it) {
      kill(*it, SIGTERM);
      const auto deadline = Clock::now() + std::chrono::seconds(5);
      int status = 0;
      while (waitpid(*it, &status, WNOHANG) == 0 && Clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (waitpid(*it, &status, WNOHANG) == 0) {
        kill(*it, SIGKILL);
        waitpid(*it, &status, 0);
      }
    }
    SweepCommand::TearDown();
  }
  std::string Capture(const std::string& command) {
    std::string out;
    if (std::FILE* p = popen(command.c_str(), "r")) {
      char buffer[512];
      for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, p)) > 0;) out.append(buffer, n);
      pclose(p);
    }
    return out;
  }
  std::vector<pid_t> daemons_;
};

TEST_F(RealSlurm, SubmittedArrayAndMergeEqualTheUnshardedSweep) {
  if (std::getenv("FORMATION_SKIP_SLURM_TEST")) GTEST_SKIP() << "FORMATION_SKIP_SLURM_TEST is set; skipped";
  for (const char* program : {"slurmctld", "slurmd", "sbatch", "sinfo", "munged"})
    if (!Have(program)) GTEST_SKIP() << program << " is not installed (apt-get install slurm-wlm munge); skipped";
  if (geteuid() != 0) GTEST_SKIP() << "starting slurmd needs root; skipped";

  // munge with a key and socket of its own.
  const fs::path m = dir_ / "munge";
  fs::create_directories(m);
  testing::WriteText(m / "munge.key", std::string(1024, 'k'));
  fs::permissions(m / "munge.key", fs::perms::owner_read);
  fs::permissions(m, fs::perms::owner_all);
  const std::string socket = (m / "munge.socket").string();
  daemons_.push_back(Spawn({"munged", "--foreground", "--force", "--key-file=" + (m / "munge.key").string(),
                            "--socket=" + socket, "--pid-file=" + (m / "munged.pid").string(),
                            "--log-file=" + (m / "munged.log").string(), "--seed-file=" + (m / "seed").string()},
                           (m / "munged.out").string()));

  const std::string host = [] {
    char name[256] = {};
    gethostname(name, sizeof name - 1);
    std::string h = name;
    return h.substr(0, h.find('.'));
  }();
  const fs::path s = dir_ / "slurm";
  fs::create_directories(s / "state");
  fs::create_directories(s / "spool");
  const std::string conf = (s / "slurm.conf").string();
  const int port = 17000 + static_cast<int>(getpid() % 2000);
  testing::WriteText(conf, "ClusterName=formationtest\nSlurmctldHost=" + host + "\nSlurmUser=root\nSlurmdUser=root\n"
                           "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" + socket + "\n"
                           "SlurmctldPort=" + std::to_string(port) + "\nSlurmdPort=" + std::to_string(port + 1) + "\n"
                           "StateSaveLocation=" + (s / "state").string() + "\nSlurmdSpoolDir=" + (s / "spool").string() + "\n"
                           "SlurmctldPidFile=" + (s / "slurmctld.pid").string() + "\nSlurmdPidFile=" + (s / "slurmd.pid").string() + "\n"
                           "SlurmctldLogFile=" + (s / "slurmctld.log").string() + "\nSlurmdLogFile=" + (s / "slurmd.log").string() + "\n"
                           "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nMpiDefault=none\n"
                           "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\nReturnToService=2\n"
                           "SchedulerType=sched/builtin\nJobCompType=jobcomp/none\nJobAcctGatherType=jobacct_gather/none\n"
                           "AccountingStorageType=accounting_storage/none\nMaxArraySize=1000\n"
                           "NodeName=" + host + " CPUs=" + std::to_string(std::max(1u, std::thread::hardware_concurrency())) +
                           " State=UNKNOWN\nPartitionName=test Nodes=" + host + " Default=YES MaxTime=INFINITE State=UP\n");
  const std::vector<std::string> env = {"SLURM_CONF=" + conf};
  daemons_.push_back(Spawn({"slurmctld", "-D", "-i", "-f", conf}, (s / "slurmctld.out").string(), env));
  daemons_.push_back(Spawn({"slurmd", "-D", "-f", conf, "-N", host}, (s / "slurmd.out").string(), env));
  const std::string slurm_env = "SLURM_CONF='" + conf + "' ";
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  std::string state;
  while (Clock::now() < deadline) {
    state = Capture(slurm_env + "sinfo -h -o %T 2>/dev/null");
    if (state.find("idle") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  if (state.find("idle") == std::string::npos)
    GTEST_SKIP() << "Slurm did not come up within 30 s (sinfo: '" << state << "'); slurmctld: "
                 << Slurp(s / "slurmctld.log").substr(0, 400) << " slurmd: " << Slurp(s / "slurmd.log").substr(0, 400);

  const std::string sweep = testing::WriteSmallSweep(dir_, /*reps=*/3);
  ASSERT_EQ(Run({"sweep", sweep, "--out", (dir_ / "whole").string(), "--quiet"}).exit_code, 0);
  const fs::path out = dir_ / "cluster";
  ASSERT_EQ(Run({"sweep", sweep, "--out", out.string(), "--emit-slurm", "--shards", "3", "--cpus-per-task", "1",
                 "--time", "00:05:00"})
                .exit_code,
            0);
  const std::string submitted = Capture(slurm_env + "sbatch --wait --parsable '" + (out / "sweep.sbatch").string() +
                                        "' 2>&1; echo \"rc=$?\"");
  ASSERT_NE(submitted.find("rc=0"), std::string::npos) << submitted << Slurp(s / "slurmctld.log").substr(0, 2000);
  const std::string merged = Capture(slurm_env + "sbatch --wait --parsable '" + (out / "merge.sbatch").string() +
                                     "' 2>&1; echo \"rc=$?\"");
  ASSERT_NE(merged.find("rc=0"), std::string::npos) << merged;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(JsonFiles(out / "shards" / std::to_string(i)), 4u) << i;
  std::size_t task_outputs = 0;  // %A_%a.out of the array's tasks, %j_merge.out of the merge
  for (const auto& entry : fs::directory_iterator(out / "slurm")) task_outputs += entry.path().extension() == ".out";
  EXPECT_EQ(task_outputs, 4u);
  ExpectSameResults(out, dir_ / "whole");
}

}  // namespace
}  // namespace formation
