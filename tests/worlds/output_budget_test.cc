// The output budget: what a run will write is estimated before it starts,
// and the estimate bounds what it writes, within a factor of 2.
#include "formation/worlds/output_budget.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "formation/worlds/run.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

std::uint64_t FolderBytes(const fs::path& dir) {
  std::uint64_t bytes = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) bytes += e.file_size();
  return bytes;
}

TEST(OutputBudget, AShippedWorldsEstimateBoundsWhatItsRunWritesWithinAFactorOfTwo) {
  for (const char* name : {"default_kinematic.yaml", "paper/sim3_leader_obstacle.yaml"}) {
    SCOPED_TRACE(name);
    WorldSpec world = LoadWorldFile(std::string(FORMATION_SOURCE_DIR) + "/worlds/" + name);
    SetDuration(world, 20.0, {});
    const OutputEstimate estimate = EstimateRunOutput(Simulation(world));
    const fs::path out = fs::temp_directory_path() / ("output_budget_test_" + std::to_string(::getpid()));
    fs::remove_all(out);
    RunOptions options;
    options.out_dir = out.string();
    options.progress = false;
    RunWorld(world, options);
    const std::uint64_t written = FolderBytes(out);
    const std::uint64_t log = fs::file_size(out / "log.csv");
    fs::remove_all(out);
    EXPECT_GE(estimate.log_bytes, log);
    EXPECT_LE(estimate.log_bytes, 2 * log);
    EXPECT_GE(estimate.total(), written);
    EXPECT_LE(estimate.total(), 2 * written);
  }
}

TEST(OutputBudget, ABudgetAboveOneGibibyteIsRefusedWithoutAllowLarge) {
  OutputEstimate e;
  e.log_rows = 100;
  e.log_columns = 10;
  e.log_bytes = kLargeOutputBytes;
  EXPECT_NO_THROW(CheckOutputBudget(e, false, "w.yaml: "));
  e.other_bytes = 1;
  try {
    CheckOutputBudget(e, false, "w.yaml: ");
    ADD_FAILURE() << "not refused";
  } catch (const WorldError& error) {
    EXPECT_STREQ(error.what(),
                 "w.yaml: a large output: an estimated 1 GiB (log.csv 100 rows x 10 columns x 25 B = 1 GiB, other "
                 "files 1 B), more than 1 GiB; lower log_rate, shorten duration, or pass --allow-large to write it "
                 "anyway");
  }
  EXPECT_NO_THROW(CheckOutputBudget(e, true, "w.yaml: "));
  // Estimates saturate rather than wrap.
  EXPECT_EQ(SaturatingMul(std::uint64_t{1} << 40, std::uint64_t{1} << 40), ~std::uint64_t{0});
  EXPECT_EQ(SaturatingAdd(~std::uint64_t{0}, 5), ~std::uint64_t{0});
}

}  // namespace
}  // namespace formation
