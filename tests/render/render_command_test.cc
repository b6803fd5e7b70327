// `formation render LOG_DIR` as cli/render_command.h runs it: a run folder
// with its world copy gets snapshots, video and plots; a folder without a
// log is an error, one without a world still gets pictures.
#include "render_command.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formation/render/camera.h"
#include "formation/render/image.h"
#include "formation/render/log_replay.h"
#include "formation/render/run_log.h"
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

TEST_F(RenderCommandTest, TheGlBackendAndPlotFormatsAreChosenOnTheCommandLine) {
  CLI::App app;
  RenderOptions o;
  AddRenderOptions(app, o);
  app.parse("--gl egl --plot-format png,svg --plot-size one-column", false);
  EXPECT_EQ(o.gl, "egl");
  EXPECT_EQ(o.plot_format, "png,svg");
  EXPECT_EQ(o.plot_size, "one-column");
  EXPECT_THROW(app.parse("--gl vulkan", false), CLI::ValidationError);
  EXPECT_THROW(app.parse("--plot-size poster", false), CLI::ValidationError);

  std::ofstream(dir_ / "world.yaml") << kWorld;
  options_.gl = "egl";
  options_.video = false;
  options_.plot_format = "pdf";
  options_.robot_model = "disc";
  ASSERT_EQ(RenderCommand(dir_.string(), options_), 0);
  EXPECT_TRUE(fs::exists(dir_ / "snapshot_final.png"));
  EXPECT_TRUE(fs::exists(dir_ / "plots" / "formation_errors.pdf") || !fs::exists("/usr/bin/python3"));
  EXPECT_FALSE(fs::exists(dir_ / "plots" / "formation_errors.png"));
  options_.plot_format = "png,bmp";
  EXPECT_EQ(RenderCommand(dir_.string(), options_), 1);
}

// A box as an ASCII STL, centred on the origin.
std::string BoxStl(double sx, double sy, double sz) {
  const double x = sx / 2, y = sy / 2, z = sz / 2;
  const double v[8][3] = {{-x, -y, -z}, {x, -y, -z}, {x, y, -z}, {-x, y, -z}, {-x, -y, z}, {x, -y, z}, {x, y, z}, {-x, y, z}};
  const int faces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                            {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  std::ostringstream out;
  out << "solid box\n";
  for (const auto& f : faces) {
    out << " facet normal 0 0 0\n  outer loop\n";
    for (int k : f) out << "   vertex " << v[k][0] << " " << v[k][1] << " " << v[k][2] << "\n";
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid box\n";
  return out.str();
}

// A run on Bullet whose robot is a URDF found by a relative path, its mesh
// through the world's package_path (package://pkgbot/...), run from one
// folder and rendered from another: the robot is drawn from its mesh, in its
// URDF's white tinted towards its role colour (every part of it has a URDF
// colour), not as a disc.
TEST(RenderCommandFolders, AUrdfFoundThroughPackagePathIsDrawnFromAnyWorkingDirectory) {
  const fs::path root = fs::temp_directory_path() / "formation_render_command_folders";
  fs::remove_all(root);
  auto write = [&](const fs::path& relative, const std::string& text) {
    fs::create_directories((root / relative).parent_path());
    std::ofstream(root / relative) << text;
  };
  write("packages/pkgbot/meshes/body.stl", BoxStl(0.24, 0.16, 0.04));
  auto inertial = [](double mass) {
    return "<inertial><mass value=\"" + std::to_string(mass) +
           "\"/><inertia ixx=\"0.001\" iyy=\"0.001\" izz=\"0.001\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
  };
  auto wheel = [&](const std::string& name, double y, int axis) {
    return "<link name=\"" + name + "\">" + inertial(0.05) +
           "<visual><origin rpy=\"1.5707963 0 0\"/><geometry><cylinder radius=\"0.04\" length=\"0.02\"/></geometry>"
           "<material name=\"black\"/></visual>"
           "<collision><origin rpy=\"1.5707963 0 0\"/><geometry><cylinder radius=\"0.04\" length=\"0.02\"/></geometry>"
           "</collision></link><joint name=\"" + name + "_joint\" type=\"continuous\"><parent link=\"base\"/>"
           "<child link=\"" + name + "\"/><origin xyz=\"0 " + std::to_string(y) + " 0.04\"/><axis xyz=\"0 " +
           std::to_string(axis) + " 0\"/><limit effort=\"2\" velocity=\"20\"/></joint>";
  };
  write("packages/pkgbot/urdf/pkgbot.urdf",
        "<?xml version=\"1.0\"?><robot name=\"pkgbot\">"
        "<material name=\"white\"><color rgba=\"1 1 1 1\"/></material>"
        "<material name=\"black\"><color rgba=\"0.1 0.1 0.1 1\"/></material>"
        "<link name=\"base\">" + inertial(1.0) +
        "<visual><origin xyz=\"0 0 0.06\"/><geometry><mesh filename=\"package://pkgbot/meshes/body.stl\"/></geometry>"
        "<material name=\"white\"/></visual>"
        "<collision><origin xyz=\"0 0 0.06\"/><geometry><box size=\"0.24 0.16 0.04\"/></geometry></collision></link>" +
        wheel("left", 0.1, 1) + wheel("right", -0.1, -1) +
        "<link name=\"caster\">" + inertial(0.01) +
        "<visual><geometry><sphere radius=\"0.01\"/></geometry><material name=\"black\"/></visual>"
        "<collision><geometry><sphere radius=\"0.01\"/></geometry></collision></link>"
        "<joint name=\"caster_joint\" type=\"fixed\"><parent link=\"base\"/><child link=\"caster\"/>"
        "<origin xyz=\"-0.09 0 0.01\"/></joint></robot>");
  write("worlds/pkg.yaml", R"(
engine: bullet
time_step: 0.001
control_rate: 100
duration: 0.5
log_rate: 50
package_path: [../packages]
robots:
  - name: r1
    urdf: ../packages/pkgbot/urdf/pkgbot.urdf
    pose: [0, 0, 0]
    trajectory: {type: constant, v: 0.05, w: 0}
)");
  auto shell = [](const std::string& command) {
    const int status = std::system((command + " >/dev/null 2>&1").c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  const std::string cli = FORMATION_CLI;
  // Run from the root with relative paths; the run folder lies deeper than the world.
  // The packages sit beside the world's folder, not in it: the user allows them.
  ASSERT_EQ(shell("cd '" + root.string() + "' && " + cli + " run worlds/pkg.yaml --quiet --out runs/today/out"), 1);
  ASSERT_EQ(shell("cd '" + root.string() + "' && " + cli +
                  " run worlds/pkg.yaml --quiet --out runs/today/out --allow-folder packages"),
            0);
  const fs::path out = root / "runs" / "today" / "out";
  // Render from elsewhere.
  ASSERT_EQ(shell("cd / && " + cli + " render '" + out.string() +
                  "' --quiet --no-video --no-plots --width 320 --height 180 --samples 0 --allow-folder '" +
                  (root / "packages").string() + "'"),
            0);
  const render::Image image = render::ReadPng((out / "snapshot_final.png").string());
  // Where the robot is in that picture: the scene as the command built it.
  const render::RunLog log = render::ReadRunLog((out / "log.csv").string());
  const RunWorldFile found = FindRunWorld(out.string(), "");
  EXPECT_EQ(fs::path(found.base_dir), root / "worlds");
  const WorldSpec world =
      LoadWorldFile(found.path, LoadOptions{.allow_folders = {(root / "packages").string()}, .confine_keys = false});
  render::ReplayOptions ro;
  ro.visuals = RobotLooks(log, &world, found.base_dir, "auto", 0.0);
  ASSERT_EQ(ro.visuals.count("r1"), 1u) << "r1 drawn as a disc";
  const render::LogScene scenes(log, &world, ro);
  const render::RenderScene scene = scenes.At(scenes.t_end());
  const render::View view = render::ComputeView(scene, render::TopDownCamera{}, 320, 180);
  const Pose2 p = scenes.PoseAt(0, scenes.t_end());
  // On the box's top, 3 cm ahead of the axle: white tinted towards the role colour.
  const Eigen::Vector2d px = view.ToPixel({p.x + 0.03 * std::cos(p.theta), p.y + 0.03 * std::sin(p.theta), 0.08});
  const render::Rgb got = image.At(static_cast<int>(px.x()), static_cast<int>(px.y()));
  const render::Colour role = render::PaletteColour(0);
  auto tinted = [&](float c, float r) { return static_cast<int>(std::lround(255 * (c + (r - c) * render::kRoleTint))); };
  EXPECT_NEAR(got.r, tinted(1.0f, role.r), 3);
  EXPECT_NEAR(got.g, tinted(1.0f, role.g), 3);
  EXPECT_NEAR(got.b, tinted(1.0f, role.b), 3);
  fs::remove_all(root);
}

}  // namespace
}  // namespace formation
