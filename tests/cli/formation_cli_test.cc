// The `formation` program as a user meets it: help, a run's files, and bad
// input answered with one line and a non-zero exit, leaving earlier outputs whole.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "../robots/test_urdfs.h"
#include "formation/worlds/run_folder.h"

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs `formation ARGS` in the working directory `cwd` (empty: this one);
// "__timeout__ ARGS" runs under a 30 s limit (exit 137 when it is reached).
Result RunCliIn(const std::string& cwd, const std::string& args) {
  const std::string limited = "__timeout__ ";
  const std::string program = args.rfind(limited, 0) == 0
                                  ? "timeout -s KILL 30 " + std::string(FORMATION_CLI) + " " +
                                        args.substr(limited.size()) + " 2>&1 </dev/null"
                                  : std::string(FORMATION_CLI) + " " + args + " 2>&1";
  const std::string command = (cwd.empty() ? std::string() : "cd '" + cwd + "' && ") + program;
  Result r;
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

Result RunCli(const std::string& args) { return RunCliIn("", args); }

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class FormationCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("formation_cli_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string World(const char* name) const { return std::string(FORMATION_SOURCE_DIR) + "/worlds/" + name; }
  fs::path dir_;
};

TEST_F(FormationCli, HelpListsCommandsAndOptions) {
  const Result top = RunCli("--help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.output.find("run"), std::string::npos);
  EXPECT_NE(top.output.find("check"), std::string::npos);
  const Result run = RunCli("run --help");
  EXPECT_EQ(run.exit_code, 0);
  for (const char* option : {"--out", "--seed", "--duration", "--threads"}) EXPECT_NE(run.output.find(option), std::string::npos);
}

TEST_F(FormationCli, RunWritesLogAndSummary) {
  const Result r = RunCli("run " + World("default_kinematic.yaml") + " --out " + (dir_ / "out").string() + " --duration 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The run folder holds its files and nothing else; nothing temporary is left beside it.
  std::set<std::string> files, beside;
  for (const auto& e : fs::directory_iterator(dir_ / "out")) files.insert(e.path().filename().string());
  EXPECT_EQ(files, (std::set<std::string>{"log.csv", "log.schema.json", "summary.json", "world.yaml"}));
  for (const auto& e : fs::directory_iterator(dir_)) beside.insert(e.path().filename().string());
  EXPECT_EQ(beside, (std::set<std::string>{"out"}));
  // world.yaml is the world as it ran: with --duration 3.
  EXPECT_NE(Slurp(dir_ / "out" / "world.yaml").find("\nduration: 3\n"), std::string::npos);
  const nlohmann::json summary = nlohmann::json::parse(Slurp(dir_ / "out" / "summary.json"));
  EXPECT_DOUBLE_EQ(summary["duration"].get<double>(), 3.0);
  ASSERT_EQ(summary["links"].size(), 2u);
  for (const auto& link : summary["links"]) {
    for (const char* key : {"settling_time", "peak_command", "saturation_time", "status_counts"})
      EXPECT_TRUE(link.contains(key)) << key;
    for (const auto& [name, e] : link["errors"].items())
      for (const char* key : {"settling_time", "overshoot_percent", "final", "rms", "max_abs"})
        EXPECT_TRUE(e.contains(key)) << name << "." << key;
  }
  const std::string log = Slurp(dir_ / "out" / "log.csv");
  EXPECT_EQ(log.rfind("t,r1.x,r1.y,r1.theta,r1.v,r1.w,", 0), 0u);
}

TEST_F(FormationCli, SameSeedSameBytesOtherSeedOtherBytes) {
  const std::string base = "run " + World("default_kinematic.yaml") + " --quiet --duration 4 --out ";
  ASSERT_EQ(RunCli(base + (dir_ / "a").string()).exit_code, 0);
  ASSERT_EQ(RunCli(base + (dir_ / "b").string()).exit_code, 0);
  ASSERT_EQ(RunCli(base + (dir_ / "c").string() + " --seed 99").exit_code, 0);
  EXPECT_EQ(Slurp(dir_ / "a" / "log.csv"), Slurp(dir_ / "b" / "log.csv"));
  EXPECT_EQ(Slurp(dir_ / "a" / "summary.json"), Slurp(dir_ / "b" / "summary.json"));
  EXPECT_NE(Slurp(dir_ / "a" / "log.csv"), Slurp(dir_ / "c" / "log.csv"));
}

// --threads changes how a Bullet step is computed, not what: the same bytes.
TEST_F(FormationCli, ThreadsGiveTheSameBytesAndOutOfRangeIsAUsageError) {
  const std::string base = "run " + World("default.yaml") + " --quiet --duration 2 --out ";
  ASSERT_EQ(RunCli(base + (dir_ / "one").string()).exit_code, 0);
  const Result two = RunCli(base + (dir_ / "two").string() + " --threads 2");
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_EQ(Slurp(dir_ / "one" / "log.csv"), Slurp(dir_ / "two" / "log.csv"));
  EXPECT_EQ(Slurp(dir_ / "one" / "summary.json"), Slurp(dir_ / "two" / "summary.json"));
  EXPECT_EQ(Slurp(dir_ / "one" / "world.yaml"), Slurp(dir_ / "two" / "world.yaml"));  // not a world setting
  for (const char* bad : {"0", "257", "two"}) {
    const Result r = RunCli(base + (dir_ / "bad").string() + " --threads " + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "bad"));
  }
  const Result kinematic = RunCli("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --threads 2 --out " +
                                  (dir_ / "kinematic").string());
  EXPECT_EQ(kinematic.exit_code, 0) << kinematic.output;
  EXPECT_NE(kinematic.output.find("the kinematic engine steps on one thread"), std::string::npos) << kinematic.output;
}

TEST_F(FormationCli, BadWorldFailsWithOneLineAndKeepsEarlierOutputs) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(RunCli("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --out " + out.string()).exit_code, 0);
  const std::string log_before = Slurp(out / "log.csv");
  const std::string summary_before = Slurp(out / "summary.json");

  const fs::path bad = dir_ / "bad.yaml";
  std::ofstream(bad) << "duration: 5\nrobots:\n  - name: a\n    pose: [0, 0, 0]\n    colour: red\n";
  const Result r = RunCli("run " + bad.string() + " --out " + out.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find(bad.string() + ":5:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("robots[0].colour"), std::string::npos) << r.output;
  EXPECT_EQ(Slurp(out / "log.csv"), log_before);
  EXPECT_EQ(Slurp(out / "summary.json"), summary_before);
}

// Hostile input as a user meets it: a one-line error and exit 1, at once,
// where a crash (SIGSEGV), a hang or an exhausted memory used to be.
class HostileInput : public FormationCli {
 protected:
  // Runs with a time limit; a process killed at the limit exits with 137.
  static Result Within(const std::string& args) { return RunCli("__timeout__ " + args); }
  static void ExpectOneLineError(const Result& r, const std::string& part) {
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output.substr(0, 400);
    EXPECT_EQ(r.output.rfind("formation: error: ", 0), 0u) << r.output.substr(0, 400);
    EXPECT_NE(r.output.find(part), std::string::npos) << r.output.substr(0, 400);
  }
  std::string Write(const std::string& name, const std::string& text) const {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  std::string DefaultWith(const std::string& extra) const { return Slurp(World("default.yaml")) + extra; }
};

TEST_F(HostileInput, SpecialFilesAreOneLineErrorsAtOnce) {
  const fs::path fifo = dir_ / "fifo.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& path : {fifo.string(), std::string("/dev/zero"), std::string("/dev/urandom"), dir_.string()}) {
    SCOPED_TRACE(path);
    ExpectOneLineError(Within("check " + path), "cannot open the world file (it is ");
    ExpectOneLineError(Within("run " + path + " --out " + (dir_ / "o").string()), "cannot open the world file");
    ExpectOneLineError(Within("sweep " + path + " --dry-run"), "cannot open the sweep file (it is ");
    const std::string sweep = Write("s.yaml", "base: " + path + "\n");
    ExpectOneLineError(Within("sweep " + sweep + " --dry-run --allow-folder /dev"),
                       "base: cannot open the world file '" + path + "' (it is ");
  }
  // `formation render` on a folder whose log.csv is a FIFO.
  fs::create_directories(dir_ / "run");
  ASSERT_EQ(::mkfifo((dir_ / "run" / "log.csv").c_str(), 0600), 0);
  ExpectOneLineError(Within("render " + (dir_ / "run").string()), "log.csv: cannot open the log (it is a FIFO");
}

TEST_F(HostileInput, ExtremeValuesAreOneLineErrors) {
  const std::string world = Slurp(World("default.yaml"));
  const std::string long_number(30000, '7');
  auto with = [&](const std::string& from, const std::string& to) {
    std::string text = world;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return Write("w.yaml", text.replace(at, from.size(), to));
  };
  ExpectOneLineError(Within("check " + with("duration: 40", "duration: " + long_number)),
                     "duration: a value of 30000 bytes is longer than the limit of 4096 bytes");
  ExpectOneLineError(Within("run " + with("duration: 40", "duration: " + long_number) + " --out " + (dir_ / "o").string()),
                     "longer than the limit");
  ExpectOneLineError(Within("run " + with("time_step: 0.001", "time_step: 1e-300") + " --out " + (dir_ / "o").string()),
                     "time_step: expected a value in [1e-06, 0.1], got 1e-300");
  ExpectOneLineError(Within("check " + with("duration: 40", "duration: 5\nduration: -1")),
                     "duration: the key is given twice in one map (lines ");
  EXPECT_FALSE(fs::exists(dir_ / "o"));
}

TEST_F(HostileInput, LargeRunsAndSweepsNeedAllowLargeAndSayTheirWork) {
  const std::string world = Write("long.yaml", DefaultWith("").replace(DefaultWith("").find("duration: 40"), 12, "duration: 100000"));
  ExpectOneLineError(Within("check " + world), "a large run: 100000000 engine steps (100000 s at 0.001 s) x 3 bodies");
  const Result allowed = Within("check " + world + " --allow-large");
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
  EXPECT_NE(allowed.output.find("note: " + world + ": a large run (--allow-large): 100000000 engine steps"),
            std::string::npos) << allowed.output;
  // --duration is held to the same limit, and a shorter one makes a long world's run small.
  EXPECT_EQ(Within("run " + world + " --duration 0.5 --quiet --out " + (dir_ / "short").string()).exit_code, 0);
  ExpectOneLineError(Within("run " + World("default.yaml") + " --duration 100000 --out " + (dir_ / "o").string()),
                     "--duration: a large run");
  ExpectOneLineError(Within("run " + World("default.yaml") + " --duration 1e300 --out " + (dir_ / "o").string()),
                     "--duration: expected a value in [1e-06, 1000000] s, got 1e+300");
  // A sweep of more than 10000 runs.
  const std::string sweep = Write("big.yaml", "base: " + World("default.yaml") +
                                                  "\nrepetitions: 10001\nset: {duration: 1}\n");
  ExpectOneLineError(Within("sweep " + sweep + " --dry-run"), "a large sweep: 1 points x 10001 repetitions = 10001 runs");
  const Result big = Within("sweep " + sweep + " --dry-run --allow-large");
  EXPECT_EQ(big.exit_code, 0) << big.output;
  EXPECT_NE(big.output.find("a large sweep (--allow-large): 1 points x 10001 repetitions = 10001 runs, 10001000 engine "
                            "steps in all"),
            std::string::npos)
      << big.output;
}

// 1,000 kinematic robots logged at 1 kHz for 10,000 s: exactly 10,000,000 steps
// (not a large run by its steps), but about 280 GB of log.csv.
std::string ThousandRobots() {
  std::string yaml = "time_step: 0.001\nduration: 10000\nlog_rate: 1000\nrobots:\n";
  for (int i = 0; i < 1000; ++i)
    yaml += "  - {name: r" + std::to_string(i) + ", pose: [" + std::to_string(i) + ", 0, 0]}\n";
  return yaml;
}

TEST_F(HostileInput, AnOutputBeyondTheBudgetNeedsAllowLargeAndNothingIsWritten) {
  const std::string world = Write("thousand.yaml", ThousandRobots());
  const std::string estimate = "a large output: an estimated 1.14 TiB (log.csv 10000002 rows x 5001 columns x 25 B";
  ExpectOneLineError(Within("check " + world), world + ": " + estimate);
  ExpectOneLineError(Within("check " + world), "pass --allow-large");
  const fs::path out = dir_ / "out";
  const Result run = Within("run " + world + " --quiet --out " + out.string());
  ExpectOneLineError(run, world + ": " + estimate);
  ExpectOneLineError(Within("run " + world + " --quiet --mcap --render --out " + out.string()), ", --render ");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir_ / ".out.lock"));
  // Allowed, `check` says how large (and the estimate is always in its line).
  const Result allowed = Within("check " + world + " --allow-large");
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
  EXPECT_NE(allowed.output.find("note: " + world + ": a large output (--allow-large): an estimated 1.14 TiB"),
            std::string::npos)
      << allowed.output;
  const Result small = Within("check " + World("default_kinematic.yaml"));
  EXPECT_EQ(small.exit_code, 0) << small.output;
  EXPECT_NE(small.output.find("; writes an estimated "), std::string::npos) << small.output;
}

TEST_F(HostileInput, ASweepBeyondTheBudgetNeedsAllowLarge) {
  // Two runs of 9,000,000 steps logged at 1 kHz: each log about 5 GiB, kept with --keep-logs.
  const std::string sweep = Write("logged.yaml", "base: " + World("default_kinematic.yaml") +
                                                     "\nrepetitions: 2\nset: {duration: 9000, log_rate: 1000}\n");
  const fs::path out = dir_ / "sweep";
  ExpectOneLineError(Within("sweep " + sweep + " --keep-logs --quiet --out " + out.string()),
                     sweep + ": a large output: an estimated ");
  ExpectOneLineError(Within("sweep " + sweep + " --keep-logs --dry-run"), "for 2 runs with their logs (--keep-logs)");
  EXPECT_FALSE(fs::exists(out));
  // Without the logs a run writes its record only.
  const Result dry = Within("sweep " + sweep + " --dry-run");
  EXPECT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_NE(dry.output.find("; writes an estimated "), std::string::npos) << dry.output;
  const Result allowed = Within("sweep " + sweep + " --keep-logs --dry-run --allow-large");
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
  EXPECT_NE(allowed.output.find("a large output (--allow-large): an estimated "), std::string::npos) << allowed.output;
}

// A link planted at the lock's name (PARENT/.DIR.lock) is not followed: a
// run as root would otherwise create the file it points to.
TEST_F(HostileInput, APlantedLinkAtTheLockIsRefused) {
  const fs::path target = dir_ / "victim";
  fs::create_symlink(target, dir_ / ".out.lock");
  const Result run = Within("run " + World("default_kinematic.yaml") + " --quiet --duration 0.1 --out " +
                            (dir_ / "out").string());
  ExpectOneLineError(run, (dir_ / ".out.lock").string() + ": is a symbolic link; refusing to write through it");
  EXPECT_FALSE(fs::exists(target));
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

// A run folder from someone else without world.yaml: the world file its
// summary.json names is not read when it lies outside the run folder and the
// folders the user allowed (a warning names it; the robots are drawn from the
// log), and is read when the user allowed its folder.
TEST_F(HostileInput, ARunFolderNamesNoWorldFileOutsideTheAllowedFolders) {
  const fs::path run = dir_ / "run", other = dir_ / "other";
  const Result made = Within("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --out " + run.string());
  ASSERT_EQ(made.exit_code, 0) << made.output;
  fs::remove(run / "world.yaml");
  fs::create_directories(other);
  const fs::path secret = other / "s2.yaml", world = other / "w.yaml";
  std::ofstream(secret) << "# not a world\nduration: hunter2-secret\n";
  fs::copy_file(World("default_kinematic.yaml"), world);
  nlohmann::json summary = nlohmann::json::parse(Slurp(run / "summary.json"));
  for (const fs::path& named : {secret, world}) {
    SCOPED_TRACE(named.string());
    summary["world_path"] = named.string();
    summary["world"] = named.string();
    std::ofstream(run / "summary.json") << summary.dump();
    for (const std::string& command :
         {"export " + run.string() + " --mcap", "render " + run.string() + " --no-video --no-plots --width 64 --height 48"}) {
      SCOPED_TRACE(command);
      const Result r = Within(command + " --quiet");
      EXPECT_EQ(r.exit_code, 0) << r.output;
      EXPECT_EQ(r.output.find("hunter2"), std::string::npos) << r.output;
      // The first line (under LeakSanitizer, its list of suppressions follows).
      EXPECT_EQ(r.output.substr(0, r.output.find('\n') + 1), "formation: warning: " + run.string() +
                              " has no world.yaml (and --world was not given; " + (run / "summary.json").string() +
                              " names the world file '" + named.string() +
                              "', outside the run folder and the folders allowed (--allow-folder): not read): " +
                              (command[0] == 'e' ? "exporting" : "drawing") +
                              " the robots from the log only, without desired positions, sensors or roles\n");
    }
  }
  // Allowed by the user: read.
  const Result allowed = Within("export " + run.string() + " --mcap --quiet --allow-folder " + other.string());
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
  EXPECT_EQ(allowed.output, "");
  summary["world_path"] = secret.string();
  std::ofstream(run / "summary.json") << summary.dump();
  ExpectOneLineError(Within("export " + run.string() + " --mcap --allow-folder " + other.string()),
                     secret.string() + ":2: duration: expected a number");
}

// A run folder from someone else whose summary.json, log.csv,
// log.schema.json or world.yaml is a symbolic link (to a file elsewhere) is
// a one-line error naming the link, for `render` and `export`; nothing is read
// through it. A world file the user names with --world may be a link.
TEST_F(HostileInput, LinksInARunFolderAreNotReadThrough) {
  const fs::path run = dir_ / "run", other = dir_ / "other";
  const Result made = Within("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --out " + run.string());
  ASSERT_EQ(made.exit_code, 0) << made.output;
  fs::create_directories(other);
  const std::map<std::string, std::string> what = {{"summary.json", "run summary"},
                                                   {"log.csv", "log"},
                                                   {"log.schema.json", "table schema"},
                                                   {"world.yaml", "world file"}};
  for (const auto& [name, kind] : what) {
    SCOPED_TRACE(name);
    // The link leads to the file as it was: read through, it would do.
    const fs::path target = other / name;
    fs::rename(run / name, target);
    fs::create_symlink(target, run / name);
    for (const std::string& command : {"export " + run.string() + " --mcap", "render " + run.string() + " --no-video --no-plots"}) {
      SCOPED_TRACE(command);
      ExpectOneLineError(Within(command), (run / name).string() + ": cannot open the " + kind +
                                              " (it is a symbolic link; refusing to read through it)");
    }
    fs::remove(run / name);
    fs::rename(target, run / name);
  }
  // The user's own world file, named on the command line, through a link.
  fs::create_symlink(World("default_kinematic.yaml"), other / "mine.yaml");
  fs::remove(run / "world.yaml");
  const Result given =
      Within("export " + run.string() + " --mcap --quiet --world " + (other / "mine.yaml").string());
  EXPECT_EQ(given.exit_code, 0) << given.output;
  EXPECT_EQ(given.output, "");
}

// A run folder from someone else: `render` and `export` answer a log whose
// times no run writes (far beyond a run's length, not a number, going
// backwards) and a malformed summary.json with one line naming the file and
// line, at once; the folder is left as it was, with nothing beside it.
TEST_F(HostileInput, HostileRunFoldersAreOneLineErrorsAtOnceAndChangeNothing) {
  const fs::path run = dir_ / "run";
  const Result made = Within("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --mcap --out " + run.string());
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const std::string log = Slurp(run / "log.csv"), summary = Slurp(run / "summary.json");
  // The log with the time on a line replaced (the last: where a huge time
  // goes unnoticed as going backwards).
  const int last = static_cast<int>(std::count(log.begin(), log.end(), '\n'));
  auto with_time = [&](int line, const std::string& t) {
    std::string text = log;
    std::size_t at = 0;
    for (int k = 1; k < line; ++k) at = text.find('\n', at) + 1;
    return text.replace(at, text.find(',', at) - at, t);
  };
  const std::string at_last = "log.csv:" + std::to_string(last) + ": ";
  struct Case {
    std::string file, contents, error;
  };
  const std::vector<Case> cases = {
      {"log.csv", with_time(last, "1e308"), at_last + "t: expected a time from 0 to 1e6 s, found '1e308'"},
      {"log.csv", with_time(last, "nan"), at_last + "t: expected a time from 0 to 1e6 s, found 'nan'"},
      {"log.csv", with_time(2, "nan"), "log.csv:2: t: expected a time from 0 to 1e6 s, found 'nan'"},
      {"log.csv", with_time(4, "0"), "log.csv:4: t goes backwards"},
      {"summary.json", "{\"world\": ", "summary.json: not JSON ("},
      {"summary.json", "{\"world\": 7}", "summary.json: world: expected a string"},
      {"summary.json", "[]", "summary.json: expected a run summary, a JSON object"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file + ": " + c.error);
    std::ofstream(run / c.file, std::ios::binary) << c.contents;
    std::map<std::string, std::string> before;
    for (const auto& e : fs::directory_iterator(run)) before[e.path().filename().string()] = Slurp(e.path());
    for (const std::string& command : {"export " + run.string() + " --mcap", "render " + run.string() + " --no-video --no-plots"}) {
      SCOPED_TRACE(command);
      const auto start = std::chrono::steady_clock::now();
      const Result r = Within(command);
      EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
      ExpectOneLineError(r, (run / c.error).string());
      std::map<std::string, std::string> after;
      for (const auto& e : fs::directory_iterator(run)) after[e.path().filename().string()] = Slurp(e.path());
      EXPECT_TRUE(after == before) << after.size() << " files";
      std::set<std::string> beside;
      for (const auto& e : fs::directory_iterator(dir_)) beside.insert(e.path().filename().string());
      EXPECT_EQ(beside, (std::set<std::string>{"run"}));
    }
    std::ofstream(run / "log.csv", std::ios::binary) << log;
    std::ofstream(run / "summary.json", std::ios::binary) << summary;
  }
}

// `render` of a finished run is held to the output budget as `run --render`
// is: a run folder from someone else sets the pictures' size and number
// (its world's `render:`) and the video's length (its log's last time), and
// cannot make `render` draw for hours or fill the disk.
TEST_F(HostileInput, RenderOfAHostileRunFolderIsHeldToTheOutputBudget) {
  const fs::path run = dir_ / "run";
  ASSERT_EQ(Within("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --out " + run.string()).exit_code,
            0);
  const std::string log = Slurp(run / "log.csv"), world = Slurp(run / "world.yaml");
  std::set<std::string> before;
  for (const auto& e : fs::directory_iterator(run)) before.insert(e.path().filename().string());
  auto render_is_refused = [&](const std::string& flags) {
    const auto start = std::chrono::steady_clock::now();
    const Result r = Within("render " + run.string() + " --no-plots" + flags);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 10.0);
    ExpectOneLineError(r, run.string() + ": a large output: an estimated ");
    ExpectOneLineError(r, "or pass --allow-large to write it anyway");
    std::set<std::string> after;
    for (const auto& e : fs::directory_iterator(run)) after.insert(e.path().filename().string());
    EXPECT_EQ(after, before);
  };
  // Huge pictures, many of them, and a slow-motion video, from the world's `render:`.
  std::string snapshots;
  for (int k = 0; k < 500; ++k) snapshots += (k ? ", " : "") + std::to_string(k * 0.002);
  std::ofstream(run / "world.yaml") << world << "render:\n  width: 8192\n  height: 8192\n  fps: 240\n  speed: 0.001\n"
                                    << "  snapshots: [" << snapshots << "]\n";
  render_is_refused("");
  std::ofstream(run / "world.yaml") << world;
  // A last time far beyond the run's (monotonic, finite, within the log's
  // range): a video of a million frames from a log of a hundred rows.
  std::string far = log;
  const std::size_t last = far.rfind('\n', far.size() - 2) + 1;
  far.replace(last, far.find(',', last) - last, "33333");
  std::ofstream(run / "log.csv", std::ios::binary) << far;
  render_is_refused(" --no-snapshots");
  // The user may still ask for it (here without the video, so that it is quick).
  const Result allowed = Within("render " + run.string() + " --no-plots --no-video --allow-large --quiet");
  EXPECT_EQ(allowed.exit_code, 0) << allowed.output;
}

// While another process holds a run folder (a run writing it), `render` and
// `export` of it are refused with the busy message and touch nothing.
TEST_F(FormationCli, ALockedRunFolderIsBusyForRenderAndExport) {
  const fs::path run = dir_ / "run";
  ASSERT_EQ(RunCli("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --out " + run.string()).exit_code, 0);
  std::set<std::string> before;
  for (const auto& e : fs::directory_iterator(run)) before.insert(e.path().filename().string());
  const formation::RunFolderLock held(run.string());
  for (const std::string& command : {"export " + run.string() + " --mcap", "render " + run.string() + " --no-video --no-plots",
                                     "export " + run.string() + " --mcap --out " + (dir_ / "elsewhere").string()}) {
    const Result r = RunCli(command);
    EXPECT_EQ(r.exit_code, 1) << command << ": " << r.output;
    EXPECT_EQ(r.output, "formation: error: " + run.string() +
                            ": another formation process is writing this folder; wait for it to finish, or choose "
                            "another --out\n")
        << command;
  }
  std::set<std::string> after;
  for (const auto& e : fs::directory_iterator(run)) after.insert(e.path().filename().string());
  EXPECT_EQ(after, before);
  EXPECT_FALSE(fs::exists(dir_ / "elsewhere"));
}

TEST_F(FormationCli, MissingWorldAndBadOptionsAreErrors) {
  const Result missing = RunCli("run " + (dir_ / "nope.yaml").string() + " --out " + (dir_ / "o").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("nope.yaml"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "o" / "log.csv"));
  EXPECT_NE(RunCli("run " + World("default_kinematic.yaml") + " --out " + (dir_ / "o").string() + " --duration -1").exit_code, 0);
  EXPECT_NE(RunCli("run " + World("default_kinematic.yaml")).exit_code, 0);  // --out is required
  EXPECT_NE(RunCli("fly").exit_code, 0);
}

}  // namespace

namespace {

TEST_F(FormationCli, ReproduceWithABadRegionSweepStopsBeforeAnyRun) {
  const fs::path regions = dir_ / "regions";
  fs::create_directories(regions);
  std::ofstream(regions / "sim1.yaml") << "base: " << FORMATION_SOURCE_DIR << "/worlds/paper/sim1_first_order.yaml\n"
                                       << "axes:\n  - {name: dl, path: 'robots[name=follower].place.l', values: [200]}\n";
  const fs::path report = dir_ / "REPRODUCTION.md";
  const Result r = RunCli("reproduce --quiet --worlds " + std::string(FORMATION_SOURCE_DIR) + "/worlds/paper --regions " +
                          regions.string() + " --out " + (dir_ / "runs").string() + " --report " + report.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find((regions / "sim1.yaml").string() + ": a region sweep has the grid axes law, dt, dl and dpsi"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(report));
  EXPECT_FALSE(fs::exists(dir_ / "runs"));  // nothing ran
}

TEST_F(FormationCli, ReproduceRegeneratesTheCommittedReport) {
  const fs::path report = dir_ / "REPRODUCTION.md";
  const Result r = RunCli("reproduce --quiet --worlds " + std::string(FORMATION_SOURCE_DIR) + "/worlds/paper --out " +
                          (dir_ / "runs").string() + " --report " + report.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Every law at the world's own step and at a tenth of it, the baselines too.
  for (const char* run : {"sim1_published", "sim1_published_dt1e-4", "sim1_lyapunov", "sim1_desai", "sim2_published",
                          "sim2_published_dt1e-5", "sim2_mapped", "sim2_mapped_dt1e-5", "sim2_mapped_dt1e-3",
                          "sim2_desai", "sim3_published", "sim3_mapped", "sim3_mapped_dt1e-5", "sim3_desai",
                          "graph_square4", "graph_square4_dt1e-4"}) {
    EXPECT_TRUE(fs::exists(dir_ / "runs" / run / "log.csv")) << run;
    EXPECT_TRUE(fs::exists(dir_ / "runs" / run / "summary.json")) << run;
  }
  const nlohmann::json fine = nlohmann::json::parse(Slurp(dir_ / "runs" / "sim2_mapped_dt1e-5" / "summary.json"));
  EXPECT_DOUBLE_EQ(fine["time_step"].get<double>(), 1e-5);
  // The committed report is this command's output (only the runs' folder differs).
  auto without_paths = [](std::string text) {
    std::stringstream in(text);
    std::string line, out;
    while (std::getline(in, line))
      if (line.find("summary.json` (the figures' data)") == std::string::npos) out += line + "\n";
    return out;
  };
  const std::string generated = Slurp(report);
  EXPECT_NE(generated.find("| claim | variant | criterion | measured (at the converged step) | verdict | converged at dt |"),
            std::string::npos);
  EXPECT_NE(generated.find("| errors -> 0 | published |"), std::string::npos);
  EXPECT_NE(generated.find("| desai (oracle) |"), std::string::npos);
  EXPECT_NE(generated.find("| distance_gradient "), std::string::npos);
  // The regions of attraction: their sweeps' folders and a figure per simulation beside the report.
  EXPECT_NE(generated.find("| simulation | law | dl range (dpsi = 0) |"), std::string::npos);
  for (const char* sim : {"sim1", "sim2", "sim3"}) {
    EXPECT_TRUE(fs::exists(dir_ / "runs" / "regions" / sim / "results.csv")) << sim;
    const fs::path figure = dir_ / "docs" / "reproduction" / (std::string("regions_") + sim + ".png");
    EXPECT_GT(fs::exists(figure) ? fs::file_size(figure) : 0u, 10000u) << figure;
  }
  EXPECT_EQ(without_paths(generated), without_paths(Slurp(fs::path(FORMATION_SOURCE_DIR) / "REPRODUCTION.md")))
      << "REPRODUCTION.md is stale: run `build/cli/formation reproduce`";
}

}  // namespace

namespace {

TEST_F(FormationCli, RunWithRenderLeavesPicturesVideoAndPlots) {
  const fs::path out = dir_ / "out";
  const Result r = RunCli("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --render --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* file : {"snapshot_final.png", "snapshot_chase_final.png", "video.mp4", "plots/formation_errors.png"})
    EXPECT_GT(fs::exists(out / file) ? fs::file_size(out / file) : 0u, 1000u) << file;
}

}  // namespace

namespace {

TEST_F(FormationCli, TheWorldFilesRenderSettingsApplyUnderTheFlags) {
  const fs::path world = dir_ / "world.yaml";
  std::ofstream(world) << Slurp(World("default_kinematic.yaml"))
                       << "render: {width: 320, height: 240, video: false, plots: false, snapshots: [1]}\n";
  const fs::path out = dir_ / "out";
  ASSERT_EQ(RunCli("run " + world.string() + " --quiet --duration 2 --render --out " + out.string()).exit_code, 0);
  EXPECT_TRUE(fs::exists(out / "snapshot_t1.png"));
  EXPECT_FALSE(fs::exists(out / "video.mp4"));
  // PNG header: width and height, big-endian, at bytes 16-23.
  auto size_of = [&](const fs::path& png) {
    const std::string bytes = Slurp(png);
    auto be32 = [&](std::size_t at) {
      return (static_cast<unsigned>(static_cast<unsigned char>(bytes[at])) << 24) |
             (static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 1])) << 16) |
             (static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 2])) << 8) |
             static_cast<unsigned>(static_cast<unsigned char>(bytes[at + 3]));
    };
    return std::pair{be32(16), be32(20)};
  };
  EXPECT_EQ(size_of(out / "snapshot_final.png"), (std::pair{320u, 240u}));
  // A flag on the command line wins over the world file.
  ASSERT_EQ(RunCli("render " + out.string() + " --quiet --width 400 --no-video --no-plots").exit_code, 0);
  EXPECT_EQ(size_of(out / "snapshot_final.png"), (std::pair{400u, 240u}));
  // A bad value is rejected where it is written.
  std::ofstream(world) << Slurp(World("default_kinematic.yaml")) << "render: {camera: drone}\n";
  const Result bad = RunCli("check " + world.string());
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("render.camera"), std::string::npos) << bad.output;
}

}  // namespace

// What a user can trust: settling, divergence, sensing, the effective world,
// provenance, exit codes, seeds and names.
namespace {

// A CSV's rows, each split at commas (the log never quotes), empty cells kept.
std::vector<std::vector<std::string>> CsvRows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    for (std::size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1)
      cells.push_back(line.substr(start, comma - start));
    cells.push_back(line.substr(start));
    rows.push_back(cells);
  }
  return rows;
}

std::size_t Column(const std::vector<std::string>& header, const std::string& name) {
  return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
}

// The paper's second-order law as printed, 390 units behind a leader at 20
// units/s, desired (400, pi), d = 20, 1 ms step: it diverges to infinity.
constexpr const char* kDiverging = R"(engine: kinematic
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
)";

// Two robots, the follower's sensor configured by `sensor`.
std::string TwoRobots(const std::string& sensor, double duration = 2.0) {
  return "duration: " + std::to_string(duration) +
         "\nrobots:\n  - name: r1\n    pose: [0, 0, 0]\n    trajectory: {type: constant, v: 0.1}\n"
         "  - name: r2\n    pose: [-0.5, 0, 0]\n    d: 0.05\n    sensor: " +
         sensor +
         "\nformation:\n  - follower: r2\n    leader: r1\n    desired: {l: 0.5, psi: pi}\n"
         "    controller: {type: first_order}\n";
}

TEST_F(FormationCli, DefaultRunIsOnBulletAndItsLinksSettleAboveTheSensorsNoise) {
  const fs::path out = dir_ / "out";
  const Result r = RunCli("run " + World("default.yaml") + " --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "summary.json"));
  EXPECT_EQ(summary["engine"], "bullet");
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_NE(r.output.find("r2 (l-psi, first_order/lyapunov): settled at "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("r3 (l-l, first_order/lyapunov): settled at "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("not settled"), std::string::npos) << r.output;
  for (const auto& link : summary["links"]) {
    ASSERT_TRUE(link["settling_time"].is_number()) << link.dump();
    EXPECT_LT(link["settling_time"].get<double>(), 40.0);
    // The default tolerance is the sensor's resolution: 3 x 5 mm of range
    // noise; 3 x |(5, 10) mrad| of bearing and heading noise for psi.
    for (const auto& [q, e] : link["errors"].items())
      EXPECT_NEAR(e["tolerance"].get<double>(), q == "psi" ? 3 * std::hypot(0.005, 0.01) : 0.015, 1e-12) << q;
  }
}

TEST_F(FormationCli, ALinkThatHasNotSettledIsNullAndSaysSo) {
  const fs::path out = dir_ / "out";
  const Result r = RunCli("run " + World("default_kinematic.yaml") + " --duration 1 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "summary.json"));
  const auto& link = summary["links"][0];
  EXPECT_TRUE(link["settling_time"].is_null()) << link.dump();
  EXPECT_FALSE(link["settled"].get<bool>());
  bool outside = false;
  for (const auto& [q, e] : link["errors"].items())
    if (e["settling_time"].is_null()) {
      outside = true;
      EXPECT_GT(std::abs(e["final"].get<double>()), e["band"].get<double>()) << q;
    }
  EXPECT_TRUE(outside);
  EXPECT_NE(r.output.find("r2 (l-psi, first_order/lyapunov): not settled (error "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" at the end, outside the "), std::string::npos) << r.output;
}

// The console says each switch with its cause; the summary and the log's
// last row say the same.
TEST_F(FormationCli, RunPrintsEachSwitchWithItsCause) {
  const fs::path out = dir_ / "out";
  const Result r = RunCli("run " + World("paper/sim3_leader_obstacle.yaml") + " --duration 38 --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\n    4.331 s: to leader_obstacle (trigger_range: obstacle seen at 410 <= trigger 410)\n"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("\n    37.181 s: to leader_follower (infeasible_target: leader-obstacle distance 800.801 > "
                          "l13 + l23 = 800 (margin 0.8))\n"),
            std::string::npos)
      << r.output;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "summary.json"));
  EXPECT_EQ(summary["links"][0]["switches"][1]["cause"], "infeasible_target");
  const std::string log = Slurp(out / "log.csv");
  const std::string last = log.substr(log.rfind('\n', log.size() - 2) + 1);
  EXPECT_NE(last.find(",leader_follower,infeasible_target,"), std::string::npos) << last;
}

TEST_F(FormationCli, ADivergingRunStopsWithItsStatusAndExitCode) {
  const fs::path world = dir_ / "diverging.yaml", out = dir_ / "out";
  std::ofstream(world) << kDiverging;
  const Result r = RunCli("run " + world.string() + " --out " + out.string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find(world.string() + ": diverged at t = "), std::string::npos) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "summary.json"));
  EXPECT_EQ(summary["status"], "diverged");
  EXPECT_LT(summary["stopped_at"].get<double>(), 60.0);
  EXPECT_NE(summary["detail"].get<std::string>().find("f: "), std::string::npos);
  EXPECT_TRUE(summary["links"][0]["settling_time"].is_null());
  // The last row is the tick that stopped the run; no row holds a
  // non-finite number without a status beside it that says so.
  const auto rows = CsvRows(Slurp(out / "log.csv"));
  const std::size_t status = Column(rows[0], "f.status");
  ASSERT_LT(status, rows[0].size());
  EXPECT_DOUBLE_EQ(std::stod(rows.back()[0]), summary["stopped_at"].get<double>());
  EXPECT_EQ(rows.back()[status], "non_finite");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    bool non_finite = false;
    for (const std::string& cell : rows[i]) non_finite |= cell == "nan" || cell == "inf" || cell == "-inf";
    if (non_finite) {
      EXPECT_EQ(rows[i][status], "non_finite") << "row " << i;
    }
  }
  // Quiet, the line goes to stderr, and the exit code stays.
  const Result quiet = RunCli("run " + world.string() + " --quiet --out " + (dir_ / "q").string());
  EXPECT_EQ(quiet.exit_code, 3);
  EXPECT_NE(quiet.output.find("diverged at t = "), std::string::npos) << quiet.output;
}

TEST_F(FormationCli, ASensorThatNeverDeliversEndsAsNeverSensed) {
  // Every sample lost, the leader out of range throughout (a latency longer
  // than the run is an error of the world file).
  for (const char* sensor : {"{dropout: 1}", "{range_max: 0.2}"}) {
    SCOPED_TRACE(sensor);
    const fs::path world = dir_ / "blind.yaml", out = dir_ / "out";
    std::ofstream(world) << TwoRobots(sensor);
    // What can be known before running, check says (the range depends on the motion).
    const Result check = RunCli("check " + world.string());
    EXPECT_EQ(check.exit_code, 0) << check.output;
    const bool foreseen = std::string(sensor).find("range_max") == std::string::npos;
    EXPECT_EQ(check.output.find("formation: warning: " + world.string() + ":") != std::string::npos, foreseen)
        << check.output;
    EXPECT_EQ(check.output.find("never_sensed") != std::string::npos, foreseen) << check.output;
    const Result r = RunCli("run " + world.string() + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 4) << r.output;
    const nlohmann::json summary = nlohmann::json::parse(Slurp(out / "summary.json"));
    EXPECT_EQ(summary["status"], "never_sensed");
    EXPECT_FALSE(summary["links"][0]["sensed"].get<bool>());
    // Every row says there was no sample, and no measured value is made up.
    const auto rows = CsvRows(Slurp(out / "log.csv"));
    ASSERT_EQ(rows.size(), 202u);  // header + 0, 0.01, ..., 2
    for (std::size_t i = 1; i < rows.size(); ++i) {
      EXPECT_EQ(rows[i][Column(rows[0], "r2.status")], "hold_no_sample") << i;
      for (const char* measured : {"r2.l", "r2.psi", "r2.l_err", "r2.psi_err", "r2.l_rate", "r2.psi_rate"})
        EXPECT_EQ(rows[i][Column(rows[0], measured)], "") << measured << " row " << i;
      EXPECT_NE(rows[i][Column(rows[0], "r2.l_err_true")], "");
    }
  }
}

TEST_F(FormationCli, TheRunsWorldFileRepeatsTheRunFromAnotherFolder) {
  // From the source folder with a relative path, with overrides.
  const fs::path a = dir_ / "a", b = dir_ / "b";
  const Result first = RunCliIn(FORMATION_SOURCE_DIR, "run worlds/default_kinematic.yaml --quiet --seed 3 --duration 5 "
                                                      "--out " + a.string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const std::string world = Slurp(a / "world.yaml");
  EXPECT_NE(world.find("\nseed: 3\n"), std::string::npos) << world;
  EXPECT_NE(world.find("\nduration: 5\n"), std::string::npos) << world;
  const Result again = RunCliIn(dir_.string(), "run a/world.yaml --quiet --out " + b.string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(Slurp(a / "log.csv"), Slurp(b / "log.csv"));
}

TEST_F(FormationCli, ABulletWorldWithRelativePathsRepeatsFromAnotherFolder) {
  // A URDF beside the world, its meshes' package found through a relative package_path.
  const fs::path w = dir_ / "w";
  fs::create_directories(w / "robots");
  fs::copy_file(fs::path(FORMATION_SOURCE_DIR) / "robots/turtlebot3/urdf/turtlebot3_burger.urdf",
                w / "robots" / "burger.urdf");
  fs::create_directory_symlink(fs::path(FORMATION_SOURCE_DIR) / "robots/turtlebot3", w / "tb3");
  std::ofstream(w / "world.yaml") << "engine: bullet\ncontrol_rate: 100\nduration: 2\nlog_rate: 50\n"
                                     "package_path: [turtlebot3_description=tb3]\n"
                                     "robots:\n"
                                     "  - {name: r1, urdf: robots/burger.urdf, drive: {wheel_effort: 1.4}, pose: [0, 0, 0],\n"
                                     "     trajectory: {type: constant, v: 0.1}}\n"
                                     "  - {name: r2, urdf: robots/burger.urdf, drive: {wheel_effort: 1.4}, pose: [-0.6, 0.1, 0],\n"
                                     "     d: 0.05, sensor: {rate: 30, noise: {range: 0.005}}}\n"
                                     "formation:\n"
                                     "  - {follower: r2, leader: r1, desired: {l: 0.5, psi: pi}, controller: {type: first_order}}\n";
  const Result first = RunCliIn(w.string(), "run world.yaml --quiet --out " + (dir_ / "a").string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const std::string effective = Slurp(dir_ / "a" / "world.yaml");
  EXPECT_NE(effective.find("urdf: " + (w / "robots" / "burger.urdf").string()), std::string::npos) << effective;
  EXPECT_NE(effective.find("turtlebot3_description=" + (w / "tb3").string()), std::string::npos) << effective;
  // It reads the world's folder, which the user allows when repeating it from elsewhere.
  EXPECT_NE(effective.find("(given --allow-folder " + fs::canonical(w).string() + ")"), std::string::npos) << effective;
  const Result refused = RunCliIn("/", "run " + (dir_ / "a" / "world.yaml").string() + " --quiet --out " +
                                           (dir_ / "b").string());
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  const Result again = RunCliIn("/", "run " + (dir_ / "a" / "world.yaml").string() + " --quiet --out " +
                                         (dir_ / "b").string() + " --allow-folder " + w.string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(Slurp(dir_ / "a" / "log.csv"), Slurp(dir_ / "b" / "log.csv"));
}

TEST_F(FormationCli, VersionAndSummaryNameTheBuild) {
  const Result v = RunCli("--version");
  ASSERT_EQ(v.exit_code, 0) << v.output;
  EXPECT_EQ(v.output.rfind("formation 0.1.0 (commit ", 0), 0u) << v.output;
  ASSERT_EQ(RunCli("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --out " + (dir_ / "o").string())
                .exit_code,
            0);
  const nlohmann::json build = nlohmann::json::parse(Slurp(dir_ / "o" / "summary.json"))["build"];
  EXPECT_EQ(build["version"], "0.1.0");
  EXPECT_FALSE(build["build_type"].get<std::string>().empty());
  EXPECT_TRUE(build["dirty"].is_boolean());
  EXPECT_NE(v.output.find(build["commit"].get<std::string>()), std::string::npos);
  // The commit is the source tree's, where it is a git checkout.
  std::string head;
  if (std::FILE* git = popen(("git -C '" + std::string(FORMATION_SOURCE_DIR) + "' rev-parse HEAD 2>/dev/null").c_str(), "r")) {
    char buffer[128];
    while (std::fgets(buffer, sizeof buffer, git)) head += buffer;
    pclose(git);
  }
  if (!head.empty() && head.back() == '\n') head.pop_back();
  if (head.size() == 40) {
    EXPECT_EQ(build["commit"], head);
  }
}

TEST_F(FormationCli, EveryCommandFollowsOneExitCodeTable) {
  const fs::path bad = dir_ / "bad.yaml", diverging = dir_ / "diverging.yaml", blind = dir_ / "blind.yaml";
  std::ofstream(bad) << "duration: 1\nrobots: 3\n";
  std::ofstream(diverging) << kDiverging;
  std::ofstream(blind) << TwoRobots("{dropout: 1}");
  const std::string out = " --quiet --out " + (dir_ / "o").string();
  const std::string ok = World("default_kinematic.yaml");
  struct Case {
    std::string args;
    int code;
    std::string said;
  };
  const std::vector<Case> cases = {
      {"run " + ok + " --duration 1" + out, 0, ""},
      {"check " + ok, 0, "ok"},
      {"", 2, "formation: error: "},
      {"fly", 2, "formation: error: unknown command 'fly' (commands: run, render, export, check, reproduce, sweep)"},
      {"run " + ok, 2, "formation: error: --out is required"},
      {"run" + out, 2, "formation: error: world is required"},
      {"run " + ok + " --bogus" + out, 2, "formation: error: "},
      {"run " + ok + " --seed -1" + out, 2, "--seed -1: expected a whole number from 0 to 18446744073709551615"},
      {"run " + ok + " --seed 18446744073709551616" + out, 2, "--seed 18446744073709551616: expected a whole number"},
      {"run " + ok + " --seed 1e3" + out, 2, "--seed 1e3: expected a whole number"},
      {"run " + ok + " --duration -1" + out, 2, "--duration -1: expected a finite value > 0"},
      {"run " + ok + " --duration abc" + out, 2, "formation: error: "},
      {"render " + (dir_ / "o").string() + " --width 5", 2, "formation: error: "},
      {"sweep x.yaml --jobs -1 --out o", 2, "formation: error: "},
      {"sweep --out o", 2, "formation: error: name a sweep file"},
      {"run " + bad.string() + out, 1, "formation: error: " + bad.string() + ":2: robots: expected a list"},
      {"run " + (dir_ / "nope.yaml").string() + out, 1, "nope.yaml: cannot open the world file"},
      {"check " + bad.string(), 1, "formation: error: " + bad.string() + ":2:"},
      {"render " + (dir_ / "empty").string(), 1, "formation: error: "},
      {"run " + diverging.string() + out, 3, "diverged at t = "},
      {"run " + blind.string() + out, 4, "never sensed: no usable sample of the leaders ever reached the law of r2"},
  };
  for (const Case& c : cases) {
    const Result r = RunCli(c.args);
    EXPECT_EQ(r.exit_code, c.code) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.said), std::string::npos) << c.args << "\n" << r.output;
    if (c.code == 1 || c.code == 2) {
      EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    }
  }
}

TEST_F(FormationCli, SeedsSurviveEveryJsonReader) {
  // 2^64 - 1 is not a double: as a JSON number, jq or JavaScript would read 18446744073709551616.
  const Result r = RunCli("run " + World("default_kinematic.yaml") + " --quiet --duration 1 --seed 18446744073709551615 "
                          "--out " + (dir_ / "o").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json summary = nlohmann::json::parse(Slurp(dir_ / "o" / "summary.json"));
  ASSERT_TRUE(summary["seed"].is_string());
  EXPECT_EQ(summary["seed"], "18446744073709551615");
  EXPECT_NE(Slurp(dir_ / "o" / "world.yaml").find("\nseed: 18446744073709551615\n"), std::string::npos);
}

TEST_F(FormationCli, RobotNamesAreCheckedWhereTheyAreWritten) {
  const fs::path world = dir_ / "names.yaml";
  std::ofstream(world) << "duration: 1\nrobots:\n  - name: r1\n    pose: [0, 0, 0]\n  - name: r,1\n    pose: [1, 0, 0]\n";
  const Result r = RunCli("check " + world.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(world.string() + ":5: robot name 'r,1' is not a valid name: use 1 to 64 letters, digits, "
                                           "'_' or '-'"),
            std::string::npos)
      << r.output;
  for (const char* name : {"r.1", "r 1", "\"\\u00e9\""}) {
    std::ofstream(world) << "duration: 1\nrobots:\n  - name: " << name << "\n    pose: [0, 0, 0]\n";
    EXPECT_EQ(RunCli("check " + world.string()).exit_code, 1) << name;
  }
  std::ofstream(world) << "duration: 1\nrobots:\n  - name: Robot_2-b\n    pose: [0, 0, 0]\n";
  EXPECT_EQ(RunCli("check " + world.string()).exit_code, 0);
}

}  // namespace

namespace {

namespace t = formation::testing;

// A world with one robot from `urdf` (a file beside it), on Bullet.
std::string BulletWorld(const std::string& urdf, const std::string& robot_keys = "") {
  return "engine: bullet\nduration: 0.2\nrobots:\n  - name: r\n    urdf: " + urdf + "\n    pose: [0, 0, 0]\n" +
         robot_keys;
}

std::string WheelsAnd(const std::string& more) {
  return t::Robot("r", t::Wheel("left", 0, 0.1, 0.04) + t::Wheel("right", 0, -0.1, 0.04, -1) + t::BallCaster(-0.08) +
                           "\n" + more);
}

// Broken descriptions `run` rejects: `check` rejects every one first, with
// the same one line (file, line, key where one applies, what to do), and
// without writing anything.
TEST_F(FormationCli, CheckLoadsEveryRobotSoWhatRunRejectsCheckRejects) {
  std::ofstream(dir_ / "deep.urdf") << "<robot name=\"d\">" + std::string(5000, ' ') + [] {
    std::string s;
    for (int i = 0; i < 5000; ++i) s += "<x>";
    return s;
  }() << "</robot>";
  std::ofstream(dir_ / "r.urdf.xacro") << "<robot name=\"x\"/>";
  struct Case {
    const char* name;
    std::string urdf;          // written to DIR/NAME.urdf unless empty
    std::string robot_keys;    // under the robot
    std::string expected;      // in the message
  };
  const std::vector<Case> cases = {
      {"no_effort", t::Robot("e", t::Wheel("left", 0, 0.1, 0.04, 1, "") + t::Wheel("right", 0, -0.1, 0.04, -1, "")), "",
       "joint 'left_joint': wheel joint has no effort limit (<limit effort=...>): set robots[0].drive.wheel_effort in "},
      {"missing_collision_mesh",
       WheelsAnd("<link name=\"shell\">" + t::Inertial(0.1) +
                 "<collision><geometry><mesh filename=\"meshes/shell.stl\"/></geometry></collision></link>"
                 "<joint name=\"s\" type=\"fixed\"><parent link=\"base\"/><child link=\"shell\"/></joint>"),
       "", "link 'shell': collision: mesh 'meshes/shell.stl' not found"},
      {"no_radius",
       t::Robot("c", "<link name=\"left_link\">" + t::Inertial(0.05) +
                         "<collision><geometry><cylinder length=\"0.02\"/></geometry></collision></link>"
                         "<joint name=\"left_joint\" type=\"continuous\"><parent link=\"base\"/>"
                         "<child link=\"left_link\"/><origin xyz=\"0 0.1 0.04\"/><axis xyz=\"0 1 0\"/></joint>" +
                         t::Wheel("right", 0, -0.1, 0.04, -1)),
       "", "link 'left_link': not a valid URDF: urdfdom: Cylinder shape must have both length and radius attributes"},
      {"cycle",
       WheelsAnd("<link name=\"a\"/><link name=\"b\"/><joint name=\"ab\" type=\"fixed\"><parent link=\"a\"/>"
                 "<child link=\"b\"/></joint><joint name=\"ba\" type=\"fixed\"><parent link=\"b\"/>"
                 "<child link=\"a\"/></joint>"),
       "", "the joints form a cycle ("},
      {"outside",
       WheelsAnd("<link name=\"shell\">" + t::Inertial(0.1) +
                 "<visual><geometry><mesh filename=\"/etc/passwd\"/></geometry></visual></link>"
                 "<joint name=\"s\" type=\"fixed\"><parent link=\"base\"/><child link=\"shell\"/></joint>"),
       "", "link 'shell': visual: mesh '/etc/passwd' is /etc/passwd, outside the folders a URDF may read from"},
      {"massless_swivel",
       WheelsAnd("<link name=\"fork\"/><joint name=\"swivel\" type=\"continuous\"><parent link=\"base\"/>"
                 "<child link=\"fork\"/><axis xyz=\"0 0 1\"/></joint>"),
       "", "link 'fork': moves on joint 'swivel'"},
      {"unknown_package",
       WheelsAnd("<link name=\"shell\">" + t::Inertial(0.1) +
                 "<collision><geometry><mesh filename=\"package://acme_description/m.stl\"/></geometry></collision>"
                 "</link><joint name=\"s\" type=\"fixed\"><parent link=\"base\"/><child link=\"shell\"/></joint>"),
       "", "package 'acme_description' not found"},
      {"bad_wheel_name", WheelsAnd(""), "    drive: {left_wheels: [left_joint], right_wheels: [rigth_joint]}\n",
       "robots[0].drive.right_wheels: no joint named 'rigth_joint'"},
      {"deep", "", "", "deep.urdf:1: elements nested more than 64 deep"},
      {"xacro", "", "", "r.urdf.xacro: this is a xacro file: expand it first with `xacro"},
      {"typo", "", "", "robots[0].urdf: no shipped robot 'turtlebot3_wafle_pi' (did you mean 'turtlebot3_waffle_pi'?)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::string urdf = std::string(c.name) + ".urdf";
    if (!c.urdf.empty()) std::ofstream(dir_ / urdf) << c.urdf;
    if (std::string(c.name) == "deep") urdf = "deep.urdf";
    if (std::string(c.name) == "xacro") urdf = "r.urdf.xacro";
    if (std::string(c.name) == "typo") urdf = "turtlebot3_wafle_pi";
    const fs::path world = dir_ / (std::string(c.name) + ".yaml");
    std::ofstream(world) << BulletWorld(urdf, c.robot_keys);
    const Result check = RunCli("check " + world.string());
    EXPECT_NE(check.exit_code, 0) << check.output;
    EXPECT_EQ(std::count(check.output.begin(), check.output.end(), '\n'), 1) << check.output;
    EXPECT_NE(check.output.find(c.expected), std::string::npos) << check.output;
    const fs::path out = dir_ / (std::string(c.name) + "_out");
    const Result run = RunCli("run " + world.string() + " --quiet --out " + out.string());
    EXPECT_NE(run.exit_code, 0);
    EXPECT_EQ(run.output, check.output);
    EXPECT_FALSE(fs::exists(out / "log.csv"));
  }
}

TEST_F(FormationCli, CheckWarnsOfAMissingVisualMeshAndPasses) {
  std::ofstream(dir_ / "r.urdf") << WheelsAnd("<link name=\"shell\">" + t::Inertial(0.1) +
                                              "<visual><geometry><mesh filename=\"meshes/shell.dae\"/></geometry>"
                                              "</visual></link><joint name=\"s\" type=\"fixed\"><parent "
                                              "link=\"base\"/><child link=\"shell\"/></joint>");
  std::ofstream(dir_ / "w.yaml") << BulletWorld("r.urdf");
  const Result check = RunCli("check " + (dir_ / "w.yaml").string());
  EXPECT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("formation: warning: " + (dir_ / "r.urdf").string() +
                              ":5: link 'shell': visual: mesh 'meshes/shell.dae' not found"),
            std::string::npos)
      << check.output;
  EXPECT_NE(check.output.find("w.yaml: ok (1 robots"), std::string::npos) << check.output;
  const Result run = RunCli("run " + (dir_ / "w.yaml").string() + " --quiet --out " + (dir_ / "out").string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "log.csv"));
}

}  // namespace

// A run's folder under faults: a killed run, two runs at once, a full disk,
// a read-only folder, an output path that is a file or another folder. Each
// leaves the complete previous result or the complete new one.
namespace {

using Files = std::map<std::string, std::string>;

// Every file of a folder, by name (none: the folder is absent).
Files Snapshot(const fs::path& dir) {
  Files files;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return files;
  for (const auto& e : fs::directory_iterator(dir)) files[e.path().filename().string()] = Slurp(e.path());
  return files;
}

// What is beside a folder that a writer left behind (temporary or set-aside folders).
std::vector<std::string> Leftovers(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    const std::string n = e.path().filename().string();
    if (n.rfind("." + dir.filename().string() + ".tmp-", 0) == 0 || n.rfind("." + dir.filename().string() + ".old-", 0) == 0)
      names.push_back(n);
  }
  return names;
}

// Starts `formation ARGS...` with its output into `log`.
pid_t Start(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* out = std::freopen(log.c_str(), "w", stdout);
    if (out) dup2(fileno(out), 2);
    std::vector<char*> argv = {const_cast<char*>(FORMATION_CLI)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(FORMATION_CLI, argv.data());
    _exit(127);
  }
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

// A tmpfs mounted for one test, unmounted at its end.
class Mount {
 public:
  Mount(const fs::path& at, const std::string& options) : at_(at) {
    fs::create_directories(at);
    ok_ = ::mount("tmpfs", at.c_str(), "tmpfs", 0, options.c_str()) == 0;
    if (!ok_) error_ = std::strerror(errno);
  }
  ~Mount() {
    if (ok_) ::umount2(at_.c_str(), MNT_DETACH);
  }
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }
  bool Remount(const std::string& options) {
    return ::mount("tmpfs", at_.c_str(), "tmpfs", MS_REMOUNT, options.c_str()) == 0;
  }

 private:
  fs::path at_;
  bool ok_ = false;
  std::string error_;
};

class RunFolderFaults : public FormationCli {
 protected:
  void SetUp() override {
    FormationCli::SetUp();
    // The default twin at a 0.1 ms step: about a second of work, long enough to be caught mid-way.
    std::string text = Slurp(World("default_kinematic.yaml"));
    text.replace(text.find("time_step: 0.001"), 16, "time_step: 0.0001");
    slow_ = (dir_ / "slow.yaml").string();
    std::ofstream(slow_) << text;
  }
  std::vector<std::string> Args(const std::string& seed, const fs::path& out) const {
    std::vector<std::string> args = {"run", slow_, "--quiet", "--seed", seed, "--out", out.string()};
    args.insert(args.end(), more_.begin(), more_.end());
    return args;
  }
  // The complete result of a seed, written elsewhere.
  Files Reference(const std::string& seed) {
    const fs::path out = dir_ / ("reference_" + seed);
    EXPECT_EQ(Wait(Start(Args(seed, out), dir_ / "reference.log")), 0) << Slurp(dir_ / "reference.log");
    return Snapshot(out);
  }
  // Kills a run of seed 2 over a run of seed 1 at fractions of its length,
  // from its start to past its end: each leaves the old result or the new one, whole.
  void KillAtFractions(std::size_t files);
  std::string slow_;
  std::vector<std::string> more_;  // more arguments of every run
};

TEST_F(RunFolderFaults, AKilledRunLeavesTheOldResultOrTheNewOneWhole) { KillAtFractions(4); }

// With --mcap the MCAP file and its layout are files of the same unit: a
// kill while they are written, or after, leaves the old run with its old
// run.mcap or the new run with its new one.
TEST_F(RunFolderFaults, AKilledRunWithMcapLeavesTheOldResultOrTheNewOneWhole) {
  more_ = {"--mcap"};
  KillAtFractions(6);
}

void RunFolderFaults::KillAtFractions(std::size_t files) {
  // The run's length, the shorter of two (a run slowed by the machine's other
  // work would put the later kills after the end).
  auto timed = [](auto&& f) {
    const auto start = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  Files old_result, new_result;
  const double seconds = std::min(timed([&] { old_result = Reference("1"); }), timed([&] { new_result = Reference("2"); }));
  ASSERT_EQ(old_result.size(), files);
  ASSERT_NE(old_result.at("log.csv"), new_result.at("log.csv"));
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Wait(Start(Args("1", out), dir_ / "old.log")), 0);
  int killed = 0;
  for (double fraction : {0.02, 0.2, 0.4, 0.6, 0.8, 0.9, 0.95, 1.0, 1.05, 1.2}) {
    const pid_t pid = Start(Args("2", out), dir_ / "killed.log");
    std::this_thread::sleep_for(std::chrono::duration<double>(fraction * seconds));
    ::kill(pid, SIGKILL);
    killed += Wait(pid) == -SIGKILL;
    const Files now = Snapshot(out);
    EXPECT_TRUE(now == old_result || now == new_result) << "killed at " << fraction << " of the run: "
                                                        << now.size() << " files";
    if (now == new_result) {
      ASSERT_EQ(Wait(Start(Args("1", out), dir_ / "old.log")), 0);  // the old one back
    }
  }
  EXPECT_GE(killed, 3);  // at least the kills before half the run's length (on a loaded machine, few more)
  // The next run completes and removes what the killed ones left beside the folder.
  ASSERT_EQ(Wait(Start(Args("2", out), dir_ / "last.log")), 0) << Slurp(dir_ / "last.log");
  EXPECT_EQ(Snapshot(out), new_result);
  EXPECT_TRUE(Leftovers(out).empty());
}

TEST_F(RunFolderFaults, TwoRunsOnOneFolderNeverMix) {
  const Files results[2] = {Reference("1"), Reference("2")};
  const fs::path out = dir_ / "out";
  int refused = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const pid_t a = Start(Args("1", out), dir_ / "a.log");
    const pid_t b = Start(Args("2", out), dir_ / "b.log");
    const int codes[2] = {Wait(a), Wait(b)};
    const std::string said[2] = {Slurp(dir_ / "a.log"), Slurp(dir_ / "b.log")};
    bool matched = false;
    for (int k = 0; k < 2; ++k) {
      ASSERT_TRUE(codes[k] == 0 || codes[k] == 1) << said[k];
      if (codes[k] == 1) {
        ++refused;
        EXPECT_NE(said[k].find("another formation process is writing this folder"), std::string::npos) << said[k];
      } else {
        matched |= Snapshot(out) == results[k];
      }
    }
    EXPECT_TRUE(codes[0] == 0 || codes[1] == 0);
    EXPECT_TRUE(matched) << "trial " << trial;
  }
  EXPECT_GT(refused, 0);  // they did run at the same time
  EXPECT_TRUE(Leftovers(out).empty());
}

TEST_F(RunFolderFaults, AFullDiskKeepsTheOldResult) {
  if (geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root";
  Mount disk(dir_ / "disk", "size=256k");
  if (!disk.ok()) GTEST_SKIP() << "cannot mount a tmpfs here: " << disk.error();
  const fs::path out = dir_ / "disk" / "out";
  const std::string world = World("default_kinematic.yaml");
  ASSERT_EQ(RunCli("run " + world + " --quiet --duration 1 --out " + out.string()).exit_code, 0);
  const Files old_result = Snapshot(out);
  const Result full = RunCli("run " + world + " --quiet --duration 40 --out " + out.string());
  EXPECT_EQ(full.exit_code, 1) << full.output;
  EXPECT_NE(full.output.find("No space left on device"), std::string::npos) << full.output;
  EXPECT_EQ(std::count(full.output.begin(), full.output.end(), '\n'), 1) << full.output;
  EXPECT_EQ(Snapshot(out), old_result);
  EXPECT_TRUE(Leftovers(out).empty());
}

TEST_F(RunFolderFaults, AReadOnlyFolderKeepsTheOldResult) {
  const fs::path parent = dir_ / "ro", out = parent / "out";
  const std::string world = World("default_kinematic.yaml");
  std::unique_ptr<Mount> mounted;
  if (geteuid() == 0) {  // root ignores permission bits: a read-only file system instead
    mounted = std::make_unique<Mount>(parent, "size=4m");
    if (!mounted->ok()) GTEST_SKIP() << "cannot mount a tmpfs here: " << mounted->error();
  }
  ASSERT_EQ(RunCli("run " + world + " --quiet --duration 1 --out " + out.string()).exit_code, 0);
  const Files old_result = Snapshot(out);
  if (mounted) {
    ASSERT_TRUE(mounted->Remount("ro"));
  }
  else fs::permissions(parent, fs::perms::owner_read | fs::perms::owner_exec);
  const Result r = RunCli("run " + world + " --quiet --duration 2 --out " + out.string());
  if (!mounted) fs::permissions(parent, fs::perms::owner_all);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(r.output.find("Read-only file system") != std::string::npos ||
              r.output.find("Permission denied") != std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_EQ(Snapshot(out), old_result);
}

TEST_F(RunFolderFaults, AnOutputPathThatIsAFileOrAnotherFolderIsLeftAlone) {
  const std::string world = World("default_kinematic.yaml");
  const fs::path file = dir_ / "notes.txt";
  std::ofstream(file) << "my notes\n";
  const Result r = RunCli("run " + world + " --quiet --duration 1 --out " + file.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(file.string() + ": exists and is not a folder"), std::string::npos) << r.output;
  EXPECT_EQ(Slurp(file), "my notes\n");
  // A folder of other files is not replaced by a run.
  const fs::path folder = dir_ / "mine";
  fs::create_directories(folder);
  std::ofstream(folder / "thesis.tex") << "\\chapter{}\n";
  const Result other = RunCli("run " + world + " --quiet --duration 1 --out " + folder.string());
  EXPECT_EQ(other.exit_code, 1) << other.output;
  EXPECT_NE(other.output.find("holds no run"), std::string::npos) << other.output;
  EXPECT_EQ(Snapshot(folder), (Files{{"thesis.tex", "\\chapter{}\n"}}));
}

}  // namespace
