#include "registered_law.h"

#include <pybind11/numpy.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "formation/controllers/law_api.h"
#include "formation/controllers/law_registry.h"
#include "formation/core/format.h"
#include "python_controller.h"

namespace py = pybind11;

namespace formation::python {
namespace {

// One key of the law's `controller:` map: its type, the valid values of a
// numeric key, and its value (the class's default until a file is read).
struct Parameter {
  enum class Type { kNumber, kInteger, kBool, kString, kPair, kNumbers };
  std::string name;
  Type type = Type::kNumber;
  KeyRange range;
  double number = 0.0;          // kNumber, kInteger
  bool flag = false;            // kBool
  std::string text;             // kString
  std::vector<double> numbers;  // kPair (two), kNumbers
};

// What the registry keeps of a class. The registry lives until the program
// exits, after the interpreter has gone, so the class is held by a reference
// that is never given back, and nothing here owns a Python object.
struct RegisteredLaw {
  std::string name;        // the world file's `type:`
  std::string class_name;  // for messages
  py::handle cls;
  std::vector<Parameter> parameters;
  std::vector<std::string> adaptive_names;
};

bool InRange(const KeyRange& r, double v) { return (r.zero && v == 0.0) || (v >= r.lo && v <= r.hi); }

std::string KindName(FormationKind kind) {
  return kind == FormationKind::kLPsi ? "l-psi" : kind == FormationKind::kLL ? "l-l" : "graph";
}

bool IsNumber(const py::handle& v) {
  return (py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)) && !py::isinstance<py::bool_>(v);
}

// A parameter from one entry of the class's `parameters`.
Parameter ReadDefault(const std::string& where, const py::handle& key, const py::handle& value) {
  if (!py::isinstance<py::str>(key) || !key.attr("isidentifier")().cast<bool>())
    throw std::invalid_argument(where + ": the key " + py::repr(key).cast<std::string>() +
                                " is not a name (keys are the constructor's keyword arguments)");
  Parameter p;
  p.name = key.cast<std::string>();
  if (p.name == "type") throw std::invalid_argument(where + ": 'type' names the law itself and cannot be a parameter");
  const std::string at = where + "['" + p.name + "']";
  if (py::isinstance<py::bool_>(value)) {
    p.type = Parameter::Type::kBool;
    p.flag = value.cast<bool>();
  } else if (py::isinstance<py::int_>(value)) {
    p.type = Parameter::Type::kInteger;
    p.number = value.cast<double>();
  } else if (py::isinstance<py::float_>(value)) {
    p.type = Parameter::Type::kNumber;
    p.number = value.cast<double>();
  } else if (py::isinstance<py::str>(value)) {
    p.type = Parameter::Type::kString;
    p.text = value.cast<std::string>();
  } else if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    const py::sequence items = py::reinterpret_borrow<py::sequence>(value);
    if (items.size() == 0 || items.size() > 100)
      throw std::invalid_argument(at + ": a list default needs 1 to 100 numbers");
    for (const py::handle item : items) {
      if (!IsNumber(item)) throw std::invalid_argument(at + ": a list default holds numbers only");
      p.numbers.push_back(item.cast<double>());
    }
    p.type = items.size() == 2 ? Parameter::Type::kPair : Parameter::Type::kNumbers;
  } else {
    throw std::invalid_argument(at + ": the default " + py::repr(value).cast<std::string>() +
                                " is not a number, bool, str or list of numbers");
  }
  if ((p.type == Parameter::Type::kNumber || p.type == Parameter::Type::kInteger) && !std::isfinite(p.number))
    throw std::invalid_argument(at + ": the default is not finite");
  for (const double v : p.numbers)
    if (!std::isfinite(v)) throw std::invalid_argument(at + ": the default is not finite");
  return p;
}

// The class's `ranges` entry (lo, hi) for a numeric parameter; None is an open end.
KeyRange ReadRange(const std::string& at, const py::handle& value) {
  if (!(py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) || py::len(value) != 2)
    throw std::invalid_argument(at + ": expected (lo, hi), None for an open end");
  const py::sequence ends = py::reinterpret_borrow<py::sequence>(value);
  KeyRange range;
  for (std::size_t k = 0; k < 2; ++k) {
    const py::object end = ends[k];
    if (end.is_none()) continue;
    if (!IsNumber(end)) throw std::invalid_argument(at + ": expected (lo, hi), None for an open end");
    (k == 0 ? range.lo : range.hi) = end.cast<double>();
  }
  if (std::isnan(range.lo) || std::isnan(range.hi) || range.lo > range.hi)
    throw std::invalid_argument(at + ": expected lo <= hi");
  return range;
}

std::vector<Parameter> ReadParameters(const py::object& cls, const std::string& class_name) {
  std::vector<Parameter> parameters;
  if (py::hasattr(cls, "parameters")) {
    const py::object declared = cls.attr("parameters");
    if (!py::isinstance<py::dict>(declared))
      throw std::invalid_argument(class_name + ".parameters: expected a dict {name: default}");
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(declared))
      parameters.push_back(ReadDefault(class_name + ".parameters", key, value));
  }
  if (!py::hasattr(cls, "ranges")) return parameters;
  const py::object ranges = cls.attr("ranges");
  if (!py::isinstance<py::dict>(ranges))
    throw std::invalid_argument(class_name + ".ranges: expected a dict {name: (lo, hi)}");
  for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(ranges)) {
    const std::string name = py::str(key).cast<std::string>();
    const std::string at = class_name + ".ranges['" + name + "']";
    Parameter* p = nullptr;
    for (Parameter& candidate : parameters)
      if (candidate.name == name) p = &candidate;
    if (!p) throw std::invalid_argument(at + ": not a key of " + class_name + ".parameters");
    if (p->type == Parameter::Type::kBool || p->type == Parameter::Type::kString)
      throw std::invalid_argument(at + ": a range applies to numbers only");
    p->range = ReadRange(at, value);
    bool inside = p->numbers.empty() ? InRange(p->range, p->number) : true;
    for (const double v : p->numbers) inside = inside && InRange(p->range, v);
    if (!inside) throw std::invalid_argument(at + ": the default is outside the range");
  }
  return parameters;
}

// Reads each parameter from the `controller:` map, the default where absent.
std::vector<Parameter> ReadKeys(const RegisteredLaw& law, LawKeys& keys) {
  std::vector<Parameter> values = law.parameters;
  for (Parameter& p : values) {
    switch (p.type) {
      case Parameter::Type::kNumber: p.number = keys.Number(p.name, p.number, p.range); break;
      case Parameter::Type::kInteger:
        p.number = keys.Number(p.name, p.number, p.range);
        if (p.number != std::floor(p.number) || std::abs(p.number) > 1e15)
          keys.Fail(p.name, "expected a whole number, got " + FormatNumber(p.number));
        break;
      case Parameter::Type::kBool: p.flag = keys.Bool(p.name, p.flag); break;
      case Parameter::Type::kString: p.text = keys.String(p.name, p.text); break;
      case Parameter::Type::kPair: {
        const Eigen::Vector2d pair = keys.Pair(p.name, {p.numbers[0], p.numbers[1]}, p.range);
        p.numbers = {pair(0), pair(1)};
        break;
      }
      case Parameter::Type::kNumbers:
        if (keys.Has(p.name)) p.numbers = keys.Numbers(p.name, p.numbers.size(), p.range);
        break;
    }
  }
  return values;
}

py::object ToPython(const Parameter& p) {
  switch (p.type) {
    case Parameter::Type::kNumber: return py::float_(p.number);
    case Parameter::Type::kInteger: return py::int_(static_cast<long long>(p.number));
    case Parameter::Type::kBool: return py::bool_(p.flag);
    case Parameter::Type::kString: return py::str(p.text);
    case Parameter::Type::kPair:
    case Parameter::Type::kNumbers: break;
  }
  py::array_t<double> a(static_cast<py::ssize_t>(p.numbers.size()));
  std::copy(p.numbers.begin(), p.numbers.end(), a.mutable_data());
  return a;
}

// The law's values as read from one `controller:` map; builds one Python
// object per link. Holds no Python object, so it may be dropped anywhere.
class PythonLawConfig final : public LawConfig {
 public:
  PythonLawConfig(std::shared_ptr<const RegisteredLaw> law, std::vector<Parameter> values)
      : law_(std::move(law)), values_(std::move(values)) {}

  std::vector<std::string> AdaptiveNames() const override { return law_->adaptive_names; }

  std::unique_ptr<Controller> Make(const LinkContext& link) const override {
    if (link.kind == FormationKind::kGraph)
      throw std::invalid_argument(law_->class_name + " (a Python law) keeps an l-psi or l-l link, not a graph link");
    // Called from the thread that builds the run: a sweep's worker, or a run
    // that released the lock.
    py::gil_scoped_acquire gil;
    py::dict kwargs;
    std::string call;
    for (const Parameter& p : values_) {
      kwargs[py::str(p.name)] = ToPython(p);
      call += (call.empty() ? "" : ", ") + p.name + "=" + py::repr(kwargs[py::str(p.name)]).cast<std::string>();
    }
    py::object object;
    try {
      object = law_->cls(**kwargs);
    } catch (py::error_already_set& e) {
      // One line: the exception's type and message, without the traceback.
      throw std::invalid_argument(law_->class_name + "(" + call + "): " +
                                  e.type().attr("__name__").cast<std::string>() + ": " +
                                  py::str(e.value()).cast<std::string>());
    }
    std::unique_ptr<Controller> controller = MakePythonController(object, link.kind, DesiredPair(link), link.d);
    if (controller->kind() != link.kind)
      throw std::invalid_argument(law_->class_name + ".kind is '" + KindName(controller->kind()) + "', this link is " +
                                  KindName(link.kind));
    if (controller->AdaptiveNames() != law_->adaptive_names)
      throw std::invalid_argument(law_->class_name + ": the object's adaptive_names differ from the class's");
    return controller;
  }

 private:
  std::shared_ptr<const RegisteredLaw> law_;
  std::vector<Parameter> values_;
};

std::string FirstLine(const py::object& doc) {
  if (!py::isinstance<py::str>(doc)) return {};
  std::string text = doc.cast<std::string>();
  const auto start = text.find_first_not_of(" \t\r\n");
  if (start == std::string::npos) return {};
  text = text.substr(start);
  return text.substr(0, text.find('\n'));
}

}  // namespace

void RegisterPythonLaw(const std::string& name, const py::object& cls, const std::optional<std::string>& description) {
  if (!PyType_Check(cls.ptr()))
    throw py::type_error("register_law('" + name + "', ...): expected a class, got " +
                         py::repr(cls).cast<std::string>());
  auto law = std::make_shared<RegisteredLaw>();
  law->name = name;
  law->class_name = cls.attr("__name__").cast<std::string>();
  law->adaptive_names = ReadPythonLawTraits(cls, law->class_name).adaptive_names;
  law->parameters = ReadParameters(cls, law->class_name);
  std::string text = description.value_or(FirstLine(cls.attr("__doc__")));
  if (text.empty()) text = "a law written in Python (" + law->class_name + ")";
  law->cls = cls;
  RegisterLaw({name, text, [law = std::shared_ptr<const RegisteredLaw>(law)](LawKeys& keys) {
                 return std::shared_ptr<const LawConfig>(std::make_shared<PythonLawConfig>(law, ReadKeys(*law, keys)));
               }});
  cls.inc_ref();  // registered: kept for the rest of the program (see RegisteredLaw)
}

}  // namespace formation::python
