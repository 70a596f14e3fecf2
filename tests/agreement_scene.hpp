// A scene that exercises every stage of the foundation at once: springs with damping,
// drag, gravity, a plane and a sphere that particles hit, pinned particles and an
// emitter. Used to compare backends and to check reruns.
#pragma once

#include "backend_matrix.hpp"

namespace drape::testing {

inline Scene everything_scene(Integrator integrator, std::int64_t steps) {
  Scene s = empty_scene(0.004, steps, integrator);
  s.time.output_every = 25;
  s.drag = 0.3;
  // A 6 × 5 net hanging from two pinned corners, above a sphere and a floor.
  const int rows = 5, cols = 6;
  ParticleGroup net;
  net.mass = 0.01;
  net.radius = 0.02;
  ParticleGroup pins = net;
  pins.pinned = true;
  auto id = [&](int r, int c) { return static_cast<std::int64_t>(r * cols + c); };
  // Declared in id order: one group per particle keeps ids = r * cols + c.
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      ParticleGroup g = (r == 0 && (c == 0 || c == cols - 1)) ? pins : net;
      g.positions = {{0.1 * c - 0.25, 0.9, 0.1 * r - 0.2}};
      g.velocities = {{0.05 * r, 0.0, -0.03 * c}};
      s.particles.push_back(g);
    }
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      if (c + 1 < cols) s.springs.push_back({id(r, c), id(r, c + 1), 40.0, 0.02, std::nullopt});
      if (r + 1 < rows) s.springs.push_back({id(r, c), id(r + 1, c), 40.0, 0.02, std::nullopt});
      if (r + 1 < rows && c + 1 < cols) s.springs.push_back({id(r, c), id(r + 1, c + 1), 10.0, 0.0, std::nullopt});
    }
  // A few free particles thrown at the sphere and the floor.
  s.particles.push_back(particles_at({{-0.6, 0.5, 0.0}, {0.6, 0.3, 0.1}, {0.0, 1.5, 0.05}},
                                     {{3.0, 0.0, 0.0}, {-2.0, 1.0, 0.0}, {0.0, -4.0, 0.0}}, 0.02, 0.03));
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.5, 0.2});
  s.spheres.push_back({{0, 0.45, 0}, 0.25, 0.7, 0.1, {}});
  Emitter e;
  e.position = {0.3, 0.2, -0.3};
  e.direction = {0, 1, 0};
  e.speed = 2.0;
  e.spread_deg = 20;
  e.rate = 500;
  e.lifetime = 0.15;
  e.max_particles = 60;
  e.mass = 0.001;
  e.radius = 0.01;
  e.seed = 11;
  s.emitters.push_back(e);
  return s;
}

}  // namespace drape::testing
