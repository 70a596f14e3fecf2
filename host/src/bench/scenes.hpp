// The scenes the benchmarks run, built in code. Oscillators follow the idea of
// tests/oscillators.hpp (each on its own spring from its own pinned anchor, so one run
// holds a whole sweep); the chain, the cloth patch and the lattices are bench's own.
// Time settings are left to the caller (common.hpp: set_fixed_steps / set_adaptive).
#pragma once

#include <cstdint>
#include <vector>

#include "drape/scene.hpp"

namespace drape::bench {

struct Oscillator {
  double stiffness = 1.0;  // K (N/m)
  double damping = 0.0;    // µ (N·s/m, along the spring)
  double mass = 1.0;
  double rest_length = 1.0;
  double displacement = 0.1;  // initial x − L0
  double velocity = 0.0;      // initial v
};

// No gravity. Anchors are particles 0 .. n−1, the moving ends n .. 2n−1, each pair at its
// own z (10 m apart) moving along x.
Scene oscillator_bank(const std::vector<Oscillator>& oscillators, Integrator integrator);

// Closed form (x − L0, v) of one oscillator at time t; underdamped or undamped only.
std::pair<double, double> oscillator_exact(const Oscillator& o, double t);

// A vertical chain of `masses` point masses below a pinned top, at rest length and at
// rest, released under gravity: longitudinal waves on a 1D chain with a fixed end.
Scene hanging_chain(int masses, double mass, double stiffness, double spacing, Integrator integrator);

// A horizontal nx × nz grid (spacing apart, in the x–z plane) of structural (edge) and
// shear (diagonal) springs built as plain springs, pinned at the two corners of its
// first row, falling and swinging under gravity.
Scene cloth_patch(int nx, int nz, double spacing, double vertex_mass, double stiffness, Integrator integrator);

// About `count` free particles on a cubic lattice above a floor plane, falling under
// gravity (the particles-only scaling case).
Scene particle_lattice(std::int64_t count, Integrator integrator);

// A square cloth patch of about `count` vertices (the spring-network scaling case).
Scene spring_network(std::int64_t count, Integrator integrator);

}  // namespace drape::bench
