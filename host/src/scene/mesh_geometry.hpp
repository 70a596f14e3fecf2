// A mesh collider's triangles where the simulation sees them (its transform applied), and
// the facts `drape validate` reports about it.
#pragma once

#include <array>
#include <vector>

#include "drape/scene.hpp"

namespace drape {

using WorldTriangle = std::array<Vec3, 3>;

// q v q* for a unit quaternion q = (w, x, y, z), and the product a b (b first, then a).
Vec3 rotated(const std::array<double, 4>& q, const Vec3& v);
std::array<double, 4> quaternion_product(const std::array<double, 4>& a, const std::array<double, 4>& b);

// translation + R(rotation) · (scale · x) for every corner, in the file's face order.
std::vector<WorldTriangle> world_triangles(const MeshCollider& mesh);

struct Bounds {
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
};
Bounds bounds_of(const std::vector<WorldTriangle>& triangles);

// Closed: every edge (a pair of vertex indices, either direction) belongs to exactly two
// triangles. A file that repeats a vertex along a seam reads as open.
bool is_closed(const MeshCollider& mesh);

}  // namespace drape
