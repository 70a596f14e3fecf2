// The Python module `drape`: Simulation over the public C++ API (drape/*.hpp only: the
// library exports nothing else), particles as NumPy arrays, drape's errors as exceptions.
#include <pybind11/pybind11.h>

#include "bindings.hpp"

PYBIND11_MODULE(drape, m) {
  m.doc() = "drape: particle and cloth simulation on cpu, OpenCL and CUDA backends";
  drape_python::bind_errors(m);
  drape_python::bind_scene_functions(m);
  drape_python::bind_simulation(m);
}
