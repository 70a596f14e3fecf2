// A bounding-volume hierarchy over a static triangle soup, in flat arrays so that the
// same layout can be uploaded to a device (docs/meshes.md): the cpu backend's mesh
// collider queries, with brute-force oracles of the same contract for the tests.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cpu_reference/triangle_distance.hpp"
#include "drape/scene.hpp"

namespace drape::reference {

// Nodes are stored depth first: node 0 is the root, an inner node's left child is the
// next node and its right child is node_first[i]; a leaf (node_count[i] > 0) holds the
// triangles node_first[i] .. node_first[i] + node_count[i] - 1 of the leaf order.
struct TriangleBvh {
  std::vector<double> corners;             // 9 per triangle in leaf order: a, b, c
  std::vector<std::int32_t> triangle_id;   // per triangle in leaf order: its index in the input
  std::vector<double> node_bounds;         // 6 per node: lo x y z, hi x y z
  std::vector<std::int32_t> node_first;
  std::vector<std::int32_t> node_count;
  std::int32_t depth = 0;                  // levels below the root: the traversal stack needs depth + 1
  std::int64_t node_total() const { return static_cast<std::int64_t>(node_first.size()); }
};

inline constexpr int kBvhLeafSize = 4;
inline constexpr int kBvhMaxDepth = 60;  // median splits: log2(triangles / leaf) levels, ~25 at the limit

// Median split on the longest axis of the centroids' bounds, down to kBvhLeafSize.
TriangleBvh build_triangle_bvh(const std::vector<std::array<Vec3, 3>>& triangles);

// The triangle nearest to p within `radius` (distance <= radius), ties to the lowest
// input index; triangle -1 when none is that close.
struct NearestTriangle {
  std::int32_t triangle = -1;
  double distance = 0.0;
  Point3 point = Point3::Zero();  // its closest point to p
};
NearestTriangle nearest_triangle(const TriangleBvh& bvh, const Point3& p, double radius);
NearestTriangle nearest_triangle_brute_force(const std::vector<std::array<Vec3, 3>>& triangles, const Point3& p,
                                             double radius);

// The first contact of the segment x0 -> x1 at `radius` (sweep_triangle), s <= 1, ties to
// the lowest input index; triangle -1 when none.
struct FirstContact {
  std::int32_t triangle = -1;
  double s = kNoContact;
};
FirstContact first_contact(const TriangleBvh& bvh, const Point3& x0, const Point3& x1, double radius);
FirstContact first_contact_brute_force(const std::vector<std::array<Vec3, 3>>& triangles, const Point3& x0,
                                       const Point3& x1, double radius);

// Corner k (0..2) of the triangle at leaf-order position i.
inline Point3 bvh_corner(const TriangleBvh& bvh, std::int64_t i, int k) {
  const double* c = bvh.corners.data() + 9 * i + 3 * k;
  return {c[0], c[1], c[2]};
}

}  // namespace drape::reference
