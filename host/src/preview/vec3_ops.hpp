// The handful of 3-vector operations the preview renderer needs.
#pragma once

#include <cmath>

#include "drape/scene.hpp"

namespace drape::preview {

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 operator*(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
// a / |a|, or `fallback` for a (near) zero vector.
inline Vec3 normalized(const Vec3& a, const Vec3& fallback = {0, 1, 0}) {
  const double n = norm(a);
  return n > 1e-300 ? (1.0 / n) * a : fallback;
}

}  // namespace drape::preview
