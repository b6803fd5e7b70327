// A law written in Python, registered by name (`formation.register_law`):
// world files then name it as `controller: {type: NAME, ...}` like a shipped
// law, and runs, sweeps, summaries and logs carry that name.
//
// The class declares its keys with their defaults, e.g.
//   parameters = {"k": 1.0, "window": 5, "saturate": False, "lambda": [1, 1]}
//   ranges = {"k": (1e-6, 1e6)}   # optional, per numeric key: [lo, hi], None for an open end
// and each key is read through LawKeys by its default's type (a float: a
// number; an int: a whole number; a bool; a str; two numbers: a pair, one
// number or [a, b]; another count of numbers: exactly that many), so bad
// values and unknown keys name the file, line and key. Each link gets its own
// object, `cls(**values)`, run by the adapter of python_controller.h.
#pragma once

#include <pybind11/pybind11.h>

#include <optional>
#include <string>

namespace formation::python {

// Registers `cls` under `name` in the program's law registry. Throws
// std::invalid_argument on a name already registered, a class without
// update(inp), or a wrong parameters / ranges / kind / command_mode /
// adaptive_names attribute (naming it); pybind11::type_error when `cls` is
// not a class. The description defaults to the first line of the class's
// docstring.
void RegisterPythonLaw(const std::string& name, const pybind11::object& cls,
                       const std::optional<std::string>& description);

}  // namespace formation::python
