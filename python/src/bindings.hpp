// The parts of the `drape` module, one file each.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "drape/scene.hpp"

namespace drape_python {

// drape.Error (with .code, the CLI's exit code), drape.SceneError, drape.UnstableError.
void bind_errors(pybind11::module_& m);
// drape.validate, drape.scene_warnings, drape.__version__.
void bind_scene_functions(pybind11::module_& m);
// drape.Simulation, drape.Particles.
void bind_simulation(pybind11::module_& m);

// A scene as Python gives it: a dict (JSON-like), JSON text, or a path (str or
// os.PathLike) to a scene file. Relative files named in a scene (meshes, point files)
// resolve against the scene file's folder when given a path, else against the working
// directory.
drape::Scene scene_from(const pybind11::object& scene);

// "float32" / "float64"; anything else is a SceneError naming both.
drape::Precision precision_named(const std::string& name);

}  // namespace drape_python
