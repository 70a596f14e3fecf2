// The C API over drape::Simulation. Every entry point catches everything: a C caller
// (or a Python/Julia/Rust FFI) cannot unwind a C++ exception.
#include "drape/drape_c.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <string>
#include <vector>

#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

struct drape_sim {
  std::unique_ptr<drape::Simulation> simulation;
  std::string backend;  // for drape_backend's pointer
  // The last particles() download, reused by the count and copy calls until the next
  // step (a download may cross a PCIe bus).
  mutable std::optional<drape::ParticleSnapshot> snapshot;

  const drape::ParticleSnapshot& particles() const {
    if (!snapshot) snapshot = simulation->particles();
    return *snapshot;
  }
};

namespace {

thread_local std::string g_last_error;

int fail(drape::ExitCode code, const std::string& message) {
  g_last_error = message;
  return static_cast<int>(code);
}

// Runs `body` (returning a status code), turning every exception into a status code
// and a message.
template <typename Body>
int guarded(Body&& body) noexcept {
  try {
    return body();
  } catch (const drape::Error& e) {
    return fail(e.code(), e.what());
  } catch (const std::bad_alloc&) {
    return fail(drape::ExitCode::Failure, "out of host memory");
  } catch (const std::exception& e) {
    return fail(drape::ExitCode::Failure, e.what());
  } catch (...) {
    return fail(drape::ExitCode::Failure, "unknown error");
  }
}

int bad_input(const std::string& message) { return fail(drape::ExitCode::BadInput, message); }

std::optional<drape::BackendKind> backend_named(const std::string& name) {
  if (name == "auto") return drape::BackendKind::Auto;
  if (name == "cpu") return drape::BackendKind::Cpu;
  if (name == "opencl") return drape::BackendKind::OpenCL;
  if (name == "cuda") return drape::BackendKind::Cuda;
  return std::nullopt;
}

std::optional<drape::Precision> precision_named(const std::string& name) {
  if (name == "float32") return drape::Precision::Float32;
  if (name == "float64") return drape::Precision::Float64;
  return std::nullopt;
}

// RunOptions from the C strings; NULL keeps the scene's choice. Returns 0 or a status.
int options_from(const char* backend, const char* precision, const char* call, drape::RunOptions& options) {
  if (backend) {
    options.backend = backend_named(backend);
    if (!options.backend)
      return bad_input(std::string(call) + ": unknown backend \"" + backend + "\" (auto, cpu, opencl, cuda)");
  }
  if (precision) {
    options.precision = precision_named(precision);
    if (!options.precision)
      return bad_input(std::string(call) + ": unknown precision \"" + precision + "\" (float32, float64)");
  }
  return 0;
}

drape_sim* create(const char* call, const char* backend, const char* precision, drape::Scene (*read)(const void*),
                  const void* source) {
  drape_sim* created = nullptr;
  guarded([&] {
    drape::RunOptions options;
    if (const int status = options_from(backend, precision, call, options)) return status;
    auto sim = std::make_unique<drape_sim>();
    sim->simulation = std::make_unique<drape::Simulation>(read(source), options);
    sim->backend = sim->simulation->backend_name();
    created = sim.release();
    return 0;
  });
  return created;
}

// Copies `per` values of each live particle, in id order, into `out`.
template <typename T, typename Row>
int copy_rows(const drape_sim* sim, T* out, int64_t capacity, int64_t per, const char* call, Row&& row) {
  if (!sim || !out) return bad_input(std::string(call) + ": sim and the output array must not be NULL");
  return guarded([&] {
    const auto& p = sim->particles();
    const auto needed = static_cast<int64_t>(per * static_cast<int64_t>(p.ids.size()));
    if (capacity < needed)
      return bad_input(std::string(call) + ": capacity " + std::to_string(capacity) + ", " + std::to_string(needed) +
                       " needed");
    for (std::size_t i = 0; i < p.ids.size(); ++i) row(p, i, out + per * static_cast<int64_t>(i));
    return 0;
  });
}

int copy_out(const drape_sim* sim, std::vector<drape::Vec3> drape::ParticleSnapshot::*component, double* xyz,
             int64_t capacity, const char* call) {
  return copy_rows(sim, xyz, capacity, 3, call, [&](const drape::ParticleSnapshot& p, std::size_t i, double* row) {
    for (std::size_t c = 0; c < 3; ++c) row[c] = (p.*component)[i][c];
  });
}

using Write = void (drape::Simulation::*)(const std::vector<std::int64_t>&, const std::vector<drape::Vec3>&);

int write_rows(drape_sim* sim, const int64_t* ids, const double* xyz, int64_t count, Write write, const char* call) {
  if (!sim) return bad_input(std::string(call) + ": sim must not be NULL");
  if (count < 0) return bad_input(std::string(call) + ": count must be >= 0, got " + std::to_string(count));
  if (count > 0 && (!ids || !xyz)) return bad_input(std::string(call) + ": ids and xyz must not be NULL");
  return guarded([&] {
    std::vector<std::int64_t> id_list(ids, ids + count);
    std::vector<drape::Vec3> values(static_cast<std::size_t>(count));
    for (int64_t i = 0; i < count; ++i) values[static_cast<std::size_t>(i)] = {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
    (sim->simulation.get()->*write)(id_list, values);
    sim->snapshot.reset();
    return 0;
  });
}

}  // namespace

extern "C" {

drape_sim* drape_create(const char* scene_json, const char* backend) {
  return drape_create_ex(scene_json, backend, nullptr, nullptr);
}

drape_sim* drape_create_ex(const char* scene_json, const char* backend, const char* precision, const char* base_dir) {
  if (!scene_json) {
    bad_input("drape_create: scene_json must not be NULL");
    return nullptr;
  }
  struct Text {
    const char* json;
    const char* base_dir;
  } text{scene_json, base_dir ? base_dir : "."};
  return create("drape_create", backend, precision,
                [](const void* source) {
                  const auto* t = static_cast<const Text*>(source);
                  return drape::parse_scene(t->json, "scene", t->base_dir);
                },
                &text);
}

drape_sim* drape_load(const char* path, const char* backend, const char* precision) {
  if (!path) {
    bad_input("drape_load: path must not be NULL");
    return nullptr;
  }
  return create("drape_load", backend, precision,
                [](const void* source) { return drape::load_scene_file(static_cast<const char*>(source)); }, path);
}

const char* drape_version(void) { return DRAPE_VERSION_STRING; }  // CMakeLists.txt defines it

const char* drape_backend(const drape_sim* sim) { return sim ? sim->backend.c_str() : ""; }

const char* drape_precision(const drape_sim* sim) {
  if (!sim) return "";
  return sim->simulation->precision() == drape::Precision::Float32 ? "float32" : "float64";
}

int drape_step(drape_sim* sim, int64_t n) {
  if (!sim) return bad_input("drape_step: sim must not be NULL");
  if (n < 0) return bad_input("drape_step: n must be >= 0, got " + std::to_string(n));
  return guarded([&] {
    if (n > 0 && sim->simulation->done())
      return bad_input("drape_step: the run already finished at step " + std::to_string(sim->simulation->step_index()));
    sim->snapshot.reset();
    for (int64_t k = 0; k < n && !sim->simulation->done(); ++k) sim->simulation->advance();
    return 0;
  });
}

int drape_done(const drape_sim* sim) { return sim && sim->simulation->done() ? 1 : 0; }

int64_t drape_particle_count(const drape_sim* sim) {
  if (!sim) {
    bad_input("drape_particle_count: sim must not be NULL");
    return -1;
  }
  int64_t count = -1;
  guarded([&] {
    count = static_cast<int64_t>(sim->particles().ids.size());
    return 0;
  });
  return count;
}

int drape_copy_positions(const drape_sim* sim, double* xyz, int64_t capacity) {
  return copy_out(sim, &drape::ParticleSnapshot::positions, xyz, capacity, "drape_copy_positions");
}

int drape_copy_velocities(const drape_sim* sim, double* xyz, int64_t capacity) {
  return copy_out(sim, &drape::ParticleSnapshot::velocities, xyz, capacity, "drape_copy_velocities");
}

int drape_copy_ids(const drape_sim* sim, int64_t* ids, int64_t capacity) {
  return copy_rows(sim, ids, capacity, 1, "drape_copy_ids",
                   [](const drape::ParticleSnapshot& p, std::size_t i, int64_t* row) { *row = p.ids[i]; });
}

int drape_copy_radii(const drape_sim* sim, double* radii, int64_t capacity) {
  return copy_rows(sim, radii, capacity, 1, "drape_copy_radii",
                   [](const drape::ParticleSnapshot& p, std::size_t i, double* row) { *row = p.radii[i]; });
}

int drape_set_positions(drape_sim* sim, const int64_t* ids, const double* xyz, int64_t count) {
  return write_rows(sim, ids, xyz, count, &drape::Simulation::set_positions, "drape_set_positions");
}

int drape_set_velocities(drape_sim* sim, const int64_t* ids, const double* xyz, int64_t count) {
  return write_rows(sim, ids, xyz, count, &drape::Simulation::set_velocities, "drape_set_velocities");
}

int drape_set_external_forces(drape_sim* sim, const int64_t* ids, const double* xyz, int64_t count) {
  return write_rows(sim, ids, xyz, count, &drape::Simulation::set_external_forces, "drape_set_external_forces");
}

int drape_get_stats(drape_sim* sim, drape_stats* out) {
  if (!sim || !out) return bad_input("drape_get_stats: sim and out must not be NULL");
  return drape_get_run_stats(sim, out, nullptr);
}

int drape_get_run_stats(drape_sim* sim, drape_stats* out, drape_run_stats* extra) {
  if (!sim || !out) return bad_input("drape_get_run_stats: sim and out must not be NULL");
  return guarded([&] {
    const drape::SimulationStats s = sim->simulation->stats();
    if (extra) {
      drape_run_stats e{};
      e.rejected_steps = s.rejected_steps;
      // The scene's fluids are expanded into particles; the stage list still names the stage.
      const auto stages = sim->simulation->stage_list();
      e.has_fluid = std::any_of(stages.begin(), stages.end(), [](const std::string& st) { return st.rfind("fluid:", 0) == 0; });
      e.density_error_average = s.density_error_average;
      e.density_error_max = s.density_error_max;
      e.pressure_iterations = s.pressure_iterations;
      *extra = e;
    }
    drape_stats r{};
    r.step = s.step;
    r.time = s.time;
    r.dt = s.dt;
    r.kinetic_energy = s.kinetic_energy;
    r.potential_energy = s.potential_energy;
    for (int c = 0; c < 3; ++c) r.momentum[c] = s.momentum[c];
    r.max_speed = s.max_speed;
    r.particles = s.particles;
    r.force_evaluations = s.force_evaluations;
    r.contacts = s.contacts;
    r.broad_phase_builds = s.broad_phase_builds;
    r.cg_iterations = s.cg_iterations;
    r.cg_residual = s.cg_residual;
    r.cg_failures = s.cg_failures;
    *out = r;
    return 0;
  });
}

int64_t drape_step_index(const drape_sim* sim) { return sim ? sim->simulation->step_index() : -1; }

double drape_time(const drape_sim* sim) {
  return sim ? sim->simulation->time() : std::numeric_limits<double>::quiet_NaN();
}

const char* drape_last_error(void) { return g_last_error.c_str(); }

void drape_destroy(drape_sim* sim) { delete sim; }  // destructors are noexcept

}  // extern "C"
