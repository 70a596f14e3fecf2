// The C API over drape::Simulation. Every entry point catches everything: a C caller
// (or a Python/Julia/Rust FFI) cannot unwind a C++ exception.
#include "drape/drape_c.h"

#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <string>

#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

struct drape_sim {
  std::unique_ptr<drape::Simulation> simulation;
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

using Component = std::vector<drape::Vec3> drape::ParticleSnapshot::*;

int copy_out(const drape_sim* sim, Component component, double* xyz, int64_t capacity, const char* call) {
  if (!sim || !xyz) return bad_input(std::string(call) + ": sim and xyz must not be NULL");
  return guarded([&] {
    const auto& values = sim->particles().*component;
    const auto needed = static_cast<int64_t>(3 * values.size());
    if (capacity < needed)
      return bad_input(std::string(call) + ": capacity " + std::to_string(capacity) + " doubles, " +
                       std::to_string(needed) + " needed");
    for (std::size_t i = 0; i < values.size(); ++i)
      for (std::size_t c = 0; c < 3; ++c) xyz[3 * i + c] = values[i][c];
    return 0;
  });
}

}  // namespace

extern "C" {

drape_sim* drape_create(const char* scene_json, const char* backend) {
  drape_sim* created = nullptr;
  guarded([&] {
    if (!scene_json) return bad_input("drape_create: scene_json must not be NULL");
    drape::RunOptions options;
    if (backend) {
      options.backend = backend_named(backend);
      if (!options.backend)
        return bad_input(std::string("drape_create: unknown backend \"") + backend +
                         "\" (auto, cpu, opencl, cuda)");
    }
    auto sim = std::make_unique<drape_sim>();
    sim->simulation = std::make_unique<drape::Simulation>(drape::parse_scene(scene_json), options);
    created = sim.release();
    return 0;
  });
  return created;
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

double drape_time(const drape_sim* sim) {
  return sim ? sim->simulation->time() : std::numeric_limits<double>::quiet_NaN();
}

const char* drape_last_error(void) { return g_last_error.c_str(); }

void drape_destroy(drape_sim* sim) { delete sim; }  // destructors are noexcept

}  // extern "C"
