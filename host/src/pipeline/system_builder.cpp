#include "pipeline/system_builder.hpp"

#include <algorithm>
#include <cmath>

namespace drape {

bool has_velocity_dependent_forces(const Scene& scene) {
  if (scene.drag != 0.0) return true;
  return std::any_of(scene.springs.begin(), scene.springs.end(), [](const Spring& s) { return s.damping != 0.0; });
}

SystemLayout build_system(const Scene& scene, Precision precision) {
  SystemLayout out;
  out.declared = scene.declared_particle_count();
  std::int64_t emitted = 0;
  for (const auto& e : scene.emitters) emitted += e.max_particles;
  out.capacity = out.declared + emitted;
  const auto n = static_cast<std::size_t>(out.capacity);

  SystemDesc& d = out.desc;
  d.precision = precision;
  d.capacity = out.capacity;
  d.gravity = scene.gravity;
  d.drag = scene.drag;
  d.planes = scene.planes;
  d.spheres = scene.spheres;
  d.emitters = scene.emitters;
  d.radius.assign(n, 0.0);
  out.slot_mass.assign(n, 0.0);
  out.initial_state.assign(2 * n, Real4{0, 0, 0, 0});

  bool first = true;
  auto grow_box = [&](const Vec3& p) {
    for (int k = 0; k < 3; ++k) {
      out.box_min[k] = first ? p[k] : std::min(out.box_min[k], p[k]);
      out.box_max[k] = first ? p[k] : std::max(out.box_max[k], p[k]);
    }
    first = false;
  };

  std::size_t slot = 0;
  for (const auto& g : scene.particles) {
    for (std::size_t i = 0; i < g.positions.size(); ++i, ++slot) {
      const Vec3& x = g.positions[i];
      const Vec3 v = (g.pinned || g.velocities.empty()) ? Vec3{0, 0, 0} : g.velocities[i];
      out.initial_state[slot] = {x[0], x[1], x[2], g.pinned ? 0.0 : 1.0 / g.mass};
      out.initial_state[n + slot] = {v[0], v[1], v[2], 1.0};
      d.radius[slot] = g.radius;
      out.slot_mass[slot] = g.mass;
      grow_box(x);
    }
  }
  for (const auto& e : scene.emitters) grow_box(e.position);

  // Springs as per-vertex gather lists (CSR): each spring appears at both of its ends.
  std::vector<std::int64_t> count(n + 1, 0);
  for (const auto& s : scene.springs) {
    ++count[static_cast<std::size_t>(s.a) + 1];
    ++count[static_cast<std::size_t>(s.b) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  d.link_offsets = count;
  d.links.resize(static_cast<std::size_t>(count[n]));
  std::vector<std::int64_t> fill(count.begin(), count.end() - 1);
  for (const auto& s : scene.springs) {
    const auto a = static_cast<std::size_t>(s.a), b = static_cast<std::size_t>(s.b);
    double rest = 0.0;
    if (s.rest_length) {
      rest = *s.rest_length;
    } else {
      const Real4& xa = out.initial_state[a];
      const Real4& xb = out.initial_state[b];
      rest = std::sqrt((xa[0] - xb[0]) * (xa[0] - xb[0]) + (xa[1] - xb[1]) * (xa[1] - xb[1]) +
                       (xa[2] - xb[2]) * (xa[2] - xb[2]));
    }
    out.rest_lengths.push_back(rest);
    d.links[static_cast<std::size_t>(fill[a]++)] = {static_cast<std::int32_t>(b), rest, s.stiffness, s.damping};
    d.links[static_cast<std::size_t>(fill[b]++)] = {static_cast<std::int32_t>(a), rest, s.stiffness, s.damping};
  }
  return out;
}

}  // namespace drape
