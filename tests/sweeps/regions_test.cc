// Regions of attraction: a small region sweep on simulation 1's world gives
// the verdicts the Desai law's dynamics imply (the error decays as
// exp(-lambda t), so a start 500 units off is inside a 1-unit band after 0.4 s
// at lambda 20 but not at 10, one 20 off is at both), the
// ranges around the formation follow the grid, and a sweep without the
// region axes is refused.
#include "formation/sweeps/regions.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "formation/sweeps/sweep_file.h"
#include "formation/sweeps/sweep_runner.h"
#include "formation/worlds/world_file.h"
#include "sweep_test_util.h"

namespace formation {
namespace {

namespace fs = std::filesystem;
using testing::SourceFile;
using testing::WriteText;

class Regions : public testing::TempDirTest {
 protected:
  // Simulation 1 for 0.5 s, the band checked from 0.4 s.
  std::string WriteSweep(const std::string& name, const std::string& axes) {
    const fs::path path = dir_ / "sweeps" / (name + ".yaml");
    WriteText(path, "base: " + SourceFile("worlds/paper/sim1_first_order.yaml") +
                        "\nset: {duration: 0.5}\naxes:\n" + axes +
                        "criteria: {after: 0.4, band: {l: 1, psi: 0.01}, max_error: 1e5}\n");
    return path.string();
  }
  static std::string Axes() {
    return "  - {name: law, path: 'formation[*].controller', labels: [desai10, desai20],\n"
           "     values: [{type: desai, lambda: [10, 10]}, {type: desai, lambda: [20, 20]}]}\n"
           "  - {name: dt, path: time_step, values: [0.001, 0.0001], labels: ['1e-3', '1e-4']}\n"
           "  - {name: dl, path: 'robots[name=follower].place.l', values: [180, 200, 220, 700],\n"
           "     labels: ['-20', '0', '20', '500']}\n"
           "  - {name: dpsi, path: 'robots[name=follower].place.psi', values: [2*pi/3, 2*pi/3 + 0.02],\n"
           "     labels: ['0', '0.02']}\n";
  }
  std::vector<RegionMap> Run(const std::string& sweep_file, const std::string& name) {
    SweepRunOptions o;
    o.out_dir = (dir_ / "out" / name).string();
    o.progress = false;
    RunSweep(LoadSweepFile(sweep_file), o);
    return ReadRegionMaps(o.out_dir, name);
  }
};

TEST_F(Regions, AStartTooFarForTheTimeIsNotSettledAndTheRangeStopsBeforeIt) {
  const std::vector<RegionMap> maps = Run(WriteSweep("sim1", Axes()), "sim1");
  ASSERT_EQ(maps.size(), 2u);
  for (const RegionMap& m : maps) {
    SCOPED_TRACE(m.law);
    const bool fast = m.law == "desai20";
    ASSERT_EQ(m.verdict.size(), 2u);
    for (int s = 0; s < 2; ++s) {
      const auto& grid = m.verdict[static_cast<std::size_t>(s)];
      ASSERT_EQ(grid.size(), 2u);     // dpsi
      ASSERT_EQ(grid[0].size(), 4u);  // dl
      for (std::size_t j = 0; j < 2; ++j) {
        for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(grid[j][i], RegionVerdict::kConverges) << s << j << i;
        // At 0.4 s: 500 exp(-10 * 0.4) = 9 > 1, 500 exp(-20 * 0.4) = 0.17 < 1.
        EXPECT_EQ(grid[j][3], fast ? RegionVerdict::kConverges : RegionVerdict::kNotSettled) << s << j;
      }
      EXPECT_EQ(ConvergedRange(m, s, /*along_l=*/true),
                fast ? "-20 (the grid's edge) to 500 (the grid's edge)" : "-20 (the grid's edge) to 20");
      EXPECT_EQ(ConvergedRange(m, s, /*along_l=*/false), "0 (the grid's edge) to 0.02 (the grid's edge)");
    }
  }
  RegionsOptions options;
  options.images_link = "docs/reproduction";
  const std::vector<std::string> section = RegionsSection(maps, options);
  auto has = [&](const std::string& text) {
    return std::find(section.begin(), section.end(), text) != section.end();
  };
  EXPECT_TRUE(has("| sim1 | desai10 | -20 (the grid's edge) to 20 (both steps) | 0 (the grid's edge) to 0.02 (the "
                  "grid's edge) (both steps) | 6 / 6 of 8 | 0 |"));
  EXPECT_TRUE(has("| 0.02 | ● | ● | ● | ○ |"));  // the map's top row: dpsi 0.02
  EXPECT_TRUE(has("![region of attraction of simulation 1, a panel per law and step](docs/reproduction/regions_sim1.png)"));
}

TEST(RegionRanges, AreTheContiguousConvergingSpanAroundTheFormationAtEachStep) {
  RegionMap m;
  m.sweep = "sim2";
  m.law = "mapped";
  m.steps = {"1e-4", "1e-5"};
  m.dl = {"-300", "-150", "0", "200", "600"};
  m.dpsi = {"-0.5", "0", "0.5"};
  const auto C = RegionVerdict::kConverges, D = RegionVerdict::kDiverges, N = RegionVerdict::kNotSettled;
  m.verdict = {{{C, C, C, C, C}, {D, C, C, C, D}, {C, C, N, C, C}},   // at 1e-4: dpsi 0.5 at dl 0 does not settle
               {{C, C, C, C, C}, {C, C, C, C, C}, {C, C, C, C, C}}};  // at 1e-5 everything converges
  EXPECT_EQ(ConvergedRange(m, 0, true), "-150 to 200");
  EXPECT_EQ(ConvergedRange(m, 0, false), "-0.5 (the grid's edge) to 0");
  EXPECT_EQ(ConvergedRange(m, 1, true), "-300 (the grid's edge) to 600 (the grid's edge)");
  m.verdict[0][1][1] = m.verdict[0][1][3] = N;
  EXPECT_EQ(ConvergedRange(m, 0, true), "0 only");
  m.verdict[0][1][1] = m.verdict[0][1][3] = C;
  m.verdict[0][1][2] = N;  // the formation itself not held: no range
  EXPECT_EQ(ConvergedRange(m, 0, true), "");
  const std::vector<std::string> section = RegionsSection({m}, RegionsOptions{});
  EXPECT_NE(std::find(section.begin(), section.end(),
                      "| sim2 | mapped | dt 1e-4 s: none; dt 1e-5 s: -300 (the grid's edge) to 600 (the grid's edge) | "
                      "dt 1e-4 s: none; dt 1e-5 s: -0.5 (the grid's edge) to 0.5 (the grid's edge) | 11 / 15 of 15 | 4 |"),
            section.end());
  EXPECT_NE(std::find(section.begin(), section.end(), "| 0 | ✕ / ● | ● | ○ / ● | ● | ✕ / ● |"), section.end());
}

TEST_F(Regions, ASweepWithoutTheRegionAxesIsRefused) {
  const std::string axes =
      "  - {name: dl, path: 'robots[name=follower].place.l', values: [200, 220], labels: ['0', '20']}\n";
  SweepRunOptions o;
  o.out_dir = (dir_ / "out" / "bad").string();
  o.progress = false;
  RunSweep(LoadSweepFile(WriteSweep("bad", axes)), o);
  try {
    ReadRegionMaps(o.out_dir, "bad");
    FAIL() << "a sweep of one axis was read as a region sweep";
  } catch (const WorldError& e) {
    EXPECT_NE(std::string(e.what()).find("law, dt, dl and dpsi"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace formation
