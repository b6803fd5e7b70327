#include "render_command.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "formation/render/log_replay.h"
#include "formation/render/render_error.h"
#include "formation/render/robot_visuals.h"
#include "formation/render/run_log.h"
#include "formation/robots/shipped.h"
#include "formation/robots/urdf.h"
#include "formation/worlds/input.h"
#include "formation/worlds/output_budget.h"
#include "formation/worlds/robot_files.h"
#include "formation/worlds/run_folder.h"
#include "formation/worlds/world_file.h"
#include "trust_flags.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// summary.json's record of the world file: as given on the command line
// ("world") and, when the run recorded it, its absolute path ("world_path").
struct SummaryWorld {
  std::string as_given, absolute;
};
// A folder without summary.json records nothing; one that has it must hold
// a JSON object whose "world" and "world_path", when present, are strings
// (else a one-line error naming the file).
constexpr std::size_t kMaxSummaryBytes = std::size_t{64} << 20;
SummaryWorld ReadSummaryWorld(const fs::path& dir) {
  SummaryWorld w;
  const std::string path = (dir / "summary.json").string();
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) return w;
  const std::string text = ReadInputFile(path, "run summary", kMaxSummaryBytes, InputLinks::kRefuse);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw std::runtime_error(path + ": expected a run summary, a JSON object");
  auto text_of = [&](const char* key, std::string& out) {
    if (!j.contains(key)) return;
    if (!j[key].is_string()) throw std::runtime_error(path + ": " + key + ": expected a string (a world file's path)");
    out = j[key].get<std::string>();
  };
  text_of("world", w.as_given);
  text_of("world_path", w.absolute);
  return w;
}

bool IsFile(const std::string& path) {
  std::error_code ec;
  return !path.empty() && fs::is_regular_file(path, ec);
}

std::string Folder(const std::string& file) {
  const fs::path p = fs::absolute(file).lexically_normal();
  return p.parent_path().string();
}

// Whether `path`, links resolved, lies inside one of `folders` (links resolved too).
bool InsideAny(const std::string& path, const std::vector<std::string>& folders) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) return false;
  for (const std::string& folder : folders) {
    const fs::path f = fs::weakly_canonical(fs::absolute(folder), ec);
    if (ec || f.empty()) continue;
    const fs::path rel = p.lexically_relative(f);
    if (!rel.empty() && *rel.begin() != "..") return true;
  }
  return false;
}

// The run folder and the folders the user allowed: --allow-folder, then FORMATION_ALLOW_FOLDERS.
std::vector<std::string> TrustedFolders(const fs::path& dir, const std::vector<std::string>& allow_folders) {
  std::vector<std::string> folders{dir.string()};
  folders.insert(folders.end(), allow_folders.begin(), allow_folders.end());
  if (const char* env = std::getenv(kAllowFoldersVariable)) {
    const std::string dirs = env;
    for (std::size_t start = 0; start <= dirs.size();) {
      const std::size_t end = std::min(dirs.find(':', start), dirs.size());
      if (end > start) folders.push_back(dirs.substr(start, end - start));
      start = end + 1;
    }
  }
  return folders;
}

// A path from a file of someone else's, for a message: bytes that are not
// printable ASCII (terminal escapes) as \xNN.
std::string Printable(const std::string& text) {
  std::string out;
  for (const unsigned char c : text) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  return out;
}


}  // namespace

void AddRenderOptions(CLI::App& c, RenderOptions& o) {
  o.command = &c;
  c.add_option("--world", o.world, "World file of the run (default: DIR/world.yaml)");
  c.add_option("--out,-o", o.out_dir, "Output folder (default: DIR)");
  AddAllowFolderFlag(c, o.allow_folders);
  c.add_flag("--allow-large", o.allow_large,
             "Accept pictures and video estimated to take more than " + BytesText(kLargeOutputBytes));
  c.add_option("--width", o.width, "Image width, pixels")->check(CLI::Range(16, 8192));
  c.add_option("--height", o.height, "Image height, pixels")->check(CLI::Range(16, 8192));
  c.add_option("--samples", o.samples, "Multisample anti-aliasing samples (0: none)")->check(CLI::Range(0, 16));
  c.add_option("--fps", o.fps, "Video frame rate")->check(CLI::PositiveNumber);
  c.add_option("--speed", o.speed, "Simulated seconds per second of video")->check(CLI::PositiveNumber);
  c.add_flag("!--no-video", o.video, "No video.mp4");
  c.add_flag("!--no-plots", o.plots, "No plots/");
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
  AddRunRenderOptions(c, o);
  c.add_flag("--quiet,-q", o.quiet, "Print nothing but errors");
}

void AddRunRenderOptions(CLI::App& c, RenderOptions& o) {
  c.add_option("--gl", o.gl, "OpenGL backend: auto (OSMesa if it loads, else EGL), osmesa or egl")
      ->check(CLI::IsMember({"auto", "osmesa", "egl"}));
  c.add_option("--plot-format", o.plot_format, "Plot files: png, pdf and/or svg, comma-separated (e.g. png,pdf,svg)");
  c.add_option("--plot-size", o.plot_size,
               "Plot size: screen, one-column (3.5 in wide) or two-column (7.16 in wide), for papers")
      ->check(CLI::IsMember({"screen", "one-column", "two-column"}));
}

RunWorldFile FindRunWorld(const std::string& log_dir, const std::string& given,
                          const std::vector<std::string>& allow_folders) {
  const fs::path dir(log_dir);
  const SummaryWorld summary = ReadSummaryWorld(dir);
  RunWorldFile w;
  // The original file: its absolute path as the run recorded it, else the
  // name it was given (found when the working directory is the run's).
  // Only its folder is used unread (where a copy's relative paths resolve;
  // what is read from there is confined by the folders the user allowed).
  std::string original;
  if (IsFile(summary.absolute)) original = summary.absolute;
  else if (IsFile(summary.as_given)) original = summary.as_given;
  if (!summary.as_given.empty()) w.title = fs::path(summary.as_given).filename().string();
  const std::string copy = (dir / "world.yaml").string();
  std::error_code ec;
  if (!given.empty()) {
    w.path = given;
    w.base_dir = Folder(given);
    w.given = true;
  } else if (fs::exists(fs::symlink_status(copy, ec))) {  // a link or a FIFO there is read, and refused
    w.path = copy;
    w.base_dir = original.empty() ? Folder(w.path) : Folder(original);
  } else if (!original.empty() && InsideAny(original, TrustedFolders(dir, allow_folders))) {
    w.path = original;
    w.base_dir = Folder(original);
  } else if (!original.empty()) {
    w.refused = (dir / "summary.json").string() + " names the world file '" + Printable(original) +
                "', outside the run folder and the folders allowed (--allow-folder): not read";
  }
  return w;
}

WorldSpec LoadRunWorld(const RunWorldFile& found, const LoadOptions& options) {
  if (found.given) return LoadWorldFile(found.path, options);
  return ParseWorld(ReadInputFile(found.path, "world file", kMaxInputFileBytes, InputLinks::kRefuse), found.path,
                    options);
}

std::string NoWorldWarning(const std::string& shown_dir, const RunWorldFile& found, const char* what) {
  return "formation: warning: " + shown_dir + " has no world.yaml (and --world was not given" +
         (found.refused.empty() ? "" : "; " + found.refused) + "): " + what +
         " the robots from the log only, without desired positions, sensors or roles";
}

std::map<std::string, std::vector<render::MeshPart>> RobotLooks(const render::RunLog& log, const WorldSpec* world,
                                                                const std::string& base_dir,
                                                                const std::string& robot_model, double robot_radius) {
  std::map<std::string, std::vector<render::MeshPart>> visuals;
  if (robot_model == "disc") return visuals;
  // TurtleBot3 burger meshes when asked; with auto, for the robots a physics
  // world names turtlebot3_burger, and on the kinematic engine when the
  // meshes are at hand and the formation is on the burger's scale.
  const std::string tb3 = render::FindTurtlebot3Dir();
  render::ReplayOptions scale;
  scale.robot_radius = robot_radius;
  const double radius = render::LogScene(log, world, scale).robot_radius();
  const bool metric = radius >= 0.02 && radius <= 0.5;  // desired distances of 0.2 .. 5 m
  const bool forced = robot_model == "turtlebot3_burger";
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
    for (const std::string& name : burgers) visuals[name] = burger;
  }
  if (!world) return visuals;
  // Every other robot a physics world names by URDF: drawn from that URDF's
  // visuals, its meshes found as the run found them (package_path, resolved
  // against the world file's folder; then FORMATION_PACKAGE_PATH, the URDF's
  // ancestors and the shipped packages).
  // The world's paths as the run resolved them: against the original world
  // file's folder (a run folder's world.yaml may be a verbatim copy).
  WorldSpec located = *world;
  located.source = (fs::path(base_dir) / fs::path(world->source).filename()).string();
  UrdfOptions load = WorldUrdfOptions(located);
  load.load_visual_meshes = true;
  load.load_collision_meshes = false;
  std::map<std::string, std::vector<render::MeshPart>> by_urdf;
  for (std::size_t index = 0; index < world->robots.size(); ++index) {
    const RobotSpec& r = world->robots[index];
    if (r.obstacle || !r.physical || visuals.count(r.body.name)) continue;
    const std::string& urdf = r.physical->urdf;
    try {
      if (!by_urdf.count(urdf)) {
        std::string path;
        if (const auto shipped = FindShippedRobot(urdf)) path = TurtleBot3UrdfPath(*shipped);
        else if (urdf.rfind("package://", 0) == 0) path = ResolveResource(urdf, base_dir, load);
        else path = WorldUrdfPath(located, index);  // as the run resolved it
        const auto model = LoadRobotModel(path, load);
        by_urdf[urdf] = render::UrdfVisual(*model, FindDrive(*model));
      }
      visuals[r.body.name] = by_urdf[urdf];
    } catch (const std::exception& e) {
      std::fprintf(stderr, "formation: warning: %s drawn as a disc: %s\n", r.body.name.c_str(), e.what());
    }
  }
  return visuals;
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

// "png,pdf" -> {"png", "pdf"}; throws on anything else.
std::vector<std::string> PlotFormats(const std::string& list) {
  std::vector<std::string> formats;
  std::stringstream in(list);
  std::string f;
  while (std::getline(in, f, ',')) {
    if (f.empty()) continue;
    if (f != "png" && f != "pdf" && f != "svg")
      throw render::RenderError("--plot-format: '" + f + "': expected png, pdf or svg (comma-separated)");
    if (std::find(formats.begin(), formats.end(), f) == formats.end()) formats.push_back(f);
  }
  if (formats.empty()) throw render::RenderError("--plot-format: expected png, pdf or svg (comma-separated)");
  return formats;
}

}  // namespace

// The pictures, video and plots are held to the output budget as `run
// --render` is (output_budget.h): a finished run's folder, perhaps someone
// else's, sets their number and size through its log's length and its
// world's `render:`.
void CheckRenderBudget(const render::RunLog& log, const WorldSpec* world, const RenderOptions& o,
                       const std::string& where) {
  OutputExtras extras;
  extras.render = true;
  extras.video = o.video;
  extras.width = o.width;
  extras.height = o.height;
  extras.fps = o.fps;
  extras.speed = o.speed;
  extras.pictures = o.snapshots ? 2 * (1 + static_cast<int>(o.snapshot_times.size())) : 0;
  extras.plot_formats = 1 + static_cast<int>(std::count(o.plot_format.begin(), o.plot_format.end(), ','));
  const std::vector<double>& t = log.t();
  OutputEstimate estimate;
  estimate.render_bytes = EstimateRenderBytes(t.empty() ? 0.0 : t.back(), world ? world->links.size() : 0, extras);
  CheckOutputBudget(estimate, o.allow_large, where + ": ",
                    "lower --fps, --width or --height, raise --speed or pass --no-video");
}

render::ReplayResult RenderInto(const std::string& log_dir, RunFolderWriter& out, const RenderOptions& given_options) {
  RenderOptions options = given_options;
  try {
    const fs::path dir(log_dir);
    const render::RunLog log = render::ReadRunLog((dir / "log.csv").string());
    const RunWorldFile found = FindRunWorld(log_dir, options.world, options.allow_folders);
    std::optional<WorldSpec> world;
    if (!found.path.empty()) {
      // The run is done: its length is no work here, and its laws are not run again (a plugin's
      // path, relative to the original world file, need not resolve from this copy).
      // Its files are read only from the folders the user allowed.
      world = LoadRunWorld(found, LoadOptions{.allow_large = true, .load_plugins = false,
                                              .allow_folders = options.allow_folders, .confine_keys = false});
      options = WithWorldSettings(options, world->render);
    } else {
      std::fprintf(stderr, "%s\n", NoWorldWarning(out.Shown(log_dir), found, "drawing").c_str());
    }

    CheckRenderBudget(log, world ? &*world : nullptr, options, out.Shown(log_dir));

    render::ReplayOptions ro;
    ro.renderer.width = options.width;
    ro.renderer.height = options.height;
    ro.renderer.samples = options.samples;
    ro.renderer.backend = render::ParseGlBackend(options.gl);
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
    ro.plot.formats = PlotFormats(options.plot_format);
    ro.plot.size = options.plot_size;
    if (!found.title.empty()) ro.title = found.title;
    ro.visuals = RobotLooks(log, world ? &*world : nullptr, found.base_dir, options.robot_model, options.robot_radius);

    render::ReplayResult result = render::ReplayLog(log, world ? &*world : nullptr, out.staging_dir(), ro);
    for (std::string& f : result.written) {
      const std::string name = fs::path(f).lexically_relative(out.staging_dir()).string();
      out.Add(name);
      f = out.FinalPath(name);
    }
    for (std::string& s : result.skipped) s = out.Shown(s);
    return result;
  } catch (const std::exception& e) {
    throw std::runtime_error(out.Shown(e.what()));
  }
}

void PrintRendered(const std::string& out_dir, const render::ReplayResult& result, bool quiet) {
  if (!quiet) {
    std::printf("%s: %zu files in %.1f s (drawing %.1f s, waiting for the video encoder %.1f s, plots %.1f s; "
                "the encoder's processor time %.1f s, beside the drawing)\n",
                out_dir.c_str(), result.written.size(), result.wall_seconds, result.render_seconds,
                result.encode_seconds, result.plot_seconds, result.encoder_cpu_seconds);
    for (const std::string& f : result.written) std::printf("  %s\n", f.c_str());
    std::fflush(stdout);
  }
  for (const std::string& s : result.skipped) std::fprintf(stderr, "formation: warning: %s\n", s.c_str());
}

std::optional<RunFolderLock> LockSourceFolder(const std::string& log_dir, const std::string& out_dir) {
  std::error_code ec;
  // A folder that is not there is an error before anything is made beside it.
  if (!fs::is_directory(log_dir, ec))
    throw std::runtime_error((fs::path(log_dir) / "log.csv").string() + ": cannot open the log (no folder " +
                             log_dir + ")");
  const fs::path a = fs::absolute(log_dir).lexically_normal(), b = fs::absolute(out_dir).lexically_normal();
  if (fs::equivalent(a, b, ec) || a == b) return std::nullopt;  // the writer's lock is the folder's
  return std::optional<RunFolderLock>(std::in_place, log_dir);
}

int RenderCommand(const std::string& log_dir, const RenderOptions& options) {
  const std::string out_dir = options.out_dir.empty() ? log_dir : options.out_dir;
  return AddToRunFolder(
      log_dir, out_dir, options.after_step, [&](RunFolderWriter& out) { return RenderInto(log_dir, out, options); },
      [&](const render::ReplayResult& result) { PrintRendered(out_dir, result, options.quiet); });
}

}  // namespace formation
