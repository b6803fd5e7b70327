#include "render_command.h"

#include <map>

#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>

#include "formation/render/log_replay.h"
#include "formation/render/render_error.h"
#include "formation/render/robot_visuals.h"
#include "formation/render/run_log.h"
#include "formation/worlds/input.h"
#include "formation/worlds/run_folder.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// The world file that summary.json says the run came from ("" if none).
std::string SummaryWorld(const fs::path& dir) {
  const std::optional<std::string> text = TryReadInputFile((dir / "summary.json").string(), kMaxInputFileBytes, nullptr);
  if (!text) return "";
  try {
    const nlohmann::json j = nlohmann::json::parse(*text);
    if (j.contains("world") && j["world"].is_string()) return j["world"].get<std::string>();
  } catch (const std::exception&) {
  }
  return "";
}

}  // namespace

void AddRenderOptions(CLI::App& c, RenderOptions& o) {
  o.command = &c;
  c.add_option("--world", o.world, "World file of the run (default: DIR/world.yaml)");
  c.add_option("--out,-o", o.out_dir, "Output folder (default: DIR)");
  c.add_option("--width", o.width, "Image width, pixels")->check(CLI::Range(16, 8192));
  c.add_option("--height", o.height, "Image height, pixels")->check(CLI::Range(16, 8192));
  c.add_option("--samples", o.samples, "Multisample anti-aliasing samples (0: none)")->check(CLI::Range(0, 16));
  c.add_option("--fps", o.fps, "Video frame rate")->check(CLI::PositiveNumber);
  c.add_option("--speed", o.speed, "Simulated seconds per second of video")->check(CLI::PositiveNumber);
  c.add_flag("!--no-video", o.video, "No video.mp4");
  c.add_flag("!--no-plots", o.plots, "No plots/*.png");
  c.add_flag("!--no-snapshots", o.snapshots, "No snapshot_final.png / snapshot_chase_final.png");
  c.add_flag("--require-video", o.require_video, "Fail when ffmpeg is missing instead of skipping the video");
  c.add_option("--snapshot", o.snapshot_times, "Also write snapshot_t<T>.png at simulated time T, s (repeatable)");
  c.add_option("--camera", o.camera, "Video camera: follow, whole or chase")
      ->check(CLI::IsMember({"follow", "whole", "chase"}));
  c.add_option("--robot-model", o.robot_model, "Robots drawn as: auto, disc or turtlebot3_burger")
      ->check(CLI::IsMember({"auto", "disc", "turtlebot3_burger"}));
  c.add_option("--robot-radius", o.robot_radius, "Disc radius (default: from the formation's size)");
  c.add_option("--trail", o.trail_seconds, "Trail length, s (0: whole paths)");
  c.add_option("--ffmpeg", o.ffmpeg, "The ffmpeg program");
  c.add_flag("--quiet,-q", o.quiet, "Print nothing but errors");
}

namespace {

// The world file's `render:` settings under the command line's flags.
RenderOptions WithWorldSettings(RenderOptions o, const RenderSettings& w) {
  auto given = [&](const char* flag) { return o.command && o.command->count(flag) > 0; };
  if (w.width && !given("--width")) o.width = *w.width;
  if (w.height && !given("--height")) o.height = *w.height;
  if (w.fps && !given("--fps")) o.fps = *w.fps;
  if (w.speed && !given("--speed")) o.speed = *w.speed;
  if (w.camera && !given("--camera")) o.camera = *w.camera;
  if (w.video && !given("--no-video")) o.video = *w.video;
  if (w.plots && !given("--no-plots")) o.plots = *w.plots;
  if (w.trail && !given("--trail")) o.trail_seconds = *w.trail;
  if (!given("--snapshot")) o.snapshot_times.insert(o.snapshot_times.end(), w.snapshots.begin(), w.snapshots.end());
  return o;
}

}  // namespace

int RenderCommand(const std::string& log_dir, const RenderOptions& given_options) {
  RenderOptions options = given_options;
  try {
    const fs::path dir(log_dir);
    const std::string out = options.out_dir.empty() ? log_dir : options.out_dir;
    // Each picture is written atomically on its own; the folder's lock keeps
    // a run from replacing the folder while they are added to it.
    const RunFolderLock lock(out);
    const render::RunLog log = render::ReadRunLog((dir / "log.csv").string());

    // The world: given, else the copy in the run folder, else the file the summary names.
    std::string world_path = options.world;
    std::error_code ec;
    if (world_path.empty() && fs::is_regular_file(dir / "world.yaml", ec)) world_path = (dir / "world.yaml").string();
    const std::string summary_world = SummaryWorld(dir);
    if (world_path.empty() && !summary_world.empty() && fs::is_regular_file(summary_world, ec))
      world_path = summary_world;
    std::optional<WorldSpec> world;
    if (!world_path.empty()) {
      world = LoadWorldFile(world_path, LoadOptions{.allow_large = true});  // the run is done: its length is no work here
      options = WithWorldSettings(options, world->render);
    } else {
      std::fprintf(stderr,
                   "formation: warning: %s has no world.yaml (and --world was not given): drawing the robots "
                   "from the log only, without desired positions, sensors or roles\n",
                   log_dir.c_str());
    }

    render::ReplayOptions ro;
    ro.renderer.width = options.width;
    ro.renderer.height = options.height;
    ro.renderer.samples = options.samples;
    ro.fps = options.fps;
    ro.speed = options.speed;
    ro.video = options.video;
    ro.require_video = options.require_video;
    ro.plots = options.plots;
    ro.snapshots = options.snapshots;
    ro.snapshot_times = options.snapshot_times;
    ro.video_camera = options.camera == "chase"   ? render::ReplayOptions::VideoCamera::kChase
                      : options.camera == "whole" ? render::ReplayOptions::VideoCamera::kWhole
                                                  : render::ReplayOptions::VideoCamera::kFollow;
    ro.robot_radius = options.robot_radius;
    ro.trail_seconds = options.trail_seconds;
    ro.ffmpeg = options.ffmpeg;
    ro.progress = !options.quiet && isatty(2);  // a progress line only on a terminal
    if (!summary_world.empty()) ro.title = fs::path(summary_world).filename().string();

    // Robot looks: TurtleBot3 burger meshes when asked; with auto, for the
    // robots a physics world names turtlebot3_burger, and on the kinematic
    // engine when the meshes are at hand and the formation is on the
    // burger's scale. Other robots are discs.
    if (options.robot_model != "disc") {
      const std::string tb3 = render::FindTurtlebot3Dir();
      const double radius = render::LogScene(log, world ? &*world : nullptr, ro).robot_radius();
      const bool metric = radius >= 0.02 && radius <= 0.5;  // desired distances of 0.2 .. 5 m
      const bool forced = options.robot_model == "turtlebot3_burger";
      if (forced && tb3.empty())
        throw render::RenderError(
            "--robot-model turtlebot3_burger: the TurtleBot3 meshes were not found (set FORMATION_TURTLEBOT3_DIR to "
            "the folder holding meshes/bases/burger_base.stl)");
      std::vector<std::string> burgers;
      if (world) {
        for (const RobotSpec& r : world->robots) {
          if (r.obstacle) continue;
          const bool named = r.physical && r.physical->urdf == "turtlebot3_burger";
          if (forced || named || (!r.physical && metric)) burgers.push_back(r.body.name);
        }
      } else if (forced || metric) {
        for (const render::RunLog::Column& c : log.columns)
          if (c.name.size() > 2 && c.name.compare(c.name.size() - 2, 2, ".x") == 0)
            burgers.push_back(c.name.substr(0, c.name.size() - 2));
      }
      if (!tb3.empty() && !burgers.empty()) {
        const std::vector<render::MeshPart> burger = render::Turtlebot3BurgerVisual(tb3);
        for (const std::string& name : burgers) ro.visuals[name] = burger;
      }
      // Every other robot a physics world names by URDF: drawn from that URDF's visuals.
      if (world) {
        std::map<std::string, std::vector<render::MeshPart>> by_urdf;
        for (const RobotSpec& r : world->robots) {
          if (r.obstacle || !r.physical || ro.visuals.count(r.body.name)) continue;
          const std::string& urdf = r.physical->urdf;
          try {
            if (!by_urdf.count(urdf)) {
              std::string path = urdf;
              if (urdf == "turtlebot3_waffle_pi") path = TurtleBot3UrdfPath(TurtleBot3Model::kWafflePi);
              else if (urdf == "turtlebot3_burger") path = TurtleBot3UrdfPath(TurtleBot3Model::kBurger);
              else if (fs::path(urdf).is_relative() && !summary_world.empty())
                path = (fs::path(summary_world).parent_path() / urdf).string();  // as the run resolved it
              UrdfOptions load;
              load.load_collision_meshes = false;
              const auto model = LoadRobotModel(path, load);
              by_urdf[urdf] = render::UrdfVisual(*model, FindDrive(*model));
            }
            ro.visuals[r.body.name] = by_urdf[urdf];
          } catch (const std::exception& e) {
            std::fprintf(stderr, "formation: warning: %s drawn as a disc: %s\n", r.body.name.c_str(), e.what());
          }
        }
      }
    }

    const render::ReplayResult result = render::ReplayLog(log, world ? &*world : nullptr, out, ro);
    if (!options.quiet) {
      std::printf("%s: %zu files in %.1f s (drawing %.1f s, video encoding %.1f s, plots %.1f s)\n", out.c_str(),
                  result.written.size(), result.wall_seconds, result.render_seconds, result.encode_seconds,
                  result.plot_seconds);
      for (const std::string& f : result.written) std::printf("  %s\n", f.c_str());
      std::fflush(stdout);
    }
    for (const std::string& s : result.skipped) std::fprintf(stderr, "formation: warning: %s\n", s.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace formation
