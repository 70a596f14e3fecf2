// A closed triangle mesh of the level set {f = threshold} of a scalar field sampled on a
// regular grid: marching cubes with each cube cut into six tetrahedra (marching
// tetrahedra over the Freudenthal split, docs/fluids.md "Surfaces"). Every cube is cut the
// same way, so neighbouring cubes share their face diagonals and each crossing vertex is
// one vertex of the mesh: the surface is closed wherever the field is below the threshold
// on the grid's boundary, with no ambiguous case and no 256-entry table.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "drape/scene.hpp"

namespace drape {

struct ScalarGrid {
  Vec3 origin{0, 0, 0};
  double cell = 0.0;                   // m, the spacing of the samples
  std::array<std::int64_t, 3> dims{};  // samples per axis (>= 2 each)
  std::vector<double> values;          // x fastest: values[i + dims[0] (j + dims[1] k)]
  std::int64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const { return i + dims[0] * (j + dims[1] * k); }
  Vec3 point(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return {origin[0] + cell * double(i), origin[1] + cell * double(j), origin[2] + cell * double(k)};
  }
};

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::int64_t, 3>> triangles;  // counter-clockwise seen from outside (f < threshold)
};

// Inside is f > threshold; the normals point out of it.
TriangleMesh extract_iso_surface(const ScalarGrid& grid, double threshold);

// The volume the mesh encloses (divergence theorem; > 0 for outward normals).
double enclosed_volume(const TriangleMesh& mesh);

}  // namespace drape
