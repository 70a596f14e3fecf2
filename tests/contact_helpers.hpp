// Shared pieces of the contact and grid tests: scenes of spheres, and skipping on a
// backend whose contact ops are not implemented yet.
#pragma once

#include <memory>
#include <random>
#include <string>

#include "backend_matrix.hpp"
#include "drape/error.hpp"

namespace drape::testing {

inline bool is_not_implemented(const std::exception& e) {
  return std::string(e.what()).find("not implemented on the") != std::string::npos;
}

// Runs `stmt`; a not-implemented op skips the test.
#define DRAPE_OR_SKIP(stmt)                                  \
  try {                                                      \
    stmt;                                                    \
  } catch (const ::drape::Error& e_) {                       \
    if (::drape::testing::is_not_implemented(e_)) GTEST_SKIP() << e_.what(); \
    throw;                                                   \
  }

inline Scene contact_scene(ContactModel model, double dt, std::int64_t steps) {
  Scene s = empty_scene(dt, steps, Integrator::SymplecticEuler);
  s.gravity = {0, 0, 0};
  s.contacts.enabled = true;
  s.contacts.model = model;
  return s;
}

// A box of five planes around x, z in [-half, half], open at the top, its floor at y = 0.
inline void add_open_box(Scene& s, double half, double restitution, double floor_friction, double wall_friction) {
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, restitution, floor_friction});
  s.planes.push_back({{-half, 0, 0}, {1, 0, 0}, restitution, wall_friction});
  s.planes.push_back({{half, 0, 0}, {-1, 0, 0}, restitution, wall_friction});
  s.planes.push_back({{0, 0, -half}, {0, 0, 1}, restitution, wall_friction});
  s.planes.push_back({{0, 0, half}, {0, 0, -1}, restitution, wall_friction});
}

// A scene's final particles on the cpu reference in float64: the oracle that agreement
// tests compare a backend with.
inline ParticleSnapshot reference_run(const Scene& s) {
  RunOptions ro;
  ro.backend = BackendKind::Cpu;
  ro.precision = Precision::Float64;
  Simulation ref(s, ro);
  return run_to_end(ref);
}

inline double kinetic(const ParticleSnapshot& p, const std::vector<double>& mass) {
  double k = 0;
  for (std::size_t i = 0; i < p.ids.size(); ++i) {
    const auto& v = p.velocities[i];
    k += 0.5 * mass[i] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  }
  return k;
}

}  // namespace drape::testing
