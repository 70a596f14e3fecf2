// drape.Simulation: drape::Simulation with NumPy in and out. Reads are copies of the
// state at the call (the backend may keep it on a GPU, in another order), handed to
// NumPy without a second copy; writes take any array-like of the right shape.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "drape/simulation.hpp"

namespace py = pybind11;

namespace drape_python {

namespace {

using IdArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
using Vec3Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

struct Particles {
  py::array ids, positions, velocities, radii, triangles;
};

// NumPy views of a snapshot's vectors, which the capsule keeps alive.
Particles to_numpy(drape::ParticleSnapshot snapshot) {
  auto owned = std::make_shared<drape::ParticleSnapshot>(std::move(snapshot));
  const py::capsule owner(new std::shared_ptr<drape::ParticleSnapshot>(owned),
                          [](void* p) { delete static_cast<std::shared_ptr<drape::ParticleSnapshot>*>(p); });
  const auto n = static_cast<py::ssize_t>(owned->ids.size());
  const auto m = static_cast<py::ssize_t>(owned->triangles.size());
  const auto rows = [&](auto& v, py::ssize_t count) {  // std::array<T, 3> is three packed T
    using T = typename std::decay_t<decltype(v)>::value_type::value_type;
    static_assert(sizeof(typename std::decay_t<decltype(v)>::value_type) == 3 * sizeof(T));
    return py::array_t<T>({count, py::ssize_t{3}}, {py::ssize_t{3 * sizeof(T)}, py::ssize_t{sizeof(T)}},
                          count ? v.data()->data() : nullptr, owner);
  };
  Particles p;
  p.ids = py::array_t<std::int64_t>({n}, {py::ssize_t{sizeof(std::int64_t)}}, n ? owned->ids.data() : nullptr, owner);
  p.positions = rows(owned->positions, n);
  p.velocities = rows(owned->velocities, n);
  p.radii = py::array_t<double>({n}, {py::ssize_t{sizeof(double)}}, n ? owned->radii.data() : nullptr, owner);
  p.triangles = rows(owned->triangles, m);
  return p;
}

std::vector<std::int64_t> ids_from(const py::object& ids) {
  const IdArray a = IdArray::ensure(ids);
  if (!a || a.ndim() != 1) throw drape::Error(drape::ExitCode::BadInput, "ids: must be a 1-d array of particle ids");
  return {a.data(), a.data() + a.size()};
}

std::vector<drape::Vec3> rows_from(const py::object& values, std::size_t count, const char* what) {
  const Vec3Array a = Vec3Array::ensure(values);
  if (!a || a.ndim() != 2 || a.shape(1) != 3 || static_cast<std::size_t>(a.shape(0)) != count) {
    throw drape::Error(drape::ExitCode::BadInput,
                       std::string(what) + ": must be an (N, 3) array with one row per id (" + std::to_string(count) +
                           " ids)");
  }
  std::vector<drape::Vec3> out(count);
  for (std::size_t i = 0; i < count; ++i)
    for (std::size_t c = 0; c < 3; ++c) out[i][c] = a.data()[3 * i + c];
  return out;
}

// set_positions, set_velocities, set_external_forces: (ids, (N, 3) rows) from NumPy.
using Write = void (drape::Simulation::*)(const std::vector<std::int64_t>&, const std::vector<drape::Vec3>&);

auto writer(Write write, const char* what) {
  return [write, what](drape::Simulation& sim, const py::object& ids, const py::object& values) {
    const auto id_list = ids_from(ids);
    (sim.*write)(id_list, rows_from(values, id_list.size(), what));
  };
}

drape::BackendKind backend_named(const std::string& name) {
  if (name == "auto") return drape::BackendKind::Auto;
  if (name == "cpu") return drape::BackendKind::Cpu;
  if (name == "opencl") return drape::BackendKind::OpenCL;
  if (name == "cuda") return drape::BackendKind::Cuda;
  throw drape::SceneError("backend: unknown value \"" + name + "\"; expected one of auto, cpu, opencl, cuda");
}

// The record `drape run` writes to stats.json for a frame, with the same keys.
py::dict stats_record(drape::Simulation& sim) {
  const drape::SimulationStats s = sim.stats();
  py::dict r;
  r["step"] = s.step;
  r["time"] = s.time;
  r["dt"] = s.dt;
  r["kinetic_energy"] = s.kinetic_energy;
  r["potential_energy"] = s.potential_energy;
  r["momentum"] = py::make_tuple(s.momentum[0], s.momentum[1], s.momentum[2]);
  r["max_speed"] = s.max_speed;
  r["particles"] = s.particles;
  r["force_evaluations"] = s.force_evaluations;
  py::dict stages;
  for (const auto& [name, seconds] : s.stage_seconds) stages[py::str(name)] = seconds;
  r["stage_seconds"] = stages;
  if (sim.scene().time.integrator == drape::Integrator::ImplicitEuler) {
    r["cg_iterations"] = s.cg_iterations;
    r["cg_residual"] = s.cg_residual;
    r["cg_failures"] = s.cg_failures;
  }
  if (sim.scene().time.adaptive.enabled) r["rejected_steps"] = s.rejected_steps;  // cumulative
  if (sim.scene().contacts.enabled) {
    r["contacts"] = s.contacts;
    r["broad_phase_builds"] = s.broad_phase_builds;
  }
  // scene() holds the fluids expanded into particles; the stage list still says whether
  // the run has the fluid stage, which is when stats.json has these keys.
  const auto stages_run = sim.stage_list();
  if (std::any_of(stages_run.begin(), stages_run.end(), [](const std::string& st) { return st.rfind("fluid:", 0) == 0; })) {
    py::dict density_error;  // since the last stats() call, as stats.json's frames
    density_error["average"] = s.density_error_average;
    density_error["max"] = s.density_error_max;
    r["density_error"] = density_error;
    r["pressure_iterations"] = s.pressure_iterations;
  }
  return r;
}

// Steps up to `n` (to the end of the run when absent) with the GIL released, answering
// Ctrl-C between steps. Returns the steps taken.
std::int64_t advance_up_to(drape::Simulation& sim, std::optional<std::int64_t> n) {
  std::int64_t taken = 0;
  while (!sim.done() && (!n || taken < *n)) {
    {
      py::gil_scoped_release release;
      sim.advance();
    }
    ++taken;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
  return taken;
}

}  // namespace

void bind_simulation(py::module_& m) {
  py::class_<Particles>(m, "Particles", "Live particles in ascending id order (copies of the state at the call).")
      .def_readonly("ids", &Particles::ids, "(N,) int64")
      .def_readonly("positions", &Particles::positions, "(N, 3) float64, m")
      .def_readonly("velocities", &Particles::velocities, "(N, 3) float64, m/s")
      .def_readonly("radii", &Particles::radii, "(N,) float64, m")
      .def_readonly("triangles", &Particles::triangles, "(M, 3) int64: cloth triangles, rows of the arrays above")
      .def("__len__", [](const Particles& p) { return p.ids.size(); })
      .def("__repr__", [](const Particles& p) { return "<drape.Particles: " + std::to_string(p.ids.size()) + ">"; });

  py::class_<drape::Simulation>(m, "Simulation",
                                "A run of a scene on a backend. scene: a dict, JSON text or a path to a scene file.")
      .def(py::init([](const py::object& scene, std::optional<std::string> backend,
                       std::optional<std::string> precision, std::optional<std::int64_t> steps,
                       bool stop_when_unstable) {
             drape::RunOptions options;
             if (backend) options.backend = backend_named(*backend);
             if (precision) options.precision = precision_named(*precision);
             options.steps = steps;
             options.stop_when_unstable = stop_when_unstable;
             const drape::Scene parsed = scene_from(scene);
             py::gil_scoped_release release;
             return std::make_unique<drape::Simulation>(parsed, options);
           }),
           py::arg("scene"), py::arg("backend") = py::none(), py::arg("precision") = py::none(),
           py::arg("steps") = py::none(), py::arg("stop_when_unstable") = true)
      .def(
          "advance",
          [](drape::Simulation& sim) {
            if (sim.done())  // as drape_step does: a loop that misses .done should hear of it
              throw drape::Error(drape::ExitCode::BadInput, "advance: the run already finished at step " +
                                                                std::to_string(sim.step_index()) + " (see .done)");
            advance_up_to(sim, 1);
          },
          "One step; an error once the run is done (see .done).")
      .def(
          "step", [](drape::Simulation& sim, std::int64_t n) { return advance_up_to(sim, n); }, py::arg("n") = 1,
          "Up to n steps, fewer where the run ends; returns the steps taken.")
      .def(
          "run", [](drape::Simulation& sim) { return advance_up_to(sim, std::nullopt); },
          "Steps to the end of the run; returns the steps taken.")
      .def_property_readonly("done", &drape::Simulation::done)
      .def_property_readonly("time", &drape::Simulation::time, "simulated seconds")
      .def_property_readonly("step_index", &drape::Simulation::step_index)
      .def_property_readonly("frame_due", &drape::Simulation::frame_due,
                             "the last step ended on a frame (output_every / frame_dt) or the final state")
      .def_property_readonly("backend", &drape::Simulation::backend_name)
      .def_property_readonly("device", &drape::Simulation::device)
      .def_property_readonly("precision",
                             [](const drape::Simulation& sim) {
                               return sim.precision() == drape::Precision::Float32 ? "float32" : "float64";
                             })
      .def("stage_list", &drape::Simulation::stage_list)
      .def("particles", [](const drape::Simulation& sim) { return to_numpy(sim.particles()); })
      .def("stats", &stats_record,
           "The stats.json record of the current state (stage times and CG counters since the last call).")
      .def("set_positions", writer(&drape::Simulation::set_positions, "positions"), py::arg("ids"),
           py::arg("positions"))
      .def("set_velocities", writer(&drape::Simulation::set_velocities, "velocities"), py::arg("ids"),
           py::arg("velocities"))
      .def("set_external_forces", writer(&drape::Simulation::set_external_forces, "forces"), py::arg("ids"),
           py::arg("forces"), "Forces in newtons, one row per id, replacing earlier ones and held until the next call.")
      .def("save_state", [](const drape::Simulation& sim) { return py::bytes(sim.save_state()); })
      .def("restore_state", [](drape::Simulation& sim, const py::bytes& state) { sim.restore_state(state); });
}

}  // namespace drape_python
