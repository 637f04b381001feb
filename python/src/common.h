// Shared pieces of the Python module `relief._relief` (python/relief/ is the
// package around it): the exceptions it raises and the conversions every
// binding file uses.
#ifndef RELIEF_PYTHON_COMMON_H_
#define RELIEF_PYTHON_COMMON_H_

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/render_flags.h"

namespace relief::python {

namespace py = pybind11;

/// Bad input (exit status 2 in the CLI): raised in Python as
/// relief.InputError, a ValueError, with the CLI's one-line message.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A protocol with problems: relief.ProtocolError (an InputError) whose
/// `diagnostics` lists every problem, one "FILE:LINE: key: message" each.
class ProtocolError : public InputError {
 public:
  explicit ProtocolError(std::vector<std::string> diagnostics);
  std::vector<std::string> diagnostics;
};

/// An internal failure (exit status 1 in the CLI: a write error, a fault of
/// ours): relief.ReliefError, a RuntimeError.
class InternalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Sets the field of `f` that the renderer's flag `key` (spelled with
/// underscores: texture_scale for --texture-scale) names, from `value`;
/// false when `key` names none. Callers refuse the keys they do not take.
bool SetRenderFlag(const std::string& key, const py::handle& value,
                   app::RenderFlags* f);

/// Raises the Python exception `type` for `error`, with its diagnostics.
void RaiseProtocolError(PyObject* type, const ProtocolError& error);

/// None or the value.
py::object OptionalNumber(const std::optional<double>& value);

/// A Python list of str.
py::list StringList(const std::vector<std::string>& strings);

void RegisterRender(py::module_& m);
void RegisterProtocols(py::module_& m);
void RegisterAnalysis(py::module_& m);

}  // namespace relief::python

#endif  // RELIEF_PYTHON_COMMON_H_
