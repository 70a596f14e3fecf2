// Point and swept-point queries against one triangle, in double precision, for the mesh
// colliders (docs/meshes.md). Robust for degenerate triangles (a segment or a point:
// handled as their edges) and for points on edges and vertices.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace drape::reference {

using Point3 = Eigen::Vector3d;

// The point of triangle abc nearest to p.
Point3 closest_point_on_triangle(const Point3& p, const Point3& a, const Point3& b, const Point3& c);

// Returned by sweep_triangle when the segment never comes within the radius.
inline constexpr double kNoContact = 2.0;

// The first s in [0, 1] at which x0 + s (x1 - x0) is within `radius` of triangle abc: the
// entry into the triangle inflated by the radius (its two offset faces and the capsules
// around its edges, whose union it is). A start already within the radius gives 0 when
// the segment moves closer (by more than a 1e-9 cosine: sliding along is not) (the inflated triangle is convex, so a start moving away
// never comes back), else kNoContact.
double sweep_triangle(const Point3& a, const Point3& b, const Point3& c, const Point3& x0, const Point3& x1,
                      double radius);

}  // namespace drape::reference
