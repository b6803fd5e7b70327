// The Python module `formation` (docs/python.md): load a world, run it into a
// folder or in memory, read its log as NumPy arrays and its summary as a
// dict, run a sweep, replace a follower's law by a Python object, and
// register a Python law by the name world files use.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>

#include "formation/render/render_error.h"
#include "formation/render/run_log.h"
#include "formation/robots/robot_model.h"
#include "formation/robots/shipped.h"
#include "formation/sweeps/sweep_runner.h"
#include "formation/worlds/bullet_world.h"
#include "formation/worlds/output_budget.h"
#include "formation/worlds/run.h"
#include "formation/worlds/run_outputs.h"
#include "formation/worlds/simulation.h"
#include "formation/worlds/world_file.h"
#include "python_controller.h"
#include "registered_law.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace formation::python {
namespace {

py::object ToPython(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// Every column of a log: numeric ones as float64 arrays, the text ones (F.status, F.mode, F.mode_reason)
// as arrays of str.
py::dict LogArrays(const std::string& path) {
  const render::RunLog log = render::ReadRunLog(path);
  py::dict out;
  for (const render::RunLog::Column& c : log.columns) {
    if (c.is_text) {
      out[py::str(c.name)] = py::module_::import("numpy").attr("array")(py::cast(c.text));
    } else {
      py::array_t<double> a(static_cast<py::ssize_t>(c.numbers.size()));
      std::copy(c.numbers.begin(), c.numbers.end(), a.mutable_data());
      out[py::str(c.name)] = std::move(a);
    }
  }
  return out;
}

const LinkSpec& LinkOf(const WorldSpec& world, const std::string& follower) {
  for (const LinkSpec& link : world.links)
    if (link.follower == follower) return link;
  throw WorldError(world.source + ": robot '" + follower + "' is not a follower (the followers: " + [&] {
    std::string names;
    for (const LinkSpec& l : world.links) names += (names.empty() ? "" : ", ") + l.follower;
    return names;
  }() + ")");
}

double DOf(const WorldSpec& world, const std::string& name) {
  for (const RobotSpec& r : world.robots)
    if (r.body.name == name) return r.d;
  return 0.0;
}

// A fresh folder below the system's temporary folder.
fs::path TemporaryFolder() {
  std::random_device rd;
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path p = fs::temp_directory_path() / ("formation-run-" + std::to_string(rd()));
    if (fs::create_directory(p)) return p;
  }
  throw std::runtime_error("cannot create a temporary folder in " + fs::temp_directory_path().string());
}

// Rewrites the summary's law names of the links run by Python laws.
void LabelPythonLaws(nlohmann::json& summary, const std::map<std::string, std::string>& names) {
  if (!summary.contains("links") || !summary["links"].is_array()) return;
  for (nlohmann::json& link : summary["links"]) {
    if (!link.contains("follower")) continue;
    auto it = names.find(link["follower"].get<std::string>());
    if (it == names.end()) continue;
    link["controller"] = "python";
    link["variant"] = it->second;
  }
}

py::dict Run(const WorldSpec& world, std::optional<std::string> out, bool progress, py::dict laws, bool allow_large) {
  std::map<std::string, std::string> law_names;
  std::vector<std::pair<std::string, std::unique_ptr<Controller>>> replacements;
  for (auto [key, law] : laws) {
    const std::string follower = py::str(key).cast<std::string>();
    const LinkSpec& link = LinkOf(world, follower);
    replacements.emplace_back(follower, MakePythonController(py::reinterpret_borrow<py::object>(law), link.kind,
                                                             link.desired, DOf(world, follower)));
    law_names[follower] = PythonLawName(py::reinterpret_borrow<py::object>(law));
  }
  const bool in_memory = !out;
  const fs::path dir = in_memory ? TemporaryFolder() : fs::path(*out);
  RunOptions options;
  options.out_dir = dir.string();
  options.progress = progress;
  options.prepare = [&](Simulation& sim) {
    for (auto& [follower, controller] : replacements) sim.ReplaceController(follower, std::move(controller));
    // The output budget, as `formation run` holds it (an in-memory run writes to a temporary folder too).
    CheckOutputBudget(EstimateRunOutput(sim), allow_large, world.source + ": ");
  };
  RunResult result;
  try {
    py::gil_scoped_release release;  // a Python law takes it back for each update
    result = RunWorld(world, options);
  } catch (...) {
    std::error_code ec;
    if (in_memory) fs::remove_all(dir, ec);
    throw;
  }
  if (!law_names.empty()) {
    LabelPythonLaws(result.summary, law_names);
    if (!in_memory) WriteFileAtomically((dir / "summary.json").string(), result.summary.dump(2) + "\n");
  }
  py::dict r;
  r["summary"] = ToPython(result.summary);
  r["log"] = LogArrays((dir / "log.csv").string());
  r["wall_seconds"] = result.wall_seconds;
  r["out"] = in_memory ? py::object(py::none()) : py::object(py::str(dir.string()));
  if (in_memory) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  return r;
}

py::dict RunSweepFile(const std::string& path, const std::string& out, int jobs, bool keep_logs, bool progress,
                      bool allow_large, bool allow_plugins, const std::vector<std::string>& allow_folders) {
  LoadOptions load;
  load.allow_large = allow_large;
  load.allow_plugins = allow_plugins;
  load.allow_folders = allow_folders;
  const SweepSpec sweep = LoadSweepFile(path, load);
  SweepRunOptions options;
  options.out_dir = out;
  options.jobs = jobs;
  options.keep_logs = keep_logs;
  options.progress = progress;
  SweepRunReport report;
  {
    py::gil_scoped_release release;  // the sweep's threads take it back to build and call Python laws
    report = RunSweep(sweep, options);
  }
  py::list runs;
  for (std::size_t id = 0; id < sweep.num_runs(); ++id) {
    const fs::path record = fs::path(out) / "runs" / (std::to_string(id) + ".json");
    std::ifstream in(record);
    if (!in) continue;
    std::stringstream text;
    text << in.rdbuf();
    runs.append(py::module_::import("json").attr("loads")(text.str()));
  }
  py::dict r;
  r["total"] = report.total;
  r["ran"] = report.ran;
  r["already_done"] = report.already_done;
  r["failed"] = report.failed;
  r["wall_seconds"] = report.wall_seconds;
  r["results_csv"] = (fs::path(out) / "results.csv").string();
  r["runs"] = runs;
  return r;
}

}  // namespace
}  // namespace formation::python

PYBIND11_MODULE(formation, m) {
  using namespace formation;
  using formation::python::LawInput;
  m.doc() = "The formation testbed: load, run and sweep worlds; logs as NumPy arrays; laws in Python";
  RegisterBulletEngine();

  static py::exception<WorldError> world_error(m, "WorldError", PyExc_ValueError);
  py::register_exception<RobotError>(m, "RobotError", PyExc_ValueError);
  py::register_exception<render::RenderError>(m, "LogError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const WorldError& e) {
      world_error(e.what());
    }
  });

  py::class_<WorldSpec>(m, "World", "A world file, parsed and checked (load_world)")
      .def_readonly("source", &WorldSpec::source)
      .def_readonly("engine", &WorldSpec::engine)
      .def_readwrite("seed", &WorldSpec::seed)
      .def_readonly("time_step", &WorldSpec::time_step)
      .def_readonly("duration", &WorldSpec::duration)
      .def_property_readonly("robots",
                             [](const WorldSpec& w) {
                               std::vector<std::string> names;
                               for (const RobotSpec& r : w.robots) names.push_back(r.body.name);
                               return names;
                             })
      .def_property_readonly("followers",
                             [](const WorldSpec& w) {
                               std::vector<std::string> names;
                               for (const LinkSpec& l : w.links) names.push_back(l.follower);
                               return names;
                             })
      .def("__repr__", [](const WorldSpec& w) {
        return "<formation.World " + w.source + ": " + std::to_string(w.robots.size()) + " robots, " +
               std::to_string(w.duration) + " s>";
      });

  m.def(
      "load_world",
      [](const std::string& path, std::optional<std::uint64_t> seed, std::optional<double> duration,
         bool allow_large, bool allow_plugins, const std::vector<std::string>& allow_folders) {
        LoadOptions load;
        load.allow_large = allow_large;
        load.allow_plugins = allow_plugins;
        load.allow_folders = allow_folders;
        WorldSpec w = LoadWorldFile(path, load);
        if (seed) w.seed = *seed;
        if (duration) SetDuration(w, *duration, load);
        return w;
      },
      py::arg("path"), py::kw_only(), py::arg("seed") = py::none(), py::arg("duration") = py::none(),
      py::arg("allow_large") = false, py::arg("allow_plugins") = false,
      py::arg("allow_folders") = std::vector<std::string>{},
      "Reads and checks a world file (errors name the file, line and key); seed and duration override the file's. "
      "allow_plugins: load the libraries its plugins: key names (else only those on FORMATION_PLUGIN_PATH). "
      "allow_folders: further folders its URDFs and meshes may be read from (FORMATION_ALLOW_FOLDERS adds more)");

  m.def("run", &formation::python::Run, py::arg("world"), py::kw_only(), py::arg("out") = py::none(),
        py::arg("progress") = false, py::arg("controllers") = py::dict(), py::arg("allow_large") = false,
        "Runs a world. out: a folder for log.csv, summary.json and world.yaml (None: in memory). controllers: "
        "{follower: Python law} replacing those followers' laws. allow_large: write more than the 1 GiB output "
        "budget (as --allow-large). Returns {'summary': dict, 'log': {column: "
        "numpy array}, 'wall_seconds': float, 'out': folder or None}");

  m.def("read_log", &formation::python::LogArrays, py::arg("path"),
        "A run's log.csv as {column: numpy array} (F.status, F.mode and F.mode_reason as str arrays)");

  m.def("run_sweep", &formation::python::RunSweepFile, py::arg("path"), py::arg("out"), py::kw_only(),
        py::arg("jobs") = 0, py::arg("keep_logs") = false, py::arg("progress") = false,
        py::arg("allow_large") = false, py::arg("allow_plugins") = false,
        py::arg("allow_folders") = std::vector<std::string>{},
        "Runs a sweep file into the folder out (resumable, as `formation sweep`). Returns {'total', 'ran', "
        "'already_done', 'failed', 'wall_seconds', 'results_csv', 'runs': [the run records]}");

  m.def("register_law", &formation::python::RegisterPythonLaw, py::arg("name"), py::arg("law"), py::kw_only(),
        py::arg("description") = py::none(),
        "Registers the class `law` under `name` for world files (`controller: {type: name, ...}`): its "
        "`parameters` ({key: default}) are read from the controller map by the default's type, within its "
        "`ranges` ({key: (lo, hi)}), and each link gets `law(**values)`. ValueError on a name already "
        "registered or a class without update(inp). description: one line (default: the docstring's first)");

  m.def("data_dir", &ShippedDataDir, "The shipped robots/, worlds/ and plots/ (share/formation)");

  py::class_<TargetObservation>(m, "Target", "One target as the follower's sensor sees it")
      .def_property_readonly("ok", &TargetObservation::ok)
      .def_readonly("range", &TargetObservation::range)
      .def_readonly("bearing", &TargetObservation::bearing)
      .def_readonly("rel_heading", &TargetObservation::rel_heading)
      .def_readonly("range_rate", &TargetObservation::range_rate)
      .def_readonly("bearing_rate", &TargetObservation::bearing_rate)
      .def_readonly("rel_heading_rate", &TargetObservation::rel_heading_rate)
      .def_readonly("rates_valid", &TargetObservation::rates_valid);

  py::class_<LawInput>(m, "LawInput", "What a Python law's update(inp) is given")
      .def_readonly("t", &LawInput::t)
      .def_readonly("dt", &LawInput::dt)
      .def_readonly("v", &LawInput::v)
      .def_readonly("w", &LawInput::w)
      .def_readonly("q", &LawInput::q)
      .def_readonly("q_rate", &LawInput::q_rate)
      .def_readonly("rates_valid", &LawInput::rates_valid)
      .def_readonly("desired", &LawInput::desired)
      .def_readonly("error", &LawInput::error)
      .def_readonly("G", &LawInput::G)
      .def_readonly("G_inv", &LawInput::G_inv)
      .def_readonly("d", &LawInput::d)
      .def_readonly("targets", &LawInput::targets);
}
