// Sweep files: axes expand into points on the base world's document, seeds
// follow the documented formula, and every bad sweep file is one line naming
// the file, the line and the key.
#include "formation/sweeps/sweep_file.h"

#include <gtest/gtest.h>

#include <chrono>
#include <set>
#include <string>

#include "formation/worlds/world_file.h"
#include "sweep_test_util.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using testing::Slurp;
using testing::SourceFile;
using testing::WriteText;

class SweepFile : public testing::TempDirTest {
 protected:
  // Parses a sweep text written into the test's folder as s.yaml.
  SweepSpec Parse(const std::string& text) { return ParseSweep(text, (dir_ / "s.yaml").string()); }
  std::string Error(const std::string& text) {
    try {
      Parse(text);
    } catch (const WorldError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
      return m;
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return "";
  }
  std::string Base() const { return "base: " + SourceFile("worlds/default_kinematic.yaml") + "\n"; }
  std::string where(int line) const { return (dir_ / "s.yaml").string() + ":" + std::to_string(line) + ": "; }
};

TEST_F(SweepFile, GridExpandsWithTheFirstAxisSlowest) {
  const SweepSpec s = Parse(Base() +
                            "repetitions: 3\n"
                            "set: {duration: 5}\n"
                            "axes:\n"
                            "  - {name: latency, path: 'robots[sensor].sensor.latency', values: [0, 0.05]}\n"
                            "  - name: gain\n"
                            "    path: 'formation[*].controller.lambda'\n"
                            "    range: {from: 0.5, to: 2, steps: 3}\n");
  ASSERT_EQ(s.points.size(), 6u);
  EXPECT_EQ(s.num_runs(), 18u);
  EXPECT_EQ(s.points[0].labels, (std::vector<std::string>{"0", "0.5"}));
  EXPECT_EQ(s.points[1].labels, (std::vector<std::string>{"0", "1.25"}));
  EXPECT_EQ(s.points[5].labels, (std::vector<std::string>{"0.05", "2"}));
  const WorldSpec& w = s.points[4].world;  // latency 0.05, lambda 1.25
  EXPECT_DOUBLE_EQ(w.duration, 5.0);
  EXPECT_DOUBLE_EQ(w.robots[1].sensor->latency, 0.05);
  EXPECT_DOUBLE_EQ(w.robots[2].sensor->latency, 0.05);
  EXPECT_FALSE(w.robots[0].sensor);  // the leader has none, and gets none
  EXPECT_DOUBLE_EQ(w.links[1].controller.As<FirstOrderConfig>()->gains.lambda(1), 1.25);
  EXPECT_EQ(s.sampling, "grid");
  EXPECT_EQ(s.name, "s");
}

TEST_F(SweepFile, AxesReachDisturbancesOffsetsVariantsAndGains) {
  const SweepSpec s = Parse(Base() +
                            "axes:\n"
                            "  - {name: push, path: 'robots[name=r2].disturbance.v', values: [0.02]}\n"
                            "  - {name: offset, path: 'robots[name=r3].pose', values: [[-0.7, -0.5, 0.1]]}\n"
                            "  - {name: variant, path: 'formation[*].controller.variant', values: [published]}\n"
                            "  - {name: gain, path: 'formation[follower=r3].controller.lambda', values: [[2, 3]]}\n"
                            "  - {name: bias, path: 'robots[sensor].sensor.bias.bearing', values: [0.01]}\n");
  ASSERT_EQ(s.points.size(), 1u);
  const WorldSpec& w = s.points[0].world;
  EXPECT_DOUBLE_EQ(w.robots[1].body.disturbance.v, 0.02);  // created: the base world has no disturbance
  EXPECT_FALSE(w.robots[2].body.disturbance.active());
  EXPECT_DOUBLE_EQ(w.robots[2].body.initial.x, -0.7);
  EXPECT_DOUBLE_EQ(w.robots[2].body.initial.theta, 0.1);
  for (const LinkSpec& link : w.links) EXPECT_EQ(link.controller.variant(), "published");
  EXPECT_DOUBLE_EQ(w.links[0].controller.As<FirstOrderConfig>()->gains.lambda(0), 1.0);
  EXPECT_DOUBLE_EQ(w.links[1].controller.As<FirstOrderConfig>()->gains.lambda(1), 3.0);
  EXPECT_DOUBLE_EQ(w.robots[2].sensor->bias.bearing, 0.01);
  EXPECT_EQ(s.points[0].labels[1], "[-0.7, -0.5, 0.1]");
}

TEST_F(SweepFile, RunIdsAndSeedsFollowTheDocumentedFormula) {
  const SweepSpec s = Parse(Base() + "seed: 42\nrepetitions: 4\naxes:\n"
                                     "  - {path: 'robots[sensor].sensor.dropout', values: [0, 0.1, 0.2]}\n");
  std::set<std::uint64_t> seeds;
  for (std::size_t id = 0; id < s.num_runs(); ++id) {
    const SweepRunKey k = RunKeyOf(s, id);
    EXPECT_EQ(k.point, id / 4);
    EXPECT_EQ(k.repetition, static_cast<int>(id % 4));
    EXPECT_EQ(k.seed, SplitMix64(SplitMix64(SplitMix64(42) ^ k.point) ^ static_cast<std::uint64_t>(k.repetition)));
    seeds.insert(k.seed);
  }
  EXPECT_EQ(seeds.size(), s.num_runs());
  EXPECT_EQ(SplitMix64(0), 0xE220A8397B1DCDAFULL);  // the published first output of SplitMix64 seeded with 0
  EXPECT_EQ(s.axes[0].name, "robots[sensor].sensor.dropout");  // the path names an unnamed axis
}

TEST_F(SweepFile, RandomSamplingIsDeterministicAndInRange) {
  const std::string text = Base() + "sampling: random\nsamples: 25\nseed: 9\naxes:\n"
                                    "  - {name: noise, path: 'robots[sensor].sensor.noise.range', range: {from: 0, to: 0.05}}\n"
                                    "  - {name: law, path: 'formation[*].controller', values: [{type: desai}, {type: first_order}]}\n";
  const SweepSpec a = Parse(text), b = Parse(text);
  ASSERT_EQ(a.points.size(), 25u);
  std::set<std::string> laws;
  for (std::size_t p = 0; p < a.points.size(); ++p) {
    EXPECT_EQ(a.points[p].labels, b.points[p].labels);
    const double noise = std::stod(a.points[p].labels[0]);
    EXPECT_GE(noise, 0.0);
    EXPECT_LE(noise, 0.05);
    EXPECT_DOUBLE_EQ(a.points[p].world.robots[1].sensor->noise_sigma.range, noise);
    laws.insert(a.points[p].labels[1]);
  }
  EXPECT_EQ(laws, (std::set<std::string>{"{type: desai}", "{type: first_order}"}));
  EXPECT_EQ(a.fingerprint, b.fingerprint);
  EXPECT_NE(a.fingerprint, Parse(text + "repetitions: 2\n").fingerprint);
}

TEST_F(SweepFile, UnknownAxisIsReportedAtItsPath) {
  const std::string m = Error(Base() + "axes:\n  - name: latency\n    path: robots[name=r9].sensor.latency\n"
                                       "    values: [0]\n");
  EXPECT_EQ(m.rfind(where(4) + "axes[0].path: unknown axis: 'robots[name=r9].sensor.latency' selects nothing", 0), 0u)
      << m;
  EXPECT_NE(m.find("(name: r1, r2, r3)"), std::string::npos) << m;
  EXPECT_NE(Error(Base() + "axes:\n  - {path: 'obstacles[*].radius', values: [1]}\n").find(where(3) + "axes[0].path"),
            std::string::npos);
  EXPECT_NE(Error(Base() + "axes:\n  - {path: 'robots[x', values: [1]}\n").find("bad path"), std::string::npos);
}

TEST_F(SweepFile, EmptyRangesAndValuesAreRejected) {
  EXPECT_EQ(Error(Base() + "axes:\n  - path: duration\n    range: {from: 1, to: 2, steps: 0}\n"),
            where(4) + "axes[0].range: empty range (steps: 0); give steps >= 1");
  EXPECT_EQ(Error(Base() + "axes:\n  - path: duration\n    range: {from: 2, to: 1, steps: 3}\n"),
            where(4) + "axes[0].range: empty range (from 2 > to 1)");
  EXPECT_EQ(Error(Base() + "axes:\n  - path: duration\n    values: []\n"), where(4) + "axes[0].values: empty list of values");
  EXPECT_NE(Error(Base() + "axes:\n  - path: duration\n    range: {from: 1, to: 2}\n").find("missing steps"),
            std::string::npos);
}

TEST_F(SweepFile, UnknownLawGetsTheParsersMessageAtTheValuesLine) {
  const std::string m = Error(Base() +
                              "axes:\n"
                              "  - name: law\n"
                              "    path: formation[*].controller\n"
                              "    values:\n"
                              "      - {type: first_order}\n"
                              "      - {type: first_ordr}\n");
  EXPECT_EQ(m.rfind(where(7) + "axes[0].values[1] (law = {type: first_ordr}): " + SourceFile("worlds/default_kinematic.yaml") + ":"),
            0u)
      << m;
  EXPECT_NE(m.find("formation[0].controller.type: unknown controller 'first_ordr' (known: desai, distance_gradient, first_order, second_order; a law from a plugin needs the plugin under 'plugins:')"),
            std::string::npos)
      << m;
}

TEST_F(SweepFile, BadValuesAndTyposGetTheWorldParsersMessage) {
  // A value the parser rejects.
  const std::string m = Error(Base() + "axes:\n  - {path: 'robots[sensor].sensor.latency', values: [0, -1]}\n");
  EXPECT_EQ(m.rfind(where(3) + "axes[0].values[1]", 0), 0u) << m;
  EXPECT_NE(m.find("latency"), std::string::npos) << m;
  // A misspelt key is created, then rejected by the parser as unknown.
  const std::string typo = Error(Base() + "axes:\n  - {path: 'robots[sensor].sensr.latency', values: [0]}\n");
  EXPECT_NE(typo.find("robots[1].sensr: unknown key"), std::string::npos) << typo;
}

TEST_F(SweepFile, OtherMistakesNameTheirKey) {
  EXPECT_EQ(Error(Base() + "colour: red\n").rfind(where(2) + "colour: unknown key", 0), 0u);
  EXPECT_EQ(Error("seed: 1\n"), where(1) + "base: missing required key");
  EXPECT_EQ(Error("base: nope.yaml\n").rfind(where(1) + "base: cannot open the world file", 0), 0u);
  EXPECT_EQ(Error(Base() + "repetitions: 0\n"), where(2) + "repetitions: expected a whole number in [1, 100000], got 0");
  EXPECT_EQ(Error(Base() + "sampling: sobol\n"), where(2) + "sampling: unknown sampling 'sobol' (known: grid, random)");
  EXPECT_EQ(Error(Base() + "criteria: {band: {x: 1}}\n"),
            where(2) + "criteria.band.x: unknown error name (known: l, psi, l13, l23)");
  EXPECT_EQ(Error(Base() + "criteria:\n  after: 50\n  band: {l: 1}\n").rfind(where(3) + "criteria.after: 50 s is not before the end", 0), 0u);
  EXPECT_EQ(Error(Base() + "set: {'robots[name=r7].d': 1}\n").rfind(where(2) + "set.robots[name=r7].d: unknown key", 0), 0u);
  EXPECT_EQ(Error(Base() + "axes:\n  - {name: pass, path: duration, values: [1]}\n"),
            where(3) + "axes[0].name: 'pass' names a column of the results; choose another name");
  EXPECT_NE(Error(Base() + "axes:\n  - {path: duration, values: [1, 1]}\n").find("'1' appears twice"), std::string::npos);
}

// Hostile sweep files: what hung, exhausted memory or was silently truncated
// before sizes were counted before anything was built and integers were
// parsed as integers.
TEST_F(SweepFile, SizesAreCheckedBeforeAnythingIsBuilt) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  // 2^31 and 1e9 repetitions: errors, not an allocation.
  EXPECT_EQ(Error(Base() + "repetitions: 2147483648\n"),
            where(2) + "repetitions: expected a whole number in [1, 100000], got 2147483648");
  EXPECT_EQ(Error(Base() + "repetitions: 4294967296\n"),
            where(2) + "repetitions: expected a whole number in [1, 100000], got 4294967296");
  EXPECT_EQ(Error(Base() + "repetitions: 1e9\n"), where(2) + "repetitions: expected a whole number in [1, 100000], got '1e9'");
  EXPECT_EQ(Error(Base() + "seed: 18446744073709551616\n"),
            where(2) + "seed: expected a whole number in [0, 18446744073709551615], got '18446744073709551616'");
  // 1e5 samples, or a range of 1e5 steps: refused at once as a large sweep (before 1e5 worlds are built).
  EXPECT_EQ(Error(Base() + "sampling: random\nsamples: 1e5\naxes: [{path: duration, range: {from: 1, to: 2}}]\n"),
            where(3) + "samples: expected a whole number in [1, 100000], got '1e5'");
  EXPECT_EQ(Error(Base() + "sampling: random\nsamples: 100000\naxes: [{path: duration, range: {from: 1, to: 2}}]\n"),
            where(3) + "samples: a large sweep: 100000 points x 1 repetitions = 100000 runs, more than 10000; pass "
                       "--allow-large to run it anyway");
  EXPECT_EQ(Error(Base() + "axes:\n  - {path: duration, range: {from: 1, to: 2, steps: 100000}}\n"),
            where(2) + "axes: a large sweep: 100000 points x 1 repetitions = 100000 runs, more than 10000; pass "
                       "--allow-large to run it anyway");
  EXPECT_EQ(Error(Base() + "repetitions: 100000\naxes:\n  - {path: duration, range: {from: 1, to: 2, steps: 101}}\n"),
            where(3) + "axes: 101 points x 100000 repetitions = 10100000 runs, more than the limit of 10000000");
  EXPECT_EQ(Error(Base() + "axes:\n  - {path: duration, range: {from: 1, to: 2, steps: 100001}}\n"),
            where(3) + "axes[0].range: too many steps (100001); at most 100000");
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 10.0);
  // With allow_large, a sweep past the limit is accepted, and its work is said.
  const SweepSpec large = ParseSweep(Base() + "repetitions: 2001\nset: {duration: 2}\naxes:\n  - {path: duration, values: [1, 2, 3, 4, 5]}\n",
                                     (dir_ / "s.yaml").string(), LoadOptions{true});
  EXPECT_EQ(large.num_runs(), 10005u);
  EXPECT_EQ(WorkText(large), "5 points x 2001 repetitions = 10005 runs, 30015000 engine steps in all");
}

TEST_F(SweepFile, HostileNumbersAreOneLine) {
  const std::string long_number(30000, '9');
  const std::string m = Error(Base() + "axes:\n  - {path: duration, values: [1, " + long_number + "]}\n");
  EXPECT_EQ(m, where(3) + "axes[0].values[1]: a value of 30000 bytes is longer than the limit of 4096 bytes")
      << m.substr(0, 300);
  EXPECT_EQ(Error(Base() + "axes:\n  - {path: duration, range: {from: 1, to: " + std::string(300, '9') + ", steps: 2}}\n"),
            where(3) + "axes[0].range.to: expected a number, got '9999999999999999999999999999999999999999... (300 "
                       "characters)': a number of 300 characters is longer than the limit of 256");
  // An axis value beyond a world key's range: the world parser's message.
  EXPECT_NE(Error(Base() + "axes:\n  - {path: time_step, values: [0.001, 1e-300]}\n")
                .find("axes[0].values[1] (time_step = 1e-300): "),
            std::string::npos);
  // Ranges may be written with pi, as world files.
  const SweepSpec s = Parse(Base() + "axes:\n  - {path: 'formation[0].desired.psi', range: {from: pi/2, to: pi, steps: 3}}\n");
  EXPECT_EQ(s.points.size(), 3u);
}

TEST_F(SweepFile, DuplicateKeysAreErrorsNamingBothLines) {
  EXPECT_EQ(Error(Base() + "repetitions: 2\nrepetitions: 3\n"),
            where(3) + "repetitions: the key is given twice in one map (lines 2 and 3); keep one");
  EXPECT_EQ(Error(Base() + "criteria:\n  after: 1\n  after: 2\n"),
            where(4) + "criteria.after: the key is given twice in one map (lines 3 and 4); keep one");
  // In the base world too, named by its own file and lines.
  WriteText(dir_ / "base.yaml", Slurp(SourceFile("worlds/default.yaml")) + "duration: 3\n");
  const std::string m = Error("base: base.yaml\n");
  EXPECT_NE(m.find("base.yaml:"), std::string::npos) << m;
  EXPECT_NE(m.find("duration: the key is given twice in one map"), std::string::npos) << m;
}

TEST_F(SweepFile, AliasBombsAreStoppedNamingTheAnchor) {
  // 474 bytes that expanded past 4 GB: nested aliases as an axis's values.
  std::string bomb = "a0: &a0 [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n";
  for (int i = 1; i < 9; ++i) {
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) bomb += (k ? ", *a" : "*a") + std::to_string(i - 1);
    bomb += "]\n";
  }
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const std::string m = Error(Base() + bomb + "axes:\n  - {path: duration, values: *a8}\n");
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 2.0);
  EXPECT_NE(m.find("expanding the alias '*a4' (anchor '&a4' at line 6, 111111 nodes) makes the document larger than "
                   "1000000 nodes"),
            std::string::npos)
      << m;
  // The same bomb in the base world.
  WriteText(dir_ / "bomb.yaml", bomb + Slurp(SourceFile("worlds/default.yaml")));
  const std::string b = Error("base: bomb.yaml\n");
  EXPECT_NE(b.find("bomb.yaml:6: a5"), std::string::npos) << b;
  EXPECT_NE(b.find("alias '*a4'"), std::string::npos) << b;
}

TEST_F(SweepFile, SpecialFilesAsTheBaseAreOneLine) {
  for (const char* special : {"/dev/zero", "/dev/urandom"}) {
    try {  // in a folder the user allowed: opened, and refused without blocking
      ParseSweep(std::string("base: ") + special + "\n", (dir_ / "s.yaml").string(), {.allow_folders = {"/dev"}});
      ADD_FAILURE() << special;
    } catch (const WorldError& e) {
      EXPECT_EQ(std::string(e.what()),
                where(1) + "base: cannot open the world file '" + special + "' (it is a device, not a regular file)");
    }
  }
  EXPECT_EQ(Error("base: " + dir_.string() + "\n"),
            where(1) + "base: cannot open the world file '" + dir_.string() + "' (it is a folder, not a regular file)");
}

// A base outside the sweep file's folder and the shipped worlds/ (named
// absolutely, by ../.., or through a link) is refused before it is opened:
// the error is the confinement one, never a parse error quoting the file.
TEST_F(SweepFile, ABaseOutsideTheAllowedFoldersIsRefusedUnread) {
  const fs::path other = fs::canonical(dir_) / "other";
  WriteText(other / "secret.yaml", "{{ PRIVATE_CONTENT: [\n");  // not YAML: a read would show in the error
  WriteText(other / "good.yaml", Slurp(SourceFile("worlds/default_kinematic.yaml")));
  const fs::path folder = fs::canonical(dir_) / "a" / "b";
  fs::create_directories(folder);
  fs::create_symlink(other / "secret.yaml", folder / "link.yaml");
  fs::create_symlink(other / "good.yaml", folder / "good_link.yaml");
  const std::string source = (folder / "s.yaml").string();
  const std::string secret = (other / "secret.yaml").string();
  for (const std::string& base : {secret, std::string("../../other/secret.yaml"), std::string("link.yaml")}) {
    SCOPED_TRACE(base);
    try {
      ParseSweep("base: " + base + "\n", source);
      ADD_FAILURE() << "no error";
    } catch (const WorldError& e) {
      EXPECT_EQ(std::string(e.what()), source + ":1: base: '" + base + "' is " + secret +
                                           ", outside the sweep file's folder " + folder.string() +
                                           " and the shipped worlds/: to read it, pass --allow-folder " +
                                           other.string() + " (or add it to FORMATION_ALLOW_FOLDERS)");
    }
  }
  // Allowed: read (the bad one now fails as YAML; the good ones load).
  const LoadOptions allowed{.allow_folders = {other.string()}};
  try {
    ParseSweep("base: link.yaml\n", source, allowed);
    ADD_FAILURE() << "no error";
  } catch (const WorldError& e) {
    EXPECT_EQ(std::string(e.what()).find("outside"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("link.yaml:1: document: only plain keys"), std::string::npos) << e.what();
  }
  for (const std::string& base : {(other / "good.yaml").string(), std::string("../../other/good.yaml"),
                                  std::string("good_link.yaml")}) {
    SCOPED_TRACE(base);
    EXPECT_EQ(ParseSweep("base: " + base + "\n", source, allowed).points.size(), 1u);
  }
  // The shipped worlds/ and the sweep file's own folder need no leave.
  EXPECT_EQ(ParseSweep(Base(), source).points.size(), 1u);
  WriteText(folder / "own.yaml", Slurp(SourceFile("worlds/default_kinematic.yaml")));
  EXPECT_EQ(ParseSweep("base: own.yaml\n", source).points.size(), 1u);
}

}  // namespace
}  // namespace formation

namespace formation {
namespace {

// The sweep files the fuzzer found (fuzz/crashes/sweep-*.yaml), parsed as
// fuzz_sweep parses them: each is accepted or one clean WorldError line.
TEST(SweepFileFuzzFindings, AreCleanErrors) {
  int seen = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testing::SourceFile("fuzz/crashes"))) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("sweep-", 0) != 0) continue;
    ++seen;
    try {
      ParseSweep(Slurp(entry.path()), testing::SourceFile("worlds/sweeps/fuzz.yaml"));
    } catch (const WorldError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << name << ": " << what;
      EXPECT_NE(what.find(":"), std::string::npos) << name << ": " << what;
    }
  }
  EXPECT_GE(seen, 1);
}

}  // namespace
}  // namespace formation
