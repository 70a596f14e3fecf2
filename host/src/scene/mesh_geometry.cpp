#include "scene/mesh_geometry.hpp"

#include <algorithm>
#include <utility>

namespace drape {

// q v q* for a unit quaternion q = (w, u): v + 2w (u × v) + 2 u × (u × v).
Vec3 rotated(const std::array<double, 4>& q, const Vec3& v) {
  const double w = q[0];
  const Vec3 u{q[1], q[2], q[3]};
  const Vec3 t{2 * (u[1] * v[2] - u[2] * v[1]), 2 * (u[2] * v[0] - u[0] * v[2]), 2 * (u[0] * v[1] - u[1] * v[0])};
  return {v[0] + w * t[0] + (u[1] * t[2] - u[2] * t[1]), v[1] + w * t[1] + (u[2] * t[0] - u[0] * t[2]),
          v[2] + w * t[2] + (u[0] * t[1] - u[1] * t[0])};
}

std::array<double, 4> quaternion_product(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

std::vector<WorldTriangle> world_triangles(const MeshCollider& mesh) {
  std::vector<Vec3> world;
  world.reserve(mesh.vertices.size());
  for (const Vec3& x : mesh.vertices) {
    const Vec3 r = rotated(mesh.rotation, {mesh.scale * x[0], mesh.scale * x[1], mesh.scale * x[2]});
    world.push_back({r[0] + mesh.translation[0], r[1] + mesh.translation[1], r[2] + mesh.translation[2]});
  }
  std::vector<WorldTriangle> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    triangles.push_back({world[static_cast<std::size_t>(t[0])], world[static_cast<std::size_t>(t[1])],
                         world[static_cast<std::size_t>(t[2])]});
  return triangles;
}

Bounds bounds_of(const std::vector<WorldTriangle>& triangles) {
  Bounds b;
  if (triangles.empty()) return b;
  b.lo = b.hi = triangles[0][0];
  for (const auto& t : triangles)
    for (const Vec3& x : t)
      for (int k = 0; k < 3; ++k) {
        b.lo[k] = std::min(b.lo[k], x[k]);
        b.hi[k] = std::max(b.hi[k], x[k]);
      }
  return b;
}

bool is_closed(const MeshCollider& mesh) {
  std::vector<std::pair<std::int64_t, std::int64_t>> edges;
  edges.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) edges.emplace_back(std::minmax(t[k], t[(k + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) return false;
    i = j;
  }
  return !edges.empty();
}

}  // namespace drape
