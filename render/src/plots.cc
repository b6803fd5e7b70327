#include "formation/render/plots.h"

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

#include "formation/render/render_error.h"
#include "formation/render/video_writer.h"  // FindProgram
#include "formation/robots/robot_model.h"   // RobotError
#include "formation/robots/shipped.h"
#include "internal/process.h"

namespace formation::render {

std::string DefaultPlotScript() {
  if (const char* env = std::getenv("FORMATION_PLOT_SCRIPT"); env && *env) return env;
  try {
    return (std::filesystem::path(ShippedDataDir()) / "plots/plot_run.py").string();
  } catch (const RobotError&) {
    return "";
  }
}

namespace {

// The interpreter: PYTHON, else $FORMATION_PYTHON, else Debian's, else python3 on PATH.
std::string FindPython(std::string python) {
  if (python.empty()) {
    if (const char* env = std::getenv("FORMATION_PYTHON"); env && *env) python = env;
  }
  // Debian's interpreter first: python3-matplotlib is installed for it, and a
  // python3 earlier on PATH (a virtualenv, pyenv) may lack matplotlib.
  const std::string found = python.empty() ? (FindProgram("/usr/bin/python3").empty() ? FindProgram("python3")
                                                                                       : "/usr/bin/python3")
                                           : FindProgram(python);
  if (found.empty())
    throw RenderError("plots need Python 3 with matplotlib; '" + (python.empty() ? "python3" : python) +
                      "' was not found: install the Debian packages python3 and python3-matplotlib");
  return found;
}

// Runs a plot script (argv[0] the interpreter) with its output in OUTPUT, and
// returns the files it says it wrote ("wrote PATH" lines).
std::vector<std::string> RunScript(const std::vector<std::string>& argv, const std::string& output) {
  std::error_code ec;
  const internal::Child child = internal::Spawn(argv, /*pipe_stdin=*/false, output);
  const int code = internal::Wait(child.pid);
  const std::string text = internal::ReadTail(output, 1 << 20);
  std::filesystem::remove(output, ec);
  if (code != 0) {
    std::string message = text;
    if (message.size() > 2000) message = "..." + message.substr(message.size() - 2000);
    throw RenderError("plots: " + argv[1] + " failed (exit " + std::to_string(code) + ")" +
                      (code == 3 ? " because matplotlib is missing (install python3-matplotlib)" : "") +
                      (message.empty() ? "" : ": " + message));
  }
  std::vector<std::string> written;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line))
    if (line.rfind("wrote ", 0) == 0) written.push_back(line.substr(6));
  return written;
}

}  // namespace

std::vector<std::string> PlotRun(const std::string& run_dir, const PlotOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string found = FindPython(options.python);
  const std::string script = options.script.empty() ? DefaultPlotScript() : options.script;
  if (script.empty() || !fs::is_regular_file(script, ec))
    throw RenderError("plots: the plot script '" + script + "' was not found (reinstall, or set FORMATION_PLOT_SCRIPT "
                      "or FORMATION_DATA_DIR)");
  const std::string log = options.log.empty() ? (fs::path(run_dir) / "log.csv").string() : options.log;
  if (!fs::is_regular_file(log, ec)) throw RenderError(log + ": no log to plot");
  fs::create_directories(run_dir, ec);

  const std::string output = (fs::path(run_dir) / ".plot_run.out").string();
  std::vector<std::string> argv = {found, script, run_dir, "--log", log};
  if (!options.title.empty()) {
    argv.push_back("--title");
    argv.push_back(options.title);
  }
  std::string formats;
  for (const std::string& f : options.formats) formats += (formats.empty() ? "" : ",") + f;
  if (!formats.empty()) argv.insert(argv.end(), {"--format", formats});
  argv.insert(argv.end(), {"--size", options.size});
  if (!options.patches.empty()) {
    nlohmann::json patches = nlohmann::json::array();
    for (const PlotOptions::Patch& p : options.patches)
      patches.push_back({{"name", p.name}, {"x_min", p.x_min}, {"y_min", p.y_min}, {"x_max", p.x_max},
                         {"y_max", p.y_max}, {"friction", p.friction}});
    argv.insert(argv.end(), {"--patches", patches.dump(), "--ground-friction", std::to_string(options.ground_friction)});
  }
  return RunScript(argv, output);
}

std::vector<std::string> PlotRegions(const std::string& regions_json, const std::string& images_dir,
                                     const std::string& python) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string found = FindPython(python);
  std::string script;
  try {
    script = (fs::path(ShippedDataDir()) / "plots/regions_plot.py").string();
  } catch (const RobotError&) {
  }
  if (script.empty() || !fs::is_regular_file(script, ec))
    throw RenderError("plots: the plot script '" + script + "' was not found (reinstall, or set FORMATION_DATA_DIR)");
  if (!fs::is_regular_file(regions_json, ec)) throw RenderError(regions_json + ": no regions to plot");
  fs::create_directories(images_dir, ec);
  if (ec) throw RenderError(images_dir + ": cannot create the folder: " + ec.message());
  return RunScript({found, script, regions_json, images_dir}, (fs::path(images_dir) / ".regions_plot.out").string());
}

}  // namespace formation::render
