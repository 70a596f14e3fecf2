#include "pipeline/system_builder.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "drape/error.hpp"
#include "pipeline/collider_motion.hpp"

namespace drape {

bool has_velocity_dependent_forces(const Scene& scene) {
  if (scene.drag != 0.0) return true;
  if (scene.contacts.enabled && scene.contacts.model == ContactModel::Dem) return true;  // dashpot, friction
  return std::any_of(scene.springs.begin(), scene.springs.end(), [](const Spring& s) { return s.damping != 0.0; });
}

namespace {

std::int64_t next_pow2(std::int64_t x) {
  std::int64_t p = 1;
  while (p < x) p <<= 1;
  return p;
}

// ContactDesc from the scene (see backends/backend.hpp). Cell size: the largest diameter
// over particles and emitters, +0.1% so that rounding of cell coordinates can never put
// two touching spheres into non-adjacent cells. Grid bounds: the initial bounding box
// padded by two cells; particles outside it are clamped into the border cells (still
// correct: neighbours are tested by distance). Its key count is capped near
// max(8·slots, 2^16) by growing the cell size.
void setup_contacts(const Scene& scene, SystemLayout& out) {
  const ContactSettings& cs = scene.contacts;
  ContactDesc& c = out.desc.contacts;
  if (!cs.enabled) return;
  c.enabled = true;
  static_cast<ContactLaw&>(c) = cs;
  c.sortable_begin = out.sortable_begin;
  double r_max = 0.0;
  for (const auto& g : scene.particles) r_max = std::max(r_max, g.radius);
  for (const auto& e : scene.emitters) r_max = std::max(r_max, e.radius);
  const double diameter = 2.0 * r_max;
  if (cs.cell_size && *cs.cell_size < diameter + cs.skin)
    throw SceneError(fmt::format(
        "contacts.cell_size: must be at least the largest particle diameter {:g} plus contacts.skin {:g}, got {:g}",
        diameter, cs.skin, *cs.cell_size));
  c.cell_size = cs.cell_size ? *cs.cell_size : (diameter > 0.0 ? diameter * 1.001 : 1.0) + cs.skin;
  // Keyed slots: the sortable range, and with "cloth" the spring ends below it too (the
  // cloth vertices get keys in the same table: attach_cloth_contacts).
  const std::int64_t m = std::max<std::int64_t>(1, cs.cloth ? out.capacity : out.capacity - out.sortable_begin);
  c.hash_table_size = next_pow2(2 * m);
  const double pad = 2.0 * c.cell_size;
  for (int a = 0; a < 3; ++a) c.grid_origin[a] = out.box_min[a] - pad;
  if (c.broad_phase == BroadPhase::Grid) {
    const double cap = static_cast<double>(std::max<std::int64_t>(8 * m, 1 << 16));
    for (;;) {
      double cells = 1.0;
      for (int a = 0; a < 3; ++a) {
        const double extent = out.box_max[a] + pad - c.grid_origin[a];
        c.grid_dims[a] = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(extent / c.cell_size)));
        cells *= static_cast<double>(c.grid_dims[a]);
      }
      if (cells <= cap) break;
      c.cell_size *= 1.25;
    }
  }
  // What the cells exceed every contact distance by (a grown bounded cell adds to it),
  // less the 0.1% that absorbs rounding in the cell coordinates. Brute force has no grid
  // to keep.
  if (cs.skin > 0.0 && c.broad_phase != BroadPhase::BruteForce)
    out.grid_margin = std::max(0.0, c.cell_size - 1.001 * diameter);
}

}  // namespace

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
  for (const Sphere& sphere : scene.spheres) d.spheres.push_back(placed_sphere(sphere));
  for (const Box& box : scene.boxes) d.boxes.push_back(placed_box(box));
  for (const MeshCollider& mesh : scene.meshes) d.meshes.push_back(placed_mesh(mesh));
  d.emitters = scene.emitters;
  d.radius.assign(n, 0.0);
  out.slot_mass.assign(n, 0.0);
  out.slot_inv_mass.assign(n, 0.0);
  out.initial_state.assign(2 * n, Real4{0, 0, 0, 0});

  bool first = true;
  auto grow_box = [&](const Vec3& p) {
    for (int k = 0; k < 3; ++k) {
      out.box_min[k] = first ? p[k] : std::min(out.box_min[k], p[k]);
      out.box_max[k] = first ? p[k] : std::max(out.box_max[k], p[k]);
    }
    first = false;
  };

  // Slots of the declared particles. Without contacts: slot = id. With contacts: the
  // particles that are spring ends first (they never move slots: CSR lists hold slots),
  // then the free ones (the sortable range, reordered by the broad phase), each part in
  // id order; emitter slots follow either way.
  out.slot_of_id.resize(static_cast<std::size_t>(out.declared));
  {
    std::vector<char> in_spring(static_cast<std::size_t>(out.declared), 0);
    if (scene.contacts.enabled)
      for (const auto& s : scene.springs) in_spring[static_cast<std::size_t>(s.a)] = in_spring[static_cast<std::size_t>(s.b)] = 1;
    std::int64_t next = 0;
    for (int pass = 1; pass >= 0; --pass)
      for (std::int64_t id = 0; id < out.declared; ++id)
        if (in_spring[static_cast<std::size_t>(id)] == pass) out.slot_of_id[static_cast<std::size_t>(id)] = next++;
    out.sortable_begin = 0;
    for (char c : in_spring) out.sortable_begin += c;
  }
  d.slot_id.assign(n, -1);
  for (std::int64_t id = 0; id < out.declared; ++id) d.slot_id[static_cast<std::size_t>(out.slot_of_id[static_cast<std::size_t>(id)])] = id;

  std::size_t id = 0;
  for (const auto& g : scene.particles) {
    for (std::size_t i = 0; i < g.positions.size(); ++i, ++id) {
      const auto slot = static_cast<std::size_t>(out.slot_of_id[id]);
      const Vec3& x = g.positions[i];
      const Vec3 v = (g.pinned || g.velocities.empty()) ? Vec3{0, 0, 0} : g.velocities[i];
      out.initial_state[slot] = {x[0], x[1], x[2], g.pinned ? 0.0 : 1.0 / g.mass};
      out.initial_state[n + slot] = {v[0], v[1], v[2], 1.0};
      d.radius[slot] = g.radius;
      out.slot_mass[slot] = g.mass;
      out.slot_inv_mass[slot] = g.pinned ? 0.0 : 1.0 / g.mass;
      grow_box(x);
    }
  }
  for (const auto& e : scene.emitters) grow_box(e.position);

  // Springs as per-vertex gather lists (CSR): each spring appears at both of its ends.
  std::vector<std::int64_t> count(n + 1, 0);
  auto slot_of = [&](std::int64_t pid) { return static_cast<std::size_t>(out.slot_of_id[static_cast<std::size_t>(pid)]); };
  for (const auto& s : scene.springs) {
    ++count[slot_of(s.a) + 1];
    ++count[slot_of(s.b) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  d.link_offsets = count;
  d.links.resize(static_cast<std::size_t>(count[n]));
  std::vector<std::int64_t> fill(count.begin(), count.end() - 1);
  for (const auto& s : scene.springs) {
    const auto a = slot_of(s.a), b = slot_of(s.b);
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
  setup_contacts(scene, out);
  return out;
}

}  // namespace drape
