#include "python_controller.h"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <cmath>
#include <set>
#include <stdexcept>

#include "formation/controllers/law_api.h"
#include "formation/core/format.h"
#include "formation/worlds/world_file.h"
#include "formation/core/geometry.h"

namespace py = pybind11;

namespace formation::python {
namespace {

class PythonController final : public Controller {
 public:
  PythonController(py::object law, std::string name, FormationKind kind, Command::Mode mode,
                   std::vector<std::string> names, std::vector<double> initial, const Eigen::Vector2d& desired, double d)
      : law_(std::move(law)),
        update_(law_.attr("update")),
        name_(std::move(name)),
        kind_(kind),
        mode_(mode),
        names_(std::move(names)),
        initial_(std::move(initial)),
        desired_(desired),
        d_(d) {}

  ~PythonController() override {
    py::gil_scoped_acquire gil;
    update_ = py::object();
    law_ = py::object();
  }

  FormationKind kind() const override { return kind_; }
  Command::Mode command_mode() const override { return mode_; }
  std::vector<AdaptiveParameter> AdaptiveParameters() const override {
    std::vector<AdaptiveParameter> params;
    for (const std::string& name : names_) params.push_back({name, "", "an adaptive state of the Python law"});
    return params;
  }
  ControllerState InitialState() const override {
    ControllerState s;
    s.last_command.mode = mode_;
    for (std::size_t k = 0; k < initial_.size(); ++k) s.adaptive(static_cast<int>(k)) = initial_[k];
    return s;
  }

  ControlOutput Update(const ControlInput& in, ControllerState& state) const override {
    ControlOutput out;
    if (HoldIfNoFreshSample(in, kind_, state, out)) return out;
    const MeasuredModel m = Measure(in.measurement, kind_, d_);
    out.q = m.q;
    if (!(m.range_min > 1e-9)) {  // on top of the leader: l-psi undefined
      out.status = ControlStatus::kTooClose;
      out.command = {mode_, 0.0, 0.0};
      state.last_command = out.command;
      state.last_update = in.t;
      return out;
    }
    const Inverse inv = InvertG(m, kind_, d_, 0.05);

    LawInput li;
    li.t = in.t;
    li.dt = std::isnan(state.last_update) ? 0.0 : in.t - state.last_update;
    li.v = in.odometry.v;
    li.w = in.odometry.w;
    li.q = m.q;
    li.q_rate = m.q_rate;
    li.rates_valid = m.rates_valid;
    li.desired = desired_;
    li.error = m.q - desired_;
    if (kind_ == FormationKind::kLPsi) li.error(1) = WrapAngle(li.error(1));
    li.G = m.G;
    li.G_inv = inv.G_inv;
    li.d = d_;
    li.targets.assign(in.measurement.targets, in.measurement.targets + in.measurement.num_targets);
    state.last_update = in.t;

    double a = 0.0, b = 0.0;
    {
      py::gil_scoped_acquire gil;
      const py::object result = update_(li);
      const py::tuple r = py::cast<py::tuple>(result);
      if (r.size() != 2 && r.size() != 3)
        throw std::invalid_argument(name_ + ".update must return (a, b) or (a, b, adaptive)");
      a = r[0].cast<double>();
      b = r[1].cast<double>();
      if (r.size() == 3) {
        const auto adaptive = r[2].cast<std::vector<double>>();
        if (adaptive.size() != names_.size())
          throw std::invalid_argument(name_ + ".update returned " + std::to_string(adaptive.size()) +
                                      " adaptive values for " + std::to_string(names_.size()) + " adaptive_names");
        for (std::size_t k = 0; k < adaptive.size(); ++k) state.adaptive(static_cast<int>(k)) = adaptive[k];
      }
    }
    // Outside the lock: the name was read when the law was built (no Python call here).
    if (!std::isfinite(a) || !std::isfinite(b))
      throw std::invalid_argument(name_ + ".update returned a non-finite command (" + FormatNumber(a) + ", " +
                                  FormatNumber(b) + ") at t = " + FormatNumber(in.t));
    out.status = inv.near_singular ? ControlStatus::kNearSingular : ControlStatus::kOk;
    out.command = {mode_, a, b};
    state.last_command = out.command;
    return out;
  }

 private:
  py::object law_;
  py::object update_;
  std::string name_;  // the class name, for messages
  FormationKind kind_;
  Command::Mode mode_;
  std::vector<std::string> names_;
  std::vector<double> initial_;
  Eigen::Vector2d desired_;
  double d_;
};

}  // namespace

bool ValidAdaptiveName(const std::string& name) {
  if (name.empty() || name.size() > kMaxAdaptiveNameLength) return false;
  for (const char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

std::string PythonLawName(const py::object& law) {
  return py::str(py::type::of(law).attr("__name__")).cast<std::string>();
}

PythonLawTraits ReadPythonLawTraits(const py::object& law, const std::string& name) {
  if (!py::hasattr(law, "update") || !PyCallable_Check(law.attr("update").ptr()))
    throw std::invalid_argument(name + ": a Python law needs a method update(inp)");
  PythonLawTraits traits;
  if (py::hasattr(law, "kind")) {
    const std::string k = py::str(law.attr("kind")).cast<std::string>();
    if (k == "l-psi") traits.kind = FormationKind::kLPsi;
    else if (k == "l-l") traits.kind = FormationKind::kLL;
    else throw std::invalid_argument(name + ".kind: '" + k + "' (expected 'l-psi' or 'l-l')");
  }
  if (py::hasattr(law, "command_mode")) {
    const std::string c = py::str(law.attr("command_mode")).cast<std::string>();
    if (c == "acceleration") traits.mode = Command::Mode::kAcceleration;
    else if (c != "velocity")
      throw std::invalid_argument(name + ".command_mode: '" + c + "' (expected 'velocity' or 'acceleration')");
  }
  try {
    if (py::hasattr(law, "adaptive_names"))
      traits.adaptive_names = law.attr("adaptive_names").cast<std::vector<std::string>>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(name + ".adaptive_names: expected a list of names");
  }
  try {
    if (py::hasattr(law, "initial_adaptive"))
      traits.initial_adaptive = law.attr("initial_adaptive").cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw std::invalid_argument(name + ".initial_adaptive: expected a list of numbers");
  }
  if (traits.adaptive_names.size() > static_cast<std::size_t>(ControllerState::kMaxAdaptive))
    throw std::invalid_argument(name + ".adaptive_names: at most " + std::to_string(ControllerState::kMaxAdaptive));
  // Each becomes a log column F.<name>: one CSV field, its own.
  std::set<std::string> seen;
  for (const std::string& a : traits.adaptive_names) {
    if (!ValidAdaptiveName(a))
      throw std::invalid_argument(name + ".adaptive_names: '" + WorldError::OneLine(a) + "' is not a valid name: use 1 to " +
                                  std::to_string(kMaxAdaptiveNameLength) +
                                  " letters, digits or '_' (it names a log column)");
    if (!seen.insert(a).second) throw std::invalid_argument(name + ".adaptive_names: '" + a + "' is given twice");
  }
  if (!traits.initial_adaptive.empty() && traits.initial_adaptive.size() != traits.adaptive_names.size())
    throw std::invalid_argument(name + ".initial_adaptive: " + std::to_string(traits.initial_adaptive.size()) +
                                " values for " + std::to_string(traits.adaptive_names.size()) + " adaptive_names");
  return traits;
}

std::unique_ptr<Controller> MakePythonController(py::object law, FormationKind link_kind,
                                                 const Eigen::Vector2d& desired, double d) {
  std::string name = PythonLawName(law);
  PythonLawTraits traits = ReadPythonLawTraits(law, name);
  return std::make_unique<PythonController>(std::move(law), std::move(name), traits.kind.value_or(link_kind), traits.mode,
                                            std::move(traits.adaptive_names), std::move(traits.initial_adaptive),
                                            desired, d);
}

}  // namespace formation::python
