// Spring oscillators built as scenes: particle i hangs on its own spring from its own
// pinned anchor (no gravity), moving along x. With several of them in one scene a
// single run sweeps a whole range of stiffnesses or dampings.
#pragma once

#include <cmath>
#include <vector>

#include "backend_matrix.hpp"

namespace drape::testing {

struct OscillatorSpec {
  double stiffness = 1.0;  // K
  double damping = 0.0;    // µ (N·s/m along the spring)
  double mass = 1.0;
  double rest_length = 1.0;
  double displacement = 0.1;  // initial x − L0
  double velocity = 0.0;      // initial v
};

// Anchors are the particles 0 .. n−1, the moving ends n .. 2n−1; each oscillator sits at
// its own z so that none touches another.
inline Scene oscillator_scene(const std::vector<OscillatorSpec>& specs, double dt, std::int64_t steps,
                              Integrator integrator) {
  Scene s = empty_scene(dt, steps, integrator);
  s.gravity = {0, 0, 0};
  ParticleGroup anchors, ends;
  anchors.mass = 1.0;
  anchors.pinned = true;
  const auto n = static_cast<std::int64_t>(specs.size());
  for (std::int64_t i = 0; i < n; ++i) anchors.positions.push_back({0, 0, 10.0 * static_cast<double>(i)});
  s.particles.push_back(anchors);
  for (std::int64_t i = 0; i < n; ++i) {
    const auto& o = specs[static_cast<std::size_t>(i)];
    ParticleGroup end;
    end.mass = o.mass;
    end.positions.push_back({o.rest_length + o.displacement, 0, 10.0 * static_cast<double>(i)});
    end.velocities.push_back({o.velocity, 0, 0});
    s.particles.push_back(end);
    s.springs.push_back({i, n + i, o.stiffness, o.damping, o.rest_length});
  }
  return s;
}

// Closed form of the undamped oscillator's displacement and velocity.
inline std::pair<double, double> undamped_exact(const OscillatorSpec& o, double t) {
  const double w = std::sqrt(o.stiffness / o.mass);
  return {o.displacement * std::cos(w * t) + o.velocity / w * std::sin(w * t),
          -o.displacement * w * std::sin(w * t) + o.velocity * std::cos(w * t)};
}

// Least-squares slope of log(y) against log(x).
inline double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace drape::testing
