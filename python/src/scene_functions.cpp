// Scenes from Python values, and the module's functions over them.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "bindings.hpp"
#include "drape/drape_c.h"
#include "drape/scene_io.hpp"

namespace py = pybind11;

namespace drape_python {

drape::Precision precision_named(const std::string& name) {
  if (name == "float32") return drape::Precision::Float32;
  if (name == "float64") return drape::Precision::Float64;
  throw drape::SceneError("precision: unknown value \"" + name + "\"; expected one of float32, float64");
}

drape::Scene scene_from(const py::object& scene) {
  if (py::isinstance<py::dict>(scene)) {
    // Python's json writes the dict the way the scene format reads it; a value JSON cannot
    // hold (a NaN, a set) is a SceneError like any other bad value.
    std::string text;
    try {
      text = py::module_::import("json").attr("dumps")(scene, py::arg("allow_nan") = false).cast<std::string>();
    } catch (const py::error_already_set& e) {
      throw drape::SceneError(std::string("scene: the dict cannot be written as JSON: ") + e.what());
    }
    return drape::parse_scene(text);
  }
  if (py::isinstance<py::str>(scene)) {
    const std::string text = scene.cast<std::string>();
    const auto first = text.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && text[first] == '{') return drape::parse_scene(text);
    return drape::load_scene_file(text);
  }
  if (py::hasattr(scene, "__fspath__")) {
    return drape::load_scene_file(py::module_::import("os").attr("fspath")(scene).cast<std::string>());
  }
  throw drape::SceneError("scene: must be a dict, JSON text or a path to a scene file, got " +
                          py::str(py::type::of(scene).attr("__name__")).cast<std::string>());
}

void bind_scene_functions(py::module_& m) {
  m.attr("__version__") = drape_version();
  m.def(
      "validate", [](const py::object& scene) { (void)scene_from(scene); },
      py::arg("scene"),
      "Reads and checks a scene (dict, JSON text or path); raises drape.SceneError naming the key and the value.");
  m.def(
      "scene_warnings",
      [](const py::object& scene, const std::string& precision) {
        const drape::Scene s = scene_from(scene);
        return drape::scene_warnings(s, precision.empty() ? s.precision : precision_named(precision));
      },
      py::arg("scene"), py::arg("precision") = "",
      "Settings that are valid but likely wrong (what `drape validate` warns about), at the scene's precision "
      "unless one is given.");
}

}  // namespace drape_python
