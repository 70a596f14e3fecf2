// Regular particle lattices: the points min + spacing * (i, j, k) inside the box
// [min, max], x fastest, then y, then z, optionally jittered by a Philox stream so that a
// scene is reproducible on every backend.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "drape/scene.hpp"

namespace drape::scene_sources {

struct LatticeSpec {
  Vec3 min{0, 0, 0};
  Vec3 max{0, 0, 0};
  double spacing = 1.0;  // > 0
  double jitter = 0.0;   // in units of spacing, >= 0
  std::uint64_t seed = 0;
};

// Points along each axis, as doubles: a tiny spacing can ask for more than any integer
// holds, and the count must be checked against the limits before anything is allocated.
std::array<double, 3> lattice_axis_counts(const LatticeSpec& spec);
double lattice_point_count(const LatticeSpec& spec);

// The points; call only after lattice_point_count has been checked against the limits.
std::vector<Vec3> generate_lattice(const LatticeSpec& spec);

}  // namespace drape::scene_sources
