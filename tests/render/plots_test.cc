// The run plots: render/plots/plot_run.py, run by PlotRun on a run folder,
// writes non-trivial PNG figures into DIR/plots/; a missing interpreter or a
// bad log is an error with the reason.
#include "formation/render/plots.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "formation/render/image.h"
#include "formation/render/render_error.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

namespace formation::render {
namespace {

namespace fs = std::filesystem;

constexpr const char* kWorld = R"(
engine: kinematic
time_step: 0.01
duration: 3
log_rate: 50
robots:
  - name: r1
    pose: [0, 0, 0]
    trajectory: {type: circle, v: 0.2, radius: 2.0}
  - name: r2
    pose: [-0.5, 0.4, 0]
    d: 0.05
    sensor: {}
formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
)";

class Plots : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("formation_render_plots_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    RunOptions run;
    run.out_dir = dir_.string();
    run.progress = false;
    RunWorld(ParseWorld(kWorld, "plots.yaml"), run);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(Plots, FiguresLikeThePapersAreWrittenAndNotBlank) {
  std::vector<std::string> written;
  try {
    written = PlotRun(dir_.string(), PlotOptions{});
  } catch (const RenderError& e) {
    if (std::string(e.what()).find("matplotlib") != std::string::npos) GTEST_SKIP() << e.what();
    throw;
  }
  for (const char* name : {"trajectories.png", "formation_errors.png", "formation_state.png",
                           "adaptive_parameters.png", "commands.png", "speeds.png"}) {
    const fs::path path = dir_ / "plots" / name;
    ASSERT_TRUE(fs::exists(path)) << path;
    EXPECT_NE(std::find(written.begin(), written.end(), fs::absolute(path).string()), written.end()) << path;
    const Image im = ReadPng(path.string());
    EXPECT_GE(im.width, 800) << name;
    EXPECT_GE(im.height, 500) << name;
    std::set<int> colours;
    for (std::size_t i = 0; i < im.rgb.size(); i += 3 * 97)
      colours.insert(im.rgb[i] << 16 | im.rgb[i + 1] << 8 | im.rgb[i + 2]);
    EXPECT_GT(colours.size(), 10u) << name << " looks blank";
  }
  for (const auto& e : fs::directory_iterator(dir_ / "plots")) EXPECT_NE(e.path().extension(), ".tmp");
}

TEST_F(Plots, AMissingInterpreterOrBadLogIsAnErrorWithTheReason) {
  PlotOptions o;
  o.python = "/nonexistent/python3";
  try {
    PlotRun(dir_.string(), o);
    FAIL();
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("python3-matplotlib"), std::string::npos) << e.what();
  }
  std::ofstream(dir_ / "log.csv") << "t,r1.x\n0,zero\n";
  try {
    PlotRun(dir_.string(), PlotOptions{});
    FAIL();
  } catch (const RenderError& e) {
    const std::string what = e.what();
    if (what.find("matplotlib is missing") != std::string::npos) GTEST_SKIP() << what;
    EXPECT_NE(what.find("expected a number, found 'zero'"), std::string::npos) << what;
  }
  EXPECT_THROW(PlotRun((dir_ / "nowhere").string(), PlotOptions{}), RenderError);
}

}  // namespace
}  // namespace formation::render
