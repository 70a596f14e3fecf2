// drape's C++ exceptions as Python exceptions carrying the CLI's messages and exit codes.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "drape/error.hpp"

namespace py = pybind11;

namespace drape_python {

namespace {

// The exception classes live as long as the module; kept as borrowed handles.
py::handle g_error, g_scene_error, g_unstable_error;

void raise(py::handle type, const drape::Error& e) {
  py::object instance = py::reinterpret_borrow<py::object>(type)(e.what());
  instance.attr("code") = static_cast<int>(e.code());
  PyErr_SetObject(type.ptr(), instance.ptr());
}

}  // namespace

void bind_errors(py::module_& m) {
  // Python classes of their own, so that `except drape.SceneError` works and both kinds
  // are a drape.Error.
  static py::exception<drape::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<drape::SceneError> scene_error(m, "SceneError", error.ptr());
  static py::exception<drape::UnstableError> unstable_error(m, "UnstableError", error.ptr());
  error.doc() = "A drape failure; .code is the drape command's exit code (1 failure, 2 bad input, 3 unstable).";
  g_error = error;
  g_scene_error = scene_error;
  g_unstable_error = unstable_error;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const drape::SceneError& e) {
      raise(g_scene_error, e);
    } catch (const drape::UnstableError& e) {
      raise(g_unstable_error, e);
    } catch (const drape::Error& e) {
      raise(g_error, e);
    }
  });
}

}  // namespace drape_python
