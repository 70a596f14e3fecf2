// Every physics test body runs on every backend × precision built into this drape.
// A backend that is built but has no device here (cuda on a machine without a GPU)
// skips with the reason instead of failing.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "backends/registry.hpp"
#include "drape/scene.hpp"
#include "drape/simulation.hpp"

namespace drape::testing {

struct BackendCase {
  BackendKind backend;
  Precision precision;
};

inline std::vector<BackendCase> all_backend_cases() {
  std::vector<BackendCase> cases;
  for (BackendKind b : {BackendKind::Cpu, BackendKind::OpenCL, BackendKind::Cuda}) {
#ifndef DRAPE_HAVE_OPENCL
    if (b == BackendKind::OpenCL) continue;
#endif
#ifndef DRAPE_HAVE_CUDA
    if (b == BackendKind::Cuda) continue;
#endif
    for (Precision p : {Precision::Float64, Precision::Float32}) cases.push_back({b, p});
  }
  return cases;
}

inline std::vector<BackendCase> float64_backend_cases() {
  std::vector<BackendCase> cases;
  for (const auto& c : all_backend_cases())
    if (c.precision == Precision::Float64) cases.push_back(c);
  return cases;
}

inline std::string case_name(const ::testing::TestParamInfo<BackendCase>& info) {
  return std::string(to_string(info.param.backend)) + "_" + to_string(info.param.precision);
}

// Reason the backend cannot run here, or empty.
inline std::string unavailable_reason(BackendKind b) {
  for (const auto& a : probe_backends())
    if (a.name == to_string(b)) return a.available ? "" : a.reason;
  return "unknown backend";
}

// Unit roundoff of the precision, for tolerances.
inline double epsilon_of(Precision p) { return p == Precision::Float32 ? 1.1920929e-07 : 2.220446049250313e-16; }

class BackendTest : public ::testing::TestWithParam<BackendCase> {
 protected:
  void SetUp() override {
    const std::string why = unavailable_reason(GetParam().backend);
    if (!why.empty()) GTEST_SKIP() << to_string(GetParam().backend) << " not available here: " << why;
  }
  RunOptions options() const {
    RunOptions o;
    o.backend = GetParam().backend;
    o.precision = GetParam().precision;
    return o;
  }
  Precision precision() const { return GetParam().precision; }
  bool is_float32() const { return GetParam().precision == Precision::Float32; }
};

// Scenes built in code for the tests.
inline Scene empty_scene(double dt, std::int64_t steps, Integrator integrator) {
  Scene s;
  s.name = "test";
  s.time.dt = dt;
  s.time.steps = steps;
  s.time.output_every = steps;
  s.time.integrator = integrator;
  return s;
}

inline ParticleGroup particles_at(std::vector<Vec3> positions, std::vector<Vec3> velocities, double mass,
                                  double radius = 0.0, bool pinned = false) {
  ParticleGroup g;
  g.positions = std::move(positions);
  g.velocities = std::move(velocities);
  g.mass = mass;
  g.radius = radius;
  g.pinned = pinned;
  return g;
}

// Runs to the end and returns the final particles.
inline ParticleSnapshot run_to_end(Simulation& sim) {
  while (!sim.done()) sim.advance();
  return sim.particles();
}

inline const std::vector<Integrator>& all_integrators() {
  static const std::vector<Integrator> all = {Integrator::ExplicitEuler, Integrator::SymplecticEuler,
                                              Integrator::Verlet,        Integrator::Rk4,
                                              Integrator::Dopri5,        Integrator::CashKarp,
                                              Integrator::ImplicitEuler};
  return all;
}

}  // namespace drape::testing
