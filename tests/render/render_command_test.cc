// `formation render LOG_DIR` as cli/render_command.h runs it: a run folder
// with its world copy gets snapshots, video and plots; a folder without a
// log is an error, one without a world still gets pictures. Stopped at any
// step, `formation run --render --mcap` leaves the old folder or the new one,
// and `render` / `export` of a folder leave each file old or new.
#include "render_command.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "formation/render/camera.h"
#include "formation/render/image.h"
#include "formation/render/log_replay.h"
#include "formation/render/run_log.h"
#include "formation/render/video_writer.h"
#include "formation/worlds/run.h"
#include "formation/worlds/world_file.h"
#include "export_command.h"
#include "../worlds/folder_files.h"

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


// Outputs under faults. Every write runs in a child process, stopped dead
// (as by kill -9) after step k of its writing; the renderer is never started
// in the test's own process, so each child starts it afresh.
using test::Beside;
using test::Files;
using test::Slurp;
using test::Tree;

constexpr int kStopped = 3;

// `write` in a child process: 0 when it returned, 1 when it threw, kStopped
// when `stop_at` (>= 0) was reached: the child's steps are counted across
// every writer it opens, and it ends there with no cleanup of any kind.
int InChild(const std::function<void(RunFolderWriter::StepHook)>& write, int stop_at = -1) {
  const pid_t pid = fork();
  if (pid == 0) {
    int steps = 0;
    try {
      write([&steps, stop_at](int, std::string_view) {
        if (steps++ == stop_at) _exit(kStopped);
      });
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      _exit(1);
    }
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Whether an OpenGL library is loaded in this process (an earlier test of the
// same program drew something): its threads do not survive a fork, and a
// child drawing again would wait on them for ever.
bool RendererStartedHere() {
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);)
    for (const char* gl : {"libOSMesa", "libEGL", "libGLX", "libOpenGL", "libGL."})
      if (line.find(gl) != std::string::npos) return true;
  return false;
}

class OutputFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    if (RendererStartedHere()) {
      // This test alone, in a fresh process of this program (as CTest runs each test).
      const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
      const std::string command = fs::read_symlink("/proc/self/exe").string() + " --gtest_filter=" +
                                  test->test_suite_name() + "." + test->name() + " 2>&1";
      std::FILE* pipe = popen(command.c_str(), "r");
      ASSERT_TRUE(pipe);
      std::string output;
      char buffer[4096];
      for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
      const int status = pclose(pipe);
      ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
      GTEST_SKIP() << "passed in a process of its own";
    }
    dir_ = fs::temp_directory_path() /
           ("formation_output_faults_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    render_.width = 96;
    render_.height = 64;
    render_.samples = 0;
    render_.fps = 4;
    render_.plots = false;  // matplotlib takes seconds a call; the plots are files like the others
    render_.video = !render::FindProgram("ffmpeg").empty();
    render_.robot_model = "disc";
    render_.quiet = true;
    export_.mcap = true;
    export_.quiet = true;
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  // `formation run --render --mcap` as the command runs it: the run of
  // `duration` seconds, its pictures and video, run.mcap and its layout.
  void RunWithOutputs(const fs::path& out, double duration, RunFolderWriter::StepHook hook) const {
    WorldSpec world = ParseWorld(kWorld, "cmd.yaml");
    world.duration = duration;
    RunOptions run;
    run.out_dir = out.string();
    run.progress = false;
    run.after_step = std::move(hook);
    run.before_commit = [this](RunFolderWriter& w) {
      RenderInto(w.staging_dir(), w, render_);
      ExportInto(w.staging_dir(), w, export_);
    };
    RunWorld(world, run);
  }
  fs::path dir_;
  RenderOptions render_;
  ExportOptions export_;
};

// A run with --render and --mcap, stopped after any step of its writing
// (the log, the pictures, the video, run.mcap, the commit): the folder is
// the whole previous run with its own pictures and run.mcap, or the whole new one.
TEST_F(OutputFaults, ARunWithPicturesAndMcapStoppedAnywhereIsTheOldRunOrTheNew) {
  const fs::path old_dir = dir_ / "old", new_dir = dir_ / "new", out = dir_ / "out";
  auto old_run = [&](const fs::path& at) { return [&, at](RunFolderWriter::StepHook h) { RunWithOutputs(at, 1.0, h); }; };
  auto new_run = [&](const fs::path& at) { return [&, at](RunFolderWriter::StepHook h) { RunWithOutputs(at, 1.5, h); }; };
  ASSERT_EQ(InChild(old_run(old_dir)), 0);
  ASSERT_EQ(InChild(new_run(new_dir)), 0);
  const Files old_result = Tree(old_dir), new_result = Tree(new_dir);
  ASSERT_TRUE(old_result.count("foxglove_layout.json"));  // the same for both
  for (const char* f : {"log.csv", "snapshot_final.png", "snapshot_chase_final.png", "run.mcap"}) {
    ASSERT_TRUE(old_result.count(f)) << f;
    ASSERT_NE(old_result.at(f), new_result.at(f)) << f;
  }
  // The same run gives the same bytes: a repeat is the result, not a mix.
  ASSERT_EQ(InChild(new_run(dir_ / "again")), 0);
  ASSERT_EQ(Tree(dir_ / "again"), new_result);
  bool saw_old = false, saw_new = false;
  int k = 0;
  for (;; ++k) {
    SCOPED_TRACE("stopped after step " + std::to_string(k));
    fs::remove_all(out);
    ASSERT_EQ(InChild(old_run(out)), 0);
    const int code = InChild(new_run(out), k);
    if (code == 0) break;  // past the last step
    ASSERT_EQ(code, kStopped);
    const Files now = Tree(out);
    EXPECT_TRUE(now == old_result || now == new_result) << now.size() << " files";
    saw_old |= now == old_result;
    saw_new |= now == new_result;
    // The next writer finds what this one left and removes it.
    ASSERT_EQ(InChild(new_run(out)), 0);
    EXPECT_EQ(Tree(out), new_result);
    EXPECT_TRUE(Beside(out).empty());
  }
  EXPECT_GE(k, 13) << "the run's 9 steps, 2 snapshots, run.mcap and its layout";
  EXPECT_TRUE(saw_old && saw_new);
}

// `formation render DIR` and `formation export DIR --mcap` of a finished
// run, stopped after any step: every file of the folder is there, each its
// previous version or its new one (never removed first), the run's own files
// untouched, nothing temporary inside; the next render removes what was left beside it.
TEST_F(OutputFaults, RenderAndExportOfAFolderStoppedAnywhereKeepEachFileWhole) {
  const fs::path made = dir_ / "made", out = dir_ / "out";
  ASSERT_EQ(InChild([&](RunFolderWriter::StepHook h) { RunWithOutputs(made, 1.5, h); }), 0);
  const Files old_result = Tree(made);
  RenderOptions again = render_;
  again.width = 80;  // other pictures
  ExportOptions other = export_;
  other.scene_rate = 4;  // another run.mcap
  auto update_at = [&](const fs::path& at) {
    return [&, at](RunFolderWriter::StepHook h) {
      again.after_step = h;
      other.after_step = h;
      if (RenderCommand(at.string(), again) != 0) throw std::runtime_error("render failed");
      if (ExportCommand(at.string(), other) != 0) throw std::runtime_error("export failed");
    };
  };
  const auto update = update_at(out);
  fs::copy(made, dir_ / "new", fs::copy_options::recursive);
  ASSERT_EQ(InChild(update_at(dir_ / "new")), 0);
  const Files new_result = Tree(dir_ / "new");
  ASSERT_EQ(new_result.size(), old_result.size());
  for (const char* f : {"snapshot_final.png", "snapshot_chase_final.png", "run.mcap"})
    ASSERT_NE(old_result.at(f), new_result.at(f)) << f;
  bool saw_old = false, saw_new = false, saw_mixed = false;
  int k = 0;
  for (;; ++k) {
    SCOPED_TRACE("stopped after step " + std::to_string(k));
    fs::remove_all(out);
    fs::copy(made, out, fs::copy_options::recursive);
    const int code = InChild(update, k);
    if (code == 0) break;
    ASSERT_EQ(code, kStopped);
    const Files now = Tree(out);
    ASSERT_EQ(now.size(), old_result.size());  // nothing missing, nothing temporary
    for (const auto& [name, contents] : now) {
      ASSERT_TRUE(old_result.count(name)) << name;
      EXPECT_TRUE(contents == old_result.at(name) || contents == new_result.at(name)) << name;
    }
    for (const char* f : {"log.csv", "summary.json", "world.yaml"}) EXPECT_EQ(now.at(f), old_result.at(f));
    saw_old |= now == old_result;
    saw_new |= now == new_result;
    saw_mixed |= now != old_result && now != new_result;
    ASSERT_EQ(InChild(update), 0);
    EXPECT_EQ(Tree(out), new_result);
    EXPECT_TRUE(Beside(out).empty());
  }
  EXPECT_GE(k, 10) << "render: temporary folder, snapshots, flush, renames; export the same";
  EXPECT_TRUE(saw_old && saw_new && saw_mixed);
}

}  // namespace
}  // namespace formation
