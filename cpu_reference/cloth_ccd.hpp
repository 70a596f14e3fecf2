// The narrow phase of cloth triangle collision (docs/cloth_collision.md), in double
// precision: closest points (with the weights the impulses are spread by) and continuous
// collision detection of a vertex against a triangle and of an edge against an edge over
// a step in which every vertex moves on a straight line, x(t) = x0 + t (x1 − x0), t in [0, 1].
//
// Both primitives are written as four vertices and four weights c (summing to 0) whose
// combination Σ c_k x_k is the vector from the second feature's point to the first's:
//   vertex–triangle (p; a, b, c):  c = (1, −βa, −βb, −βc), β the barycentrics;
//   edge–edge (p0 p1; q0 q1):      c = (1 − s, s, −(1 − u), −u), s and u along the edges.
#pragma once

#include <array>

#include "cpu_reference/triangle_distance.hpp"

namespace drape::reference {

using Quad = std::array<Point3, 4>;
using Weights = std::array<double, 4>;

// The closest pair of points between the two features of `x` (the vertex–triangle or
// edge–edge reading above), as weights, and its distance |Σ c_k x_k|.
struct FeatureClosest {
  Weights c{};
  double distance = 0.0;
};
FeatureClosest vertex_triangle_closest(const Quad& x);
FeatureClosest edge_edge_closest(const Quad& x);

// The roots in [0, 1] of the coplanarity cubic of the four moving vertices,
// ((x1 − x0) × (x2 − x0)) · (x3 − x0) = 0 at time t, ascending, plus the times (the ends
// and the cubic's turning points) where one vertex comes within `tolerance` of the plane of
// the other three without crossing it (a touch). At most 7.
struct CoplanarTimes {
  std::array<double, 8> t{};
  int count = 0;
};
CoplanarTimes coplanar_times(const Quad& x0, const Quad& x1, double tolerance);

// The first impact over the step: the earliest coplanar time at which the two features
// are within `tolerance` of each other; t = kNoContact when none. `normal` is the unit
// normal at the impact (the triangle's, or the two edges' cross product; the start
// separation when those vanish), turned towards the first feature's side at t = 0.
struct Impact {
  double t = kNoContact;
  Weights c{};
  Point3 normal = Point3::UnitZ();
};
Impact vertex_triangle_impact(const Quad& x0, const Quad& x1, double tolerance);
Impact edge_edge_impact(const Quad& x0, const Quad& x1, double tolerance);

// The positions at time t of the linear motion.
Quad lerp_quad(const Quad& x0, const Quad& x1, double t);

// Σ c_k x_k.
inline Point3 combine(const Weights& c, const Quad& x) { return c[0] * x[0] + c[1] * x[1] + c[2] * x[2] + c[3] * x[3]; }

}  // namespace drape::reference
