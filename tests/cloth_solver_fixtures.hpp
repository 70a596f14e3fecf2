#pragma once
// Bodies the position- and block-based cloth solvers' tests share (test_xpbd, test_vbd):
// a hanging chain and its closed-form static stretch, the square test cloth, and the
// stiff cloth on which explicit Euler exits 3 and a stable solver must not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "drape/error.hpp"
#include "drape/scene_io.hpp"

namespace drape::testing {

inline constexpr double kChainGravity = 9.81;  // |g| of a Scene's default gravity

// A vertical chain into `s`: a pinned particle at the origin and `free` masses below it,
// springs of rest length `rest` between neighbours.
inline void add_hanging_chain(Scene& s, int free, double mass, double stiffness, double rest) {
  s.particles.push_back(particles_at({{0, 0, 0}}, {}, mass, 0.0, true));
  std::vector<Vec3> below;
  for (int i = 1; i <= free; ++i) below.push_back({0, -rest * i, 0});
  s.particles.push_back(particles_at(below, {}, mass));
  for (int i = 0; i < free; ++i) s.springs.push_back({i, i + 1, stiffness, 0.5, rest});
}

// Largest distance of a chain's vertices from its static equilibrium: spring j (from the
// top, 1-based) carries the weight of the free - j + 1 masses below it.
inline double chain_equilibrium_error(const ParticleSnapshot& p, int free, double mass, double stiffness,
                                      double rest) {
  double y = 0.0, worst = 0.0;
  for (int j = 1; j <= free; ++j) {
    y -= rest + (free - j + 1) * mass * kChainGravity / stiffness;
    worst = std::max(worst, std::abs(p.positions[j][1] - y) + std::abs(p.positions[j][0]) + std::abs(p.positions[j][2]));
  }
  return worst;
}

inline Cloth square_cloth(std::int64_t n, double stiffness, double damping) {
  Cloth c;
  c.rows = c.cols = n;
  c.spacing = 0.05;
  c.origin = {0, 1, 0};
  c.u = {1, 0, 0};
  c.v = {0, -1, 0};
  c.total_mass = 0.1;
  c.structural = {stiffness, damping};
  c.shear = {stiffness / 4, damping / 4};
  c.bend = {stiffness / 20, damping / 20};
  c.pins = {0, n - 1};
  return c;
}

inline Scene stiff_cloth(Integrator integrator, std::int64_t steps) {
  Scene s = empty_scene(1.0 / 60, steps, integrator);
  s.cloths.push_back(square_cloth(6, 1e6, 10.0));
  return s;
}

// At dt = 1/60 on the stiff cloth symplectic Euler exits 3; `integrator` stays finite and
// slow, keeps its pins, and lets the cloth hang.
inline void expect_stable_on_the_stiff_cloth(Integrator integrator, const RunOptions& options) {
  {
    Simulation explicit_sim(stiff_cloth(Integrator::SymplecticEuler, 120), options);
    EXPECT_THROW(run_to_end(explicit_sim), UnstableError);
  }
  Simulation sim(stiff_cloth(integrator, 120), options);
  const ParticleSnapshot start = sim.particles();
  double max_speed = 0;
  while (!sim.done()) {
    sim.advance();
    max_speed = std::max(max_speed, sim.stats().max_speed);
  }
  const ParticleSnapshot p = sim.particles();
  EXPECT_LT(max_speed, 5.0);
  for (const Vec3& x : p.positions) {
    ASSERT_TRUE(std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]));
    EXPECT_LT(std::hypot(x[0] - 0.125, x[1] - 0.875, x[2]), 1.0);
  }
  for (std::int64_t pin : {0, 5})
    for (int d = 0; d < 3; ++d) EXPECT_EQ(p.positions[pin][d], start.positions[pin][d]) << "pinned vertex " << pin;
  EXPECT_LT(p.positions[33][1], 0.75) << "the cloth hangs";
}

// drape::validate's message for a scene it refuses with exit 2; "" when it accepts it.
inline std::string validate_refusal(const Scene& s) {
  try {
    validate(s);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    return e.what();
  }
  return "";
}

}  // namespace drape::testing
