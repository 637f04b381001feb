// relief._relief: the compiled part of the Python module `relief`
// (docs/PYTHON.md). The public API, its docstrings and its argument
// handling are in python/relief/__init__.py; this module offers the calls
// it makes into the libraries, with the GIL released while they work.
#include <pybind11/stl.h>

#include <string>

#include "app/command.h"
#include "app/version.h"
#include "common.h"

namespace relief::python {

// Raises `type(message)` with `diagnostics` set on the instance.
void RaiseProtocolError(PyObject* type, const ProtocolError& e) {
  py::object instance = py::reinterpret_borrow<py::object>(type)(e.what());
  instance.attr("diagnostics") = StringList(e.diagnostics);
  PyErr_SetObject(type, instance.ptr());
}

namespace {

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string text;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (i > 0) text += "\n";
    text += lines[i];
  }
  return text;
}

}  // namespace

ProtocolError::ProtocolError(std::vector<std::string> lines)
    : InputError(JoinLines(lines)), diagnostics(std::move(lines)) {}

py::object OptionalNumber(const std::optional<double>& value) {
  if (!value) return py::none();
  return py::float_(*value);
}

py::list StringList(const std::vector<std::string>& strings) {
  py::list list;
  for (const std::string& s : strings) list.append(s);
  return list;
}

}  // namespace relief::python

PYBIND11_MODULE(_relief, m) {
  namespace py = pybind11;
  namespace rp = relief::python;
  m.doc() = "The compiled part of the relief module; use `import relief`.";
  m.attr("__version__") = relief::app::kVersion;
#if RELIEF_WITH_GL
  m.attr("with_gl") = true;
#else
  m.attr("with_gl") = false;
#endif

  // Kept for the life of the process (never destroyed after the
  // interpreter is gone).
  static auto* input_error =
      new py::exception<rp::InputError>(m, "InputError", PyExc_ValueError);
  static auto* protocol_error = new py::exception<rp::ProtocolError>(
      m, "ProtocolError", input_error->ptr());
  static auto* internal_error = new py::exception<rp::InternalError>(
      m, "ReliefError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const rp::ProtocolError& e) {
      rp::RaiseProtocolError(protocol_error->ptr(), e);
    } catch (const rp::InputError& e) {
      PyErr_SetString(input_error->ptr(), e.what());
    } catch (const relief::app::UsageError& e) {
      // The CLI's flag checks (app/render_flags.cc, app/util.cc).
      PyErr_SetString(input_error->ptr(), e.what());
    } catch (const rp::InternalError& e) {
      PyErr_SetString(internal_error->ptr(), e.what());
    }
  });

  rp::RegisterRender(m);
  rp::RegisterProtocols(m);
  rp::RegisterAnalysis(m);
}
