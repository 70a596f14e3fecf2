#include "pipeline/cloth_builder.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "drape/error.hpp"

namespace drape {
namespace {

[[noreturn]] void bad_cloth(std::size_t k, const std::string& what) {
  throw Error(ExitCode::BadInput, fmt::format("cloth[{}]: {}", k, what));
}

void check_cloth(const Cloth& c, std::size_t k) {
  const bool grid = c.mesh_path.empty() && c.mesh_vertices.empty();
  if (grid) {
    if (c.rows < 2 || c.cols < 2) bad_cloth(k, fmt::format("a grid needs rows, cols >= 2, got {} x {}", c.rows, c.cols));
    if (!(c.spacing > 0.0)) bad_cloth(k, "grid spacing must be > 0");
  } else if (c.mesh_triangles.empty()) {
    bad_cloth(k, "a mesh needs triangles");
  }
  const std::int64_t count = grid ? c.rows * c.cols : static_cast<std::int64_t>(c.mesh_vertices.size());
  if (!(c.total_mass > 0.0)) bad_cloth(k, "total_mass must be > 0");
  for (auto p : c.pins)
    if (p < 0 || p >= count) bad_cloth(k, fmt::format("pin {} is not a vertex (the cloth has {})", p, count));
  for (const auto& t : c.mesh_triangles)
    for (auto v : t)
      if (v < 0 || v >= count) bad_cloth(k, fmt::format("a triangle refers to vertex {} (the cloth has {})", v, count));
}

// Vertex positions of one cloth, in vertex order.
std::vector<Vec3> cloth_positions(const Cloth& c) {
  if (!c.mesh_vertices.empty() || !c.mesh_path.empty()) return c.mesh_vertices;
  std::vector<Vec3> x;
  x.reserve(static_cast<std::size_t>(c.rows * c.cols));
  for (std::int64_t r = 0; r < c.rows; ++r)
    for (std::int64_t col = 0; col < c.cols; ++col) {
      Vec3 p;
      for (int d = 0; d < 3; ++d)
        p[d] = c.origin[d] + double(col) * c.spacing * c.u[d] + double(r) * c.spacing * c.v[d];
      x.push_back(p);
    }
  return x;
}

void add_spring(Scene& scene, std::int64_t a, std::int64_t b, const ClothSprings& s) {
  Spring sp;
  sp.a = a;
  sp.b = b;
  sp.stiffness = s.stiffness;
  sp.damping = s.damping;
  scene.springs.push_back(sp);
}

bool has_family(const ClothSprings& s) { return s.stiffness > 0.0 || s.damping > 0.0; }

void grid_springs(const Cloth& c, std::int64_t base, Scene& scene) {
  const std::int64_t R = c.rows, C = c.cols;
  auto id = [&](std::int64_t r, std::int64_t col) { return base + r * C + col; };
  // Ordered by the first end (row-major), so the CSR lists come out in a regular order.
  for (std::int64_t r = 0; r < R; ++r)
    for (std::int64_t col = 0; col < C; ++col) {
      if (has_family(c.structural)) {
        if (col + 1 < C) add_spring(scene, id(r, col), id(r, col + 1), c.structural);
        if (r + 1 < R) add_spring(scene, id(r, col), id(r + 1, col), c.structural);
      }
      if (has_family(c.shear) && r + 1 < R && col + 1 < C) {
        add_spring(scene, id(r, col), id(r + 1, col + 1), c.shear);
        add_spring(scene, id(r, col + 1), id(r + 1, col), c.shear);
      }
      if (has_family(c.bend)) {
        if (col + 2 < C) add_spring(scene, id(r, col), id(r, col + 2), c.bend);
        if (r + 2 < R) add_spring(scene, id(r, col), id(r + 2, col), c.bend);
        if (c.bend_diagonal && r + 2 < R && col + 2 < C) {
          add_spring(scene, id(r, col), id(r + 2, col + 2), c.bend);
          add_spring(scene, id(r, col + 2), id(r + 2, col), c.bend);
        }
      }
    }
}

void grid_triangles(const Cloth& c, std::int64_t base, std::int32_t cloth_index, ClothSurfaces& out) {
  for (std::int64_t r = 0; r + 1 < c.rows; ++r)
    for (std::int64_t col = 0; col + 1 < c.cols; ++col) {
      const std::int64_t a = base + r * c.cols + col, b = a + 1, d = a + c.cols, e = d + 1;
      out.triangles.push_back({a, b, e});
      out.triangles.push_back({a, e, d});
      out.cloth_of_triangle.push_back(cloth_index);
      out.cloth_of_triangle.push_back(cloth_index);
    }
}

void mesh_springs(const Cloth& c, std::int64_t base, Scene& scene) {
  // Edge (lo, hi) -> opposite vertices of the triangles that share it.
  std::map<std::pair<std::int64_t, std::int64_t>, std::vector<std::int64_t>> edges;
  for (const auto& t : c.mesh_triangles)
    for (int e = 0; e < 3; ++e) {
      const std::int64_t a = t[e], b = t[(e + 1) % 3], opposite = t[(e + 2) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back(opposite);
    }
  if (has_family(c.structural))
    for (const auto& [edge, opposite] : edges) add_spring(scene, base + edge.first, base + edge.second, c.structural);
  if (has_family(c.bend)) {
    std::map<std::pair<std::int64_t, std::int64_t>, bool> bends;
    for (const auto& [edge, opposite] : edges) {
      if (opposite.size() != 2 || opposite[0] == opposite[1]) continue;  // boundary or non-manifold edge
      const auto key = std::make_pair(std::min(opposite[0], opposite[1]), std::max(opposite[0], opposite[1]));
      if (edges.count(key) || bends.count(key)) continue;  // already joined
      bends[key] = true;
      add_spring(scene, base + key.first, base + key.second, c.bend);
    }
  }
}

}  // namespace

ClothSurfaces expand_cloths(Scene& scene) {
  ClothSurfaces out;
  if (scene.cloths.empty()) return out;
  out.cloths = scene.cloths;
  out.first_id = scene.declared_particle_count();
  std::int64_t base = out.first_id;
  for (std::size_t k = 0; k < scene.cloths.size(); ++k) {
    const Cloth& c = scene.cloths[k];
    check_cloth(c, k);
    const std::vector<Vec3> x = cloth_positions(c);
    const auto count = static_cast<std::int64_t>(x.size());
    if (base + count > kMaxParticles)
      bad_cloth(k, fmt::format("the scene would hold {} particles, over the limit of {}", base + count, kMaxParticles));
    const double mass = c.total_mass / double(count);
    // Vertices as particle groups: runs of pinned and free vertices, in vertex order.
    std::vector<bool> pinned(static_cast<std::size_t>(count), false);
    for (auto p : c.pins) pinned[static_cast<std::size_t>(p)] = true;
    for (std::int64_t i = 0; i < count;) {
      std::int64_t j = i;
      while (j < count && pinned[static_cast<std::size_t>(j)] == pinned[static_cast<std::size_t>(i)]) ++j;
      ParticleGroup g;
      g.positions.assign(x.begin() + i, x.begin() + j);
      g.mass = mass;
      g.radius = c.thickness;
      g.pinned = pinned[static_cast<std::size_t>(i)];
      scene.particles.push_back(std::move(g));
      i = j;
    }
    if (c.mesh_path.empty() && c.mesh_vertices.empty()) {
      grid_springs(c, base, scene);
      grid_triangles(c, base, static_cast<std::int32_t>(k), out);
    } else {
      mesh_springs(c, base, scene);
      for (const auto& t : c.mesh_triangles) {
        out.triangles.push_back({base + t[0], base + t[1], base + t[2]});
        out.cloth_of_triangle.push_back(static_cast<std::int32_t>(k));
      }
    }
    base += count;
  }
  if (static_cast<std::int64_t>(scene.springs.size()) > kMaxSprings)
    throw Error(ExitCode::BadInput, fmt::format("cloth: {} springs, over the limit of {}", scene.springs.size(), kMaxSprings));
  out.vertex_count = base - out.first_id;
  scene.cloths.clear();
  return out;
}

void attach_cloth_aerodynamics(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id,
                               SystemDesc& desc) {
  desc.triangles.clear();
  desc.triangle_offsets.clear();
  desc.vertex_triangles.clear();
  for (std::size_t t = 0; t < surfaces.triangles.size(); ++t) {
    const Cloth& c = surfaces.cloths[static_cast<std::size_t>(surfaces.cloth_of_triangle[t])];
    if (!(c.drag > 0.0)) continue;
    SurfaceTriangle tri;
    for (int k = 0; k < 3; ++k)
      tri.v[k] = static_cast<std::int32_t>(slot_of_id[static_cast<std::size_t>(surfaces.triangles[t][k])]);
    tri.wind = c.wind;
    tri.drag = c.drag;
    desc.triangles.push_back(tri);
  }
  if (desc.triangles.empty()) return;
  const auto n = static_cast<std::size_t>(desc.capacity);
  std::vector<std::int64_t> count(n + 1, 0);
  for (const auto& tri : desc.triangles)
    for (auto v : tri.v) ++count[static_cast<std::size_t>(v) + 1];
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  desc.triangle_offsets = count;
  desc.vertex_triangles.resize(static_cast<std::size_t>(count[n]));
  std::vector<std::int64_t> fill(count.begin(), count.end() - 1);
  for (std::size_t t = 0; t < desc.triangles.size(); ++t)
    for (auto v : desc.triangles[t].v)
      desc.vertex_triangles[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<std::int32_t>(t);
}

void attach_cloth_contacts(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id, bool enabled,
                           SystemDesc& desc) {
  ContactDesc& c = desc.contacts;
  c.cloth_begin = c.cloth_end = 0;
  if (!enabled || !c.enabled || surfaces.vertex_count == 0) return;
  const auto first = static_cast<std::size_t>(surfaces.first_id);
  const std::int64_t begin = slot_of_id[first];
  for (std::int64_t v = 0; v < surfaces.vertex_count; ++v) {
    const std::int64_t slot = slot_of_id[first + static_cast<std::size_t>(v)];
    if (slot >= c.sortable_begin || slot != begin + v)
      throw Error(ExitCode::BadInput,
                  fmt::format("contacts.cloth: cloth vertex {} is in no spring, so it cannot collide with the particles "
                              "(give every vertex a spring, or set \"cloth\": false in contacts)",
                              v));
  }
  c.cloth_begin = begin;
  c.cloth_end = begin + surfaces.vertex_count;
}

void attach_cloth_self_collision(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id,
                                 SystemDesc& desc) {
  desc.self_slots.clear();
  desc.self_exclusion_offsets.clear();
  desc.self_exclusions.clear();
  // Cloth of each vertex id (relative to first_id), and which cloths take part.
  std::vector<std::int32_t> cloth_of(static_cast<std::size_t>(surfaces.vertex_count), -1);
  {
    std::int64_t base = 0;
    for (std::size_t k = 0; k < surfaces.cloths.size(); ++k) {
      const std::int64_t count = surfaces.cloths[k].vertex_count();
      if (surfaces.cloths[k].self_collision && surfaces.cloths[k].self_collision_model == SelfCollisionModel::Spheres)
        for (std::int64_t v = base; v < base + count; ++v) cloth_of[static_cast<std::size_t>(v)] = static_cast<std::int32_t>(k);
      base += count;
    }
  }
  // Mesh adjacency (triangle edges) of the vertices taking part, by local id.
  std::vector<std::vector<std::int64_t>> adjacent(cloth_of.size());
  for (const auto& t : surfaces.triangles)
    for (int e = 0; e < 3; ++e) {
      const std::int64_t a = t[e] - surfaces.first_id, b = t[(e + 1) % 3] - surfaces.first_id;
      if (cloth_of[static_cast<std::size_t>(a)] < 0) continue;
      adjacent[static_cast<std::size_t>(a)].push_back(b);
      adjacent[static_cast<std::size_t>(b)].push_back(a);
    }
  for (auto& a : adjacent) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  std::vector<std::pair<std::int32_t, std::int64_t>> members;  // (slot, local id), ascending slot
  for (std::size_t v = 0; v < cloth_of.size(); ++v) {
    if (cloth_of[v] < 0) continue;
    const std::int64_t slot = slot_of_id[static_cast<std::size_t>(surfaces.first_id) + v];
    if (desc.contacts.enabled && slot >= desc.contacts.sortable_begin)
      throw Error(ExitCode::BadInput,
                  fmt::format("cloth[{}]: self_collision needs every vertex in a spring (vertex {} is in none)",
                              cloth_of[v], static_cast<std::int64_t>(v)));
    members.emplace_back(static_cast<std::int32_t>(slot), static_cast<std::int64_t>(v));
  }
  if (members.empty()) return;
  std::sort(members.begin(), members.end());
  desc.self_exclusion_offsets.push_back(0);
  std::vector<std::int64_t> ring, next, seen;
  for (const auto& [slot, v] : members) {
    desc.self_slots.push_back(slot);
    // Breadth-first over kSelfExclusionRings rings (symmetric: graph distance).
    seen.assign(1, v);
    ring.assign(1, v);
    for (int r = 0; r < kSelfExclusionRings; ++r) {
      next.clear();
      for (auto u : ring)
        for (auto w : adjacent[static_cast<std::size_t>(u)])
          if (std::find(seen.begin(), seen.end(), w) == seen.end()) {
            seen.push_back(w);
            next.push_back(w);
          }
      ring.swap(next);
    }
    std::vector<std::int32_t> excl;
    for (auto w : seen)
      if (w != v) excl.push_back(static_cast<std::int32_t>(slot_of_id[static_cast<std::size_t>(surfaces.first_id + w)]));
    std::sort(excl.begin(), excl.end());
    desc.self_exclusions.insert(desc.self_exclusions.end(), excl.begin(), excl.end());
    desc.self_exclusion_offsets.push_back(static_cast<std::int64_t>(desc.self_exclusions.size()));
  }
}

double triangle_collision_thickness(const Cloth& cloth) {
  if (cloth.self_collision_thickness > 0) return cloth.self_collision_thickness;
  if (cloth.mesh_vertices.empty()) return kTriangleThicknessFraction * cloth.spacing;
  double sum = 0;
  std::int64_t count = 0;
  for (const auto& t : cloth.mesh_triangles)
    for (int e = 0; e < 3; ++e) {
      const Vec3& a = cloth.mesh_vertices[static_cast<std::size_t>(t[e])];
      const Vec3& b = cloth.mesh_vertices[static_cast<std::size_t>(t[(e + 1) % 3])];
      sum += std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      ++count;
    }
  return kTriangleThicknessFraction * sum / static_cast<double>(std::max<std::int64_t>(count, 1));
}

void attach_cloth_triangle_collision(const ClothSurfaces& surfaces, const std::vector<std::int64_t>& slot_of_id,
                                     SystemDesc& desc) {
  auto& out = desc.cloth_triangles;
  out.triangles.clear();
  out.thickness.clear();
  std::vector<double> thickness(surfaces.cloths.size(), 0.0);
  for (std::size_t k = 0; k < surfaces.cloths.size(); ++k) {
    const Cloth& c = surfaces.cloths[k];
    if (c.self_collision && c.self_collision_model == SelfCollisionModel::Triangles) {
      thickness[k] = triangle_collision_thickness(c);
      if (!(thickness[k] > 0)) bad_cloth(k, "self_collision: the triangles model needs a thickness > 0");
    }
  }
  for (std::size_t t = 0; t < surfaces.triangles.size(); ++t) {
    const double h = thickness[static_cast<std::size_t>(surfaces.cloth_of_triangle[t])];
    if (!(h > 0)) continue;
    std::array<std::int32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) tri[k] = static_cast<std::int32_t>(slot_of_id[static_cast<std::size_t>(surfaces.triangles[t][k])]);
    out.triangles.push_back(tri);
    out.thickness.push_back(h);
  }
}

}  // namespace drape
