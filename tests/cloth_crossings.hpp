// Counts edges of one part of the cloth passing through triangles of another: the check of
// "no edge through a triangle" for the triangles model (tests/test_cloth_triangle_collision.cpp).
// A crossing is decided by the signs of orientation determinants (the segment's ends on
// opposite sides of the triangle's plane, each clear of it, the line through it inside all
// three edges); touching and coplanar cases do not count.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "drape/scene.hpp"

namespace drape::testing {

inline double orient(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  return ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
}

inline bool segment_crosses_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  // The ends' heights over the plane, as orient / |(b − a) × (c − a)|, must each be clear of
  // rounding (1e-6 of the segment's length): a segment lying in the plane has determinants
  // of rounding with random signs, and is no crossing.
  const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2], vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  const double area2 = std::sqrt(nx * nx + ny * ny + nz * nz);
  const double length = std::sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]));
  const double sp = orient(a, b, c, p), sq = orient(a, b, c, q), clear = 1e-6 * length * area2;
  if (!(area2 > 0) || std::fabs(sp) <= clear || std::fabs(sq) <= clear) return false;
  if (!((sp > 0 && sq < 0) || (sp < 0 && sq > 0))) return false;
  const double e0 = orient(p, q, a, b), e1 = orient(p, q, b, c), e2 = orient(p, q, c, a);
  return (e0 > 0 && e1 > 0 && e2 > 0) || (e0 < 0 && e1 < 0 && e2 < 0);
}

// Edges of the triangles in `edges_of` crossing triangles in `triangles` (vertex indices
// into x), pairs sharing a vertex skipped; brute force.
inline std::int64_t count_crossings(const std::vector<Vec3>& x, const std::vector<std::array<std::int64_t, 3>>& edges_of,
                                    const std::vector<std::array<std::int64_t, 3>>& triangles) {
  std::int64_t count = 0;
  for (const auto& s : edges_of)
    for (int e = 0; e < 3; ++e) {
      const std::int64_t i = s[e], j = s[(e + 1) % 3];
      for (const auto& t : triangles) {
        if (t[0] == i || t[1] == i || t[2] == i || t[0] == j || t[1] == j || t[2] == j) continue;
        count += segment_crosses_triangle(x[static_cast<std::size_t>(i)], x[static_cast<std::size_t>(j)],
                                          x[static_cast<std::size_t>(t[0])], x[static_cast<std::size_t>(t[1])],
                                          x[static_cast<std::size_t>(t[2])]);
      }
    }
  return count;
}

}  // namespace drape::testing
