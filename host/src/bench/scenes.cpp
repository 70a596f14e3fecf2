#include "bench/scenes.hpp"

#include <cmath>

namespace drape::bench {
namespace {

Scene base_scene(const char* name, Integrator integrator) {
  Scene s;
  s.name = name;
  s.time.integrator = integrator;
  s.time.dt = 1e-3;  // replaced by set_fixed_steps / set_adaptive
  s.time.steps = 1;
  return s;
}

ParticleGroup group(std::vector<Vec3> positions, double mass, bool pinned) {
  ParticleGroup g;
  g.positions = std::move(positions);
  g.mass = mass;
  g.pinned = pinned;
  return g;
}

}  // namespace

Scene oscillator_bank(const std::vector<Oscillator>& oscillators, Integrator integrator) {
  Scene s = base_scene("oscillators", integrator);
  s.gravity = {0, 0, 0};
  const auto n = static_cast<std::int64_t>(oscillators.size());
  std::vector<Vec3> anchors;
  for (std::int64_t i = 0; i < n; ++i) anchors.push_back({0, 0, 10.0 * static_cast<double>(i)});
  s.particles.push_back(group(anchors, 1.0, true));
  for (std::int64_t i = 0; i < n; ++i) {
    const Oscillator& o = oscillators[static_cast<std::size_t>(i)];
    ParticleGroup end = group({{o.rest_length + o.displacement, 0, 10.0 * static_cast<double>(i)}}, o.mass, false);
    end.velocities.push_back({o.velocity, 0, 0});
    s.particles.push_back(end);
    s.springs.push_back({i, n + i, o.stiffness, o.damping, o.rest_length});
  }
  return s;
}

std::pair<double, double> oscillator_exact(const Oscillator& o, double t) {
  const double w0 = std::sqrt(o.stiffness / o.mass);
  const double zeta = o.damping / (2.0 * std::sqrt(o.stiffness * o.mass));
  const double wd = w0 * std::sqrt(1.0 - zeta * zeta);
  const double a = o.displacement, b = (o.velocity + zeta * w0 * o.displacement) / wd;
  const double decay = std::exp(-zeta * w0 * t), c = std::cos(wd * t), s = std::sin(wd * t);
  const double x = decay * (a * c + b * s);
  const double v = decay * ((-a * wd + b * (-zeta * w0)) * s + (b * wd - zeta * w0 * a) * c);
  return {x, v};
}

Scene hanging_chain(int masses, double mass, double stiffness, double spacing, Integrator integrator) {
  Scene s = base_scene("hanging_chain", integrator);
  s.particles.push_back(group({{0, 0, 0}}, mass, true));
  std::vector<Vec3> below;
  for (int i = 1; i <= masses; ++i) below.push_back({0, -spacing * i, 0});
  s.particles.push_back(group(below, mass, false));
  for (int i = 0; i < masses; ++i) s.springs.push_back({i, i + 1, stiffness, 0.0, spacing});
  return s;
}

Scene cloth_patch(int nx, int nz, double spacing, double vertex_mass, double stiffness, Integrator integrator) {
  Scene s = base_scene("cloth_patch", integrator);
  // Two groups: the pinned corners (ids 0, 1) first, then every other vertex.
  auto id_of = [&](int i, int k) -> std::int64_t {
    if (k == 0 && i == 0) return 0;
    if (k == 0 && i == nx - 1) return 1;
    std::int64_t linear = static_cast<std::int64_t>(k) * nx + i;
    return linear + 2 - (linear > 0 ? 1 : 0) - (linear > nx - 1 ? 1 : 0);
  };
  std::vector<Vec3> free_vertices;
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i)
      if (!(k == 0 && (i == 0 || i == nx - 1))) free_vertices.push_back({spacing * i, 0, spacing * k});
  s.particles.push_back(group({{0, 0, 0}, {spacing * (nx - 1), 0, 0}}, vertex_mass, true));
  s.particles.push_back(group(free_vertices, vertex_mass, false));
  const double diagonal = spacing * std::sqrt(2.0);
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      if (i + 1 < nx) s.springs.push_back({id_of(i, k), id_of(i + 1, k), stiffness, 0.0, spacing});
      if (k + 1 < nz) s.springs.push_back({id_of(i, k), id_of(i, k + 1), stiffness, 0.0, spacing});
      if (i + 1 < nx && k + 1 < nz) {
        s.springs.push_back({id_of(i, k), id_of(i + 1, k + 1), stiffness, 0.0, diagonal});
        s.springs.push_back({id_of(i + 1, k), id_of(i, k + 1), stiffness, 0.0, diagonal});
      }
    }
  return s;
}

Scene particle_lattice(std::int64_t count, Integrator integrator) {
  Scene s = base_scene("particle_lattice", integrator);
  const auto side = static_cast<std::int64_t>(std::ceil(std::cbrt(static_cast<double>(count)) - 1e-9));
  const double spacing = 0.05;
  std::vector<Vec3> points;
  points.reserve(static_cast<std::size_t>(count));
  for (std::int64_t k = 0; k < side && static_cast<std::int64_t>(points.size()) < count; ++k)
    for (std::int64_t j = 0; j < side && static_cast<std::int64_t>(points.size()) < count; ++j)
      for (std::int64_t i = 0; i < side && static_cast<std::int64_t>(points.size()) < count; ++i)
        points.push_back({spacing * static_cast<double>(i), 1.0 + spacing * static_cast<double>(j),
                          spacing * static_cast<double>(k)});
  ParticleGroup g = group(std::move(points), 0.001, false);
  g.radius = 0.01;
  s.particles.push_back(std::move(g));
  Plane floor;
  floor.restitution = 0.5;
  floor.friction = 0.1;
  s.planes.push_back(floor);
  return s;
}

Scene spring_network(std::int64_t count, Integrator integrator) {
  const int side = std::max(2, static_cast<int>(std::lround(std::sqrt(static_cast<double>(count)))));
  // 1 cm spacing, 0.1 g per vertex, 10 N/m: ω ≈ 2√(2K/m) ≈ 900 rad/s; dt = 1e-4 is stable.
  return cloth_patch(side, side, 0.01, 1e-4, 10.0, integrator);
}

}  // namespace drape::bench
