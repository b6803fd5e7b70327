// `formation render LOG_DIR` as cli/render_command.h runs it: a run folder
// with its world copy gets snapshots, video and plots; a folder without a
// log is an error, one without a world still gets pictures.
#include "render_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "formation/render/video_writer.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

constexpr const char* kWorld = R"(
engine: kinematic
time_step: 0.01
duration: 1.5
log_rate: 50
robots:
  - name: r1
    pose: [0, 0, 0]
    trajectory: {type: circle, v: 0.2, radius: 2.0}
  - name: r2
    pose: [-0.5, 0.4, 0]
    d: 0.05
    sensor: {range_max: 1.5}
formation:
  - follower: r2
    leader: r1
    desired: {l: 0.5, psi: 2*pi/3}
    controller: {type: first_order, variant: lyapunov, lambda: [1, 1]}
)";

class RenderCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("formation_render_command_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    RunOptions run;
    run.out_dir = dir_.string();
    run.progress = false;
    RunWorld(ParseWorld(kWorld, "cmd.yaml"), run);
    options_.width = 320;
    options_.height = 180;
    options_.fps = 8;
    options_.quiet = true;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  RenderOptions options_;
};

TEST_F(RenderCommandTest, RendersARunFolderFromItsLogAndWorldCopy) {
  std::ofstream(dir_ / "world.yaml") << kWorld;  // what `formation run` leaves there
  options_.snapshot_times = {0.5};
  options_.robot_model = "disc";
  ASSERT_EQ(RenderCommand(dir_.string(), options_), 0);
  EXPECT_TRUE(fs::exists(dir_ / "snapshot_final.png"));
  EXPECT_TRUE(fs::exists(dir_ / "snapshot_chase_final.png"));
  EXPECT_TRUE(fs::exists(dir_ / "snapshot_t0.5.png"));
  if (!render::FindProgram("ffmpeg").empty()) {
    EXPECT_TRUE(fs::exists(dir_ / "video.mp4"));
  }
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "trajectories.png") || !fs::exists("/usr/bin/python3"));
}

TEST_F(RenderCommandTest, ANewOutputFolderAndNoWorldStillGivePictures) {
  options_.out_dir = (dir_ / "pictures").string();
  options_.video = false;
  options_.plots = false;
  ASSERT_EQ(RenderCommand(dir_.string(), options_), 0);  // warns: no world.yaml
  EXPECT_TRUE(fs::exists(dir_ / "pictures" / "snapshot_final.png"));
  EXPECT_FALSE(fs::exists(dir_ / "pictures" / "video.mp4"));
}

TEST_F(RenderCommandTest, AFolderWithoutALogFails) {
  EXPECT_EQ(RenderCommand((dir_ / "empty").string(), options_), 1);
  options_.world = (dir_ / "nonexistent.yaml").string();
  EXPECT_EQ(RenderCommand(dir_.string(), options_), 1);
}

TEST_F(RenderCommandTest, OptionsParseFromTheCommandLine) {
  CLI::App app;
  RenderOptions o;
  AddRenderOptions(app, o);
  app.parse("--fps 24 --speed 2 --no-video --snapshot 1 --snapshot 2.5 --camera chase --samples 0", false);
  EXPECT_EQ(o.fps, 24);
  EXPECT_EQ(o.speed, 2);
  EXPECT_FALSE(o.video);
  EXPECT_TRUE(o.plots);
  EXPECT_EQ(o.snapshot_times, (std::vector<double>{1.0, 2.5}));
  EXPECT_EQ(o.camera, "chase");
  EXPECT_EQ(o.samples, 0);
  EXPECT_THROW(app.parse("--camera sideways", false), CLI::ValidationError);
}

}  // namespace
}  // namespace formation
