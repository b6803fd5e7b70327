// The Slurm scripts: a job array with one shard per task, reading its shard
// and thread count from Slurm's variables, and a merge script over the shards.
#include "formation/sweeps/slurm.h"

#include <gtest/gtest.h>

#include "formation/worlds/world_file.h"
#include "sweep_test_util.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

class Slurm : public testing::TempDirTest {};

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

}  // namespace
}  // namespace formation
