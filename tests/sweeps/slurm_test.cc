// The Slurm scripts: a job array with one shard per task, reading its shard
// and thread count from Slurm's variables, and a merge script over the shards.
#include "formation/sweeps/slurm.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <vector>

#include "formation/worlds/world_file.h"
#include "sweep_test_util.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

class Slurm : public testing::TempDirTest {
 protected:
  // Runs `bash [flag] script` in `cwd` with `env` as its whole environment;
  // returns its exit code (-N: killed by signal N).
  static int Bash(const std::vector<std::string>& args, const fs::path& cwd, const std::vector<std::string>& env) {
    std::vector<std::string> argv = {"bash"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> a, e;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    for (const std::string& s : env) e.push_back(const_cast<char*>(s.c_str()));
    e.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
      if (chdir(cwd.c_str()) != 0) _exit(126);
      execve("/bin/bash", a.data(), e.data());
      _exit(127);
    }
    int status = 0;
    if (pid < 0 || waitpid(pid, &status, 0) != pid) return -1000;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }
  // The NUL-separated words a stub recorded.
  static std::vector<std::string> Words(const fs::path& file) {
    const std::string text = testing::Slurp(file);
    std::vector<std::string> words;
    for (std::size_t at = 0; at < text.size();) {
      const std::size_t end = text.find('\0', at);
      words.push_back(text.substr(at, end - at));
      at = end == std::string::npos ? text.size() : end + 1;
    }
    return words;
  }
};

TEST_F(Slurm, ArrayTaskRunsItsShardAndMergeJoinsThem) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  SlurmOptions o;
  o.formation = "/opt/bin/formation";
  o.sweep_file = "/data/my sweep.yaml";
  o.out_dir = "/scratch/out";
  o.shards = 3;
  o.cpus_per_task = 4;
  o.time_limit = "00:10:00";
  const SlurmScripts scripts = MakeSlurmScripts(s, o);
  for (const char* line :
       {"#!/bin/bash\n", "#SBATCH --array=0-2\n", "#SBATCH --cpus-per-task=4\n", "#SBATCH --time=00:10:00\n",
        "#SBATCH --output=/scratch/out/slurm/%A_%a.out\n",
        "exec '/opt/bin/formation' sweep '/data/my sweep.yaml' --out '/scratch/out'/shards/\"${SLURM_ARRAY_TASK_ID}\" "
        "--shards 3 --jobs \"${SLURM_CPUS_PER_TASK:-4}\"\n"})
    EXPECT_NE(scripts.array.find(line), std::string::npos) << line << "\n" << scripts.array;
  EXPECT_NE(scripts.merge.find("exec '/opt/bin/formation' sweep --merge '/scratch/out/shards/0' "
                               "'/scratch/out/shards/1' '/scratch/out/shards/2' --out '/scratch/out'\n"),
            std::string::npos)
      << scripts.merge;
  o.out_dir = "/scratch/my out";
  EXPECT_THROW(MakeSlurmScripts(s, o), WorldError);  // #SBATCH --output cannot quote
}

TEST_F(Slurm, WritesExecutableScriptsAndTheOutputFolder) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  SlurmOptions o;
  o.formation = "/bin/formation";
  o.sweep_file = "/s.yaml";
  o.out_dir = (dir_ / "out").string();
  o.shards = 2;
  const std::string path = WriteSlurmScripts(s, o);
  EXPECT_EQ(path, (dir_ / "out" / "sweep.sbatch").string());
  EXPECT_TRUE(fs::is_directory(dir_ / "out" / "slurm"));
  EXPECT_NE(fs::status(path).permissions() & fs::perms::owner_exec, fs::perms::none);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "merge.sbatch"));
}

// Names and values chosen by someone else never run: a sweep file, a program
// and an output folder whose names hold $(...), backquotes, quotes, spaces,
// ';' and newlines (where an #SBATCH line allows them), and --time and
// --partition values built to break out. Both scripts parse (bash -n); run
// by bash in a scratch folder, with stub Slurm commands first on PATH, they
// create no file and start only the program, which gets each path whole as
// one argument.
TEST_F(Slurm, NamesAndValuesNeverRunAndReachTheProgramAsOneWordEach) {
  const fs::path sweeps = dir_ / "sweeps $(touch INJ_A) `touch INJ_B` 'q' \"dq\"\ntouch INJ_C\n";
  fs::create_directories(sweeps);
  const fs::path small = testing::WriteSmallSweep(sweeps);
  const fs::path sweep_file = sweeps / "inj\ntouch PWNED\n$(touch INJ_D) `touch INJ_E` 'q;touch INJ_F' \"x.yaml";
  fs::rename(small, sweep_file);
  const SweepSpec s = LoadSweepFile(sweep_file.string());
  ASSERT_NE(s.name.find("\ntouch PWNED\n"), std::string::npos) << s.name;

  // The program: a stub that writes its arguments, NUL-separated, to $RECORD.
  const fs::path bin = dir_ / "bin 'x' \"y\" $(touch INJ_G)\n`touch INJ_H`;touch INJ_I";
  fs::create_directories(bin);
  const fs::path program = bin / "formation $(touch INJ_J)";
  testing::WriteText(program, "#!/bin/bash\nprintf '%s\\0' \"$@\" > \"$RECORD\"\n");
  fs::permissions(program, fs::perms::owner_all);
  // Slurm's commands, should a script call one: they say so in slurm_calls.
  const fs::path stubs = dir_ / "stubs";
  for (const char* name : {"srun", "sbatch", "scontrol", "squeue", "scancel", "sinfo"}) {
    testing::WriteText(stubs / name, std::string("#!/bin/bash\necho ") + name + " \"$@\" >> \"" +
                                         (dir_ / "slurm_calls").string() + "\"\n");
    fs::permissions(stubs / name, fs::perms::owner_all);
  }

  SlurmOptions o;
  o.formation = program.string();
  o.sweep_file = sweep_file.string();
  o.out_dir = (dir_ / "out$(touch${IFS}INJ_K)`touch${IFS}INJ_L`;touch${IFS}INJ_M&&x|y").string();
  o.shards = 3;
  o.cpus_per_task = 2;
  o.time_limit = "1:00$(touch${IFS}INJ_N)`touch${IFS}INJ_O`";
  o.partition = "p;touch${IFS}INJ_P|x&y";
  const std::string array = WriteSlurmScripts(s, o);
  const std::string merge = o.out_dir + "/merge.sbatch";

  const fs::path scratch = dir_ / "scratch";
  fs::create_directories(scratch);
  const std::vector<std::string> env = {"PATH=" + stubs.string() + ":/usr/bin:/bin", "SLURM_ARRAY_TASK_ID=1",
                                        "SLURM_CPUS_PER_TASK=3", "RECORD=" + (dir_ / "array.args").string()};
  EXPECT_EQ(Bash({"-n", array}, scratch, env), 0) << testing::Slurp(array);
  EXPECT_EQ(Bash({"-n", merge}, scratch, env), 0) << testing::Slurp(merge);
  EXPECT_EQ(Bash({array}, scratch, env), 0) << testing::Slurp(array);
  std::vector<std::string> merge_env = env;
  merge_env.back() = "RECORD=" + (dir_ / "merge.args").string();
  EXPECT_EQ(Bash({merge}, scratch, merge_env), 0) << testing::Slurp(merge);

  EXPECT_EQ(Words(dir_ / "array.args"), (std::vector<std::string>{"sweep", o.sweep_file, "--out",
                                                                    o.out_dir + "/shards/1", "--shards", "3",
                                                                    "--jobs", "3"}))
      << testing::Slurp(array);
  EXPECT_EQ(Words(dir_ / "merge.args"),
            (std::vector<std::string>{"sweep", "--merge", o.out_dir + "/shards/0", o.out_dir + "/shards/1",
                                      o.out_dir + "/shards/2", "--out", o.out_dir}))
      << testing::Slurp(merge);
  EXPECT_FALSE(fs::exists(dir_ / "slurm_calls")) << testing::Slurp(dir_ / "slurm_calls");
  EXPECT_TRUE(fs::is_empty(scratch));
  for (const auto& entry : fs::recursive_directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.rfind("INJ", 0) != 0 && name != "PWNED") << "injected: " << entry.path();
  }
  // The values reach their #SBATCH lines as they were given.
  const std::string text = testing::Slurp(array);
  EXPECT_NE(text.find("\n#SBATCH --time=" + o.time_limit + "\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\n#SBATCH --partition=" + o.partition + "\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\n#SBATCH --output=" + o.out_dir + "/slurm/%A_%a.out\n"), std::string::npos) << text;
}

// A value sbatch would not take literally in an #SBATCH line is refused, in
// one line naming the option, and no script is written.
TEST_F(Slurm, SbatchLineValuesOutsideTheirCharactersAreRefusedInOneLine) {
  const SweepSpec s = LoadSweepFile(testing::WriteSmallSweep(dir_));
  const std::vector<std::string> refused = {"a b", "a\tb", "a\nb", "a\rb", std::string("a\0b", 3), "a\x01", "a\x7f",
                                           "a'b", "a\"b", "a\\b", "a#b", "a%b"};
  for (const std::string& bad : refused) {
    for (const char* option : {"--out", "--time", "--partition"}) {
      SlurmOptions o;
      o.formation = "/bin/formation";
      o.sweep_file = "/s.yaml";
      o.out_dir = (dir_ / "out").string();
      const std::string opt = option;
      if (opt == "--out") o.out_dir += bad;
      if (opt == "--time") o.time_limit = bad;
      if (opt == "--partition") o.partition = bad;
      try {
        WriteSlurmScripts(s, o);
        ADD_FAILURE() << option << " '" << bad << "' was accepted";
      } catch (const WorldError& e) {
        const std::string what = e.what();
        EXPECT_EQ(what.find('\n'), std::string::npos) << what;
        EXPECT_EQ(what.find('\r'), std::string::npos) << what;
        EXPECT_EQ(what.rfind(opt + " '", 0), 0u) << what;
        EXPECT_NE(what.find("an #SBATCH line cannot hold"), std::string::npos) << what;
      }
      EXPECT_FALSE(fs::exists(fs::path(o.out_dir) / "sweep.sbatch")) << option;
    }
  }
}

TEST(ShellQuote, IsOneSingleQuotedWord) {
  EXPECT_EQ(ShellQuote(""), "''");
  EXPECT_EQ(ShellQuote("a b"), "'a b'");
  EXPECT_EQ(ShellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(ShellQuote("$(x)`y`\"\n"), "'$(x)`y`\"\n'");
}

}  // namespace
}  // namespace formation
