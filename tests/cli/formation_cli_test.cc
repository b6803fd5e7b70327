// The `formation` program as a user meets it: help, a run's files, and bad
// input answered with one line and a non-zero exit, leaving earlier outputs whole.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "../robots/test_urdfs.h"

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// "__timeout__ ARGS" runs under a 30 s limit (exit 137 when it is reached).
Result RunCli(const std::string& args) {
  const std::string limited = "__timeout__ ";
  const std::string command = args.rfind(limited, 0) == 0
                                  ? "timeout -s KILL 30 " + std::string(FORMATION_CLI) + " " +
                                        args.substr(limited.size()) + " 2>&1 </dev/null"
                                  : std::string(FORMATION_CLI) + " " + args + " 2>&1";
  Result r;
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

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
  for (const char* option : {"--out", "--seed", "--duration"}) EXPECT_NE(run.output.find(option), std::string::npos);
}

TEST_F(FormationCli, RunWritesLogAndSummary) {
  const Result r = RunCli("run " + World("default.yaml") + " --out " + (dir_ / "out").string() + " --duration 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "out" / "log.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "log.csv.tmp"));
  EXPECT_FALSE(fs::exists(dir_ / "out" / "summary.json.tmp"));
  EXPECT_EQ(Slurp(dir_ / "out" / "world.yaml"), Slurp(World("default.yaml")));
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
  const std::string base = "run " + World("default.yaml") + " --quiet --duration 4 --out ";
  ASSERT_EQ(RunCli(base + (dir_ / "a").string()).exit_code, 0);
  ASSERT_EQ(RunCli(base + (dir_ / "b").string()).exit_code, 0);
  ASSERT_EQ(RunCli(base + (dir_ / "c").string() + " --seed 99").exit_code, 0);
  EXPECT_EQ(Slurp(dir_ / "a" / "log.csv"), Slurp(dir_ / "b" / "log.csv"));
  EXPECT_EQ(Slurp(dir_ / "a" / "summary.json"), Slurp(dir_ / "b" / "summary.json"));
  EXPECT_NE(Slurp(dir_ / "a" / "log.csv"), Slurp(dir_ / "c" / "log.csv"));
}

TEST_F(FormationCli, BadWorldFailsWithOneLineAndKeepsEarlierOutputs) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(RunCli("run " + World("default.yaml") + " --quiet --duration 1 --out " + out.string()).exit_code, 0);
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
    ExpectOneLineError(Within("sweep " + sweep + " --dry-run"), "base: cannot open the world file '" + path + "' (it is ");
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

TEST_F(FormationCli, MissingWorldAndBadOptionsAreErrors) {
  const Result missing = RunCli("run " + (dir_ / "nope.yaml").string() + " --out " + (dir_ / "o").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("nope.yaml"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "o" / "log.csv"));
  EXPECT_NE(RunCli("run " + World("default.yaml") + " --out " + (dir_ / "o").string() + " --duration -1").exit_code, 0);
  EXPECT_NE(RunCli("run " + World("default.yaml")).exit_code, 0);  // --out is required
  EXPECT_NE(RunCli("fly").exit_code, 0);
}

}  // namespace

namespace {

TEST_F(FormationCli, ReproduceRegeneratesTheCommittedReport) {
  const fs::path report = dir_ / "REPRODUCTION.md";
  const Result r = RunCli("reproduce --quiet --worlds " + std::string(FORMATION_SOURCE_DIR) + "/worlds/paper --out " +
                          (dir_ / "runs").string() + " --report " + report.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* run : {"sim1_published", "sim1_lyapunov", "sim2_published", "sim2_mapped", "sim3_mapped"}) {
    EXPECT_TRUE(fs::exists(dir_ / "runs" / run / "log.csv")) << run;
    EXPECT_TRUE(fs::exists(dir_ / "runs" / run / "summary.json")) << run;
  }
  // The committed report is this command's output (only the runs' folder differs).
  auto without_paths = [](std::string text) {
    std::stringstream in(text);
    std::string line, out;
    while (std::getline(in, line))
      if (line.find("summary.json` (the figures' data)") == std::string::npos) out += line + "\n";
    return out;
  };
  const std::string generated = Slurp(report);
  EXPECT_NE(generated.find("| errors -> 0 | published |"), std::string::npos);
  EXPECT_EQ(without_paths(generated), without_paths(Slurp(fs::path(FORMATION_SOURCE_DIR) / "REPRODUCTION.md")))
      << "REPRODUCTION.md is stale: run `build/cli/formation reproduce`";
}

}  // namespace

namespace {

TEST_F(FormationCli, RunWithRenderLeavesPicturesVideoAndPlots) {
  const fs::path out = dir_ / "out";
  const Result r = RunCli("run " + World("default.yaml") + " --quiet --duration 1 --render --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* file : {"snapshot_final.png", "snapshot_chase_final.png", "video.mp4", "plots/formation_errors.png"})
    EXPECT_GT(fs::exists(out / file) ? fs::file_size(out / file) : 0u, 1000u) << file;
}

}  // namespace

namespace {

TEST_F(FormationCli, TheWorldFilesRenderSettingsApplyUnderTheFlags) {
  const fs::path world = dir_ / "world.yaml";
  std::ofstream(world) << Slurp(World("default.yaml"))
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
  std::ofstream(world) << Slurp(World("default.yaml")) << "render: {camera: drone}\n";
  const Result bad = RunCli("check " + world.string());
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("render.camera"), std::string::npos) << bad.output;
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

