// formation render LOG_DIR: pictures, video and plots of a finished run,
// re-rendered from DIR/log.csv and the world (DIR/world.yaml, the world as
// it ran, that `formation run` leaves there) without re-simulating. It holds
// the run folder's lock while it adds its files, each made beside the folder
// and renamed into it over the previous one (run_folder.h, Mode::kAddFiles).
//
// Wiring (cli/formation_main.cc, cli/CMakeLists.txt):
//   add render_command.cc to the formation executable, link formation::render;
//   std::string dir; RenderOptions ro;
//   CLI::App* render = app.add_subcommand("render", "Snapshots, video and plots of a run folder");
//   render->add_option("dir", dir, "Run folder (holds log.csv)")->required();
//   AddRenderOptions(*render, ro);
//   ... if (*render) return RenderCommand(dir, ro);
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "formation/render/log_replay.h"
#include "formation/render/run_log.h"
#include "formation/render/scene.h"
#include "formation/worlds/run_folder.h"
#include "formation/worlds/world_file.h"
#include "formation/worlds/world_spec.h"

namespace formation {

struct RenderOptions {
  std::string world;    // empty: LOG_DIR/world.yaml, then the world summary.json names
  std::string out_dir;  // empty: LOG_DIR
  int width = 1280;
  int height = 720;
  int samples = 4;      // multisample anti-aliasing (0: none)
  double fps = 30.0;
  double speed = 1.0;   // simulated seconds per second of video
  bool video = true;
  bool plots = true;
  bool snapshots = true;
  bool require_video = false;  // without ffmpeg: fail instead of skipping the video
  std::vector<double> snapshot_times;  // also snapshot_t<T>.png
  std::string camera = "follow";       // video camera: follow | whole | chase
  std::string robot_model = "auto";    // disc | turtlebot3_burger | auto (the world's burgers; metre-scale kinematic worlds)
  double robot_radius = 0.0;           // disc radius; 0: from the formation's size
  double trail_seconds = 0.0;          // 0: whole paths
  std::string ffmpeg = "ffmpeg";
  std::string gl = "auto";             // GL backend: auto | osmesa | egl
  std::string plot_format = "png";     // comma-separated: png, pdf, svg
  std::string plot_size = "screen";    // screen | one-column (3.5 in wide) | two-column (7.16 in wide)
  bool quiet = false;
  std::vector<std::string> allow_folders;  // --allow-folder: further folders URDFs and meshes are drawn from
  bool allow_large = false;  // --allow-large: pictures and video beyond the output budget (output_budget.h)
  // The command line these options came from (AddRenderOptions sets it): a
  // flag given there wins over the world file's `render:`; otherwise the
  // world's value, then the default above.
  const CLI::App* command = nullptr;
  RunFolderWriter::StepHook after_step;  // test seam (run_folder.h)
};

// Registers --world, --out, --width, --height, --samples, --fps, --speed,
// --no-video, --no-plots, --no-snapshots, --require-video, --snapshot T
// (repeatable), --camera, --robot-model, --robot-radius, --trail, --ffmpeg,
// --gl, --plot-format, --plot-size and --quiet on the subcommand.
void AddRenderOptions(CLI::App& command, RenderOptions& options);
// The options `formation run --render` passes on: --gl, --plot-format, --plot-size.
void AddRunRenderOptions(CLI::App& command, RenderOptions& options);

// A finished run's world: the file to read (`given`, else LOG_DIR/world.yaml,
// else the file summary.json names) and the folder its relative paths (URDFs,
// package_path) resolve against: the original world file's own folder, as
// the run resolved them, whatever the working directory now is.
// The run folder may come from someone else: the file summary.json names is
// read only when it lies (links resolved) inside LOG_DIR or a folder the user
// allowed (`allow_folders`, FORMATION_ALLOW_FOLDERS); else `refused` says why.
struct RunWorldFile {
  std::string path;      // "" when there is none
  std::string base_dir;  // where relative paths resolve
  std::string title;     // the original world file's name, for titles ("" when unknown)
  bool given = false;    // named on the command line (--world): read through a symbolic link
  std::string refused;   // "" or why summary.json's world file was not read
};
RunWorldFile FindRunWorld(const std::string& log_dir, const std::string& given,
                          const std::vector<std::string>& allow_folders = {});
// Loads found.path: a file of the run folder not through a symbolic link
// (one-line error naming it), the user's --world as named.
WorldSpec LoadRunWorld(const RunWorldFile& found, const LoadOptions& options);
// The warning when there is no world to draw with: "LOG_DIR has no world.yaml ..."
// (`what`: "drawing" or "exporting"), with why summary.json's was not read.
std::string NoWorldWarning(const std::string& shown_dir, const RunWorldFile& found, const char* what);

// How each robot looks in pictures and in MCAP files: TurtleBot3 burger
// meshes or the robot's own URDF visuals (found through the world's
// package_path and the world's folder), by robot name; the others are discs.
// `robot_model`: auto, disc or turtlebot3_burger. A robot whose URDF cannot be
// drawn gets a warning and a disc. Throws when turtlebot3_burger is forced and
// its meshes are missing.
std::map<std::string, std::vector<render::MeshPart>> RobotLooks(const render::RunLog& log, const WorldSpec* world,
                                                                const std::string& base_dir,
                                                                const std::string& robot_model, double robot_radius);

// The pictures, video and plots of the run in LOG_DIR, made in `out`'s
// temporary folder and added to its unit (they are in place once `out` is
// committed). Written paths and messages name `out`'s folder. Throws
// std::runtime_error.
render::ReplayResult RenderInto(const std::string& log_dir, RunFolderWriter& out, const RenderOptions& options);
// What RenderInto made, on stdout unless quiet, and the skipped outputs as warnings on stderr.
void PrintRendered(const std::string& out_dir, const render::ReplayResult& result, bool quiet);
// The lock of the run folder LOG_DIR when it is not OUT_DIR (a writer of
// OUT_DIR holds that one): no run replaces the folder while it is read.
// Throws RunFolderBusy, or std::runtime_error when LOG_DIR is not a folder.
std::optional<RunFolderLock> LockSourceFolder(const std::string& log_dir, const std::string& out_dir);

// `formation render` and `export` of a finished run: LOG_DIR and OUT_DIR
// locked, `add(out)` makes the files (each beside OUT_DIR, renamed into it
// over the previous one at the commit: run_folder.h), then `print(result)`
// says what was written. 0; or "formation: error: ..." on stderr and 1.
template <class Add, class Print>
int AddToRunFolder(const std::string& log_dir, const std::string& out_dir, const RunFolderWriter::StepHook& hook,
                   Add add, Print print) {
  try {
    const std::optional<RunFolderLock> source = LockSourceFolder(log_dir, out_dir);
    RunFolderWriter out(out_dir, hook, RunFolderWriter::Mode::kAddFiles);
    const auto result = add(out);
    out.Commit();
    print(result);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "formation: error: %s\n", e.what());
    return 1;
  }
}

// Returns 0 when everything asked for was written (a video skipped for lack
// of ffmpeg is reported on stderr and is not a failure unless
// require_video); otherwise prints "formation: error: ..." and returns 1.
int RenderCommand(const std::string& log_dir, const RenderOptions& options);

}  // namespace formation
