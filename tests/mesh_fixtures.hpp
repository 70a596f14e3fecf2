// Meshes the mesh-collider tests build in code: an icosphere (closed, outward-wound), a
// random triangle soup with degenerate and sliver triangles, and the winding number that
// says whether a point is inside a closed mesh.
#pragma once

#include <array>
#include <cmath>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "drape/scene.hpp"

namespace drape::testing {

// An icosahedron whose faces are split into 4 `subdivisions` times, vertices pushed onto
// the sphere: 20 · 4^subdivisions triangles, counter-clockwise seen from outside.
inline MeshCollider icosphere(int subdivisions, double radius, Vec3 centre = {0, 0, 0}) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::int64_t, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                                {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                                {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                                {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  const auto unit = [](const Vec3& x) {
    const double n = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    return Vec3{x[0] / n, x[1] / n, x[2] / n};
  };
  for (auto& x : v) x = unit(x);
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<std::int64_t, std::int64_t>, std::int64_t> midpoint;
    const auto mid = [&](std::int64_t a, std::int64_t b) {
      const auto key = std::minmax(a, b);
      const auto found = midpoint.find(key);
      if (found != midpoint.end()) return found->second;
      v.push_back(unit({v[a][0] + v[b][0], v[a][1] + v[b][1], v[a][2] + v[b][2]}));
      return midpoint[key] = static_cast<std::int64_t>(v.size()) - 1;
    };
    std::vector<std::array<std::int64_t, 3>> finer;
    for (const auto& [a, b, c] : f) {
      const std::int64_t ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      finer.insert(finer.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
    }
    f = std::move(finer);
  }
  MeshCollider mesh;
  mesh.path = "icosphere";
  for (const auto& x : v) mesh.vertices.push_back({radius * x[0], radius * x[1], radius * x[2]});
  mesh.triangles = f;
  mesh.translation = centre;
  return mesh;
}

// The generalised winding number of a closed mesh around p (Van Oosterom–Strackee solid
// angles): 1 inside, 0 outside, for a closed outward-wound mesh.
inline double winding_number(const std::vector<std::array<Vec3, 3>>& triangles, const Vec3& p) {
  double total = 0;
  for (const auto& t : triangles) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = t[0][k] - p[k];
      b[k] = t[1][k] - p[k];
      c[k] = t[2][k] - p[k];
    }
    const auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    const double bc[3] = {b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]};
    const double la = std::sqrt(dot(a, a)), lb = std::sqrt(dot(b, b)), lc = std::sqrt(dot(c, c));
    total += 2.0 * std::atan2(dot(a, bc), la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb);
  }
  return total / (4.0 * M_PI);
}

// Random triangles in the unit cube, with every eighth degenerate (a repeated corner,
// or three collinear corners) and every eighth a sliver (one corner 1e-9 off an edge).
inline std::vector<std::array<Vec3, 3>> random_soup(std::size_t count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), small(-0.05, 0.05);
  std::vector<std::array<Vec3, 3>> soup;
  for (std::size_t i = 0; i < count; ++i) {
    const Vec3 a{u(rng), u(rng), u(rng)};
    const Vec3 b{a[0] + small(rng), a[1] + small(rng), a[2] + small(rng)};
    Vec3 c{a[0] + small(rng), a[1] + small(rng), a[2] + small(rng)};
    switch (i % 8) {
      case 1: c = b; break;                                                                    // repeated corner
      case 3: c = {2 * b[0] - a[0], 2 * b[1] - a[1], 2 * b[2] - a[2]}; break;                 // collinear
      case 5: c = {0.5 * (a[0] + b[0]) + 1e-9, 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])}; break;  // sliver
      case 7: soup.push_back({a, a, a}); continue;                                             // a point
      default: break;
    }
    soup.push_back({a, b, c});
  }
  return soup;
}

}  // namespace drape::testing
