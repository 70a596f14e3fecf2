#include "cpu_reference/triangle_distance.hpp"

#include <algorithm>
#include <cmath>

namespace drape::reference {
namespace {

// Below this |(b - a) × (c - a)| / (longest edge)², the triangle is treated as its three
// edges: its height is then under 1e-10 of its length, far below any thickness.
constexpr double kSliverRatio = 1e-10;
// Cosine between the motion and the outward direction below which a start within the
// radius counts as moving closer.
constexpr double kTangentTolerance = 1e-9;

Point3 closest_point_on_segment(const Point3& p, const Point3& a, const Point3& b) {
  const Point3 ab = b - a;
  const double length2 = ab.squaredNorm();
  if (!(length2 > 0)) return a;
  const double t = std::clamp((p - a).dot(ab) / length2, 0.0, 1.0);
  return a + t * ab;
}

// The unit normal of a non-degenerate triangle, or false.
bool face_normal(const Point3& a, const Point3& b, const Point3& c, Point3& normal) {
  const Point3 n = (b - a).cross(c - a);
  const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  const double length = n.norm();
  if (!(length > kSliverRatio * longest2)) return false;
  normal = n / length;
  return true;
}

// Whether p projects into the triangle (edges included), given its unit normal.
bool projects_inside(const Point3& p, const Point3& a, const Point3& b, const Point3& c, const Point3& n) {
  return (b - a).cross(p - a).dot(n) >= 0 && (c - b).cross(p - b).dot(n) >= 0 && (a - c).cross(p - c).dot(n) >= 0;
}

// Entry of x0 + s d into the ball of `radius` around centre (x0 outside it).
double sphere_entry(const Point3& centre, const Point3& x0, const Point3& d, double radius) {
  const Point3 m = x0 - centre;
  const double f0 = m.squaredNorm() - radius * radius;
  const double a = d.squaredNorm(), b = m.dot(d);
  if (!(f0 > 0) || !(a > 0) || b >= 0) return kNoContact;
  const double disc = b * b - a * f0;
  if (disc < 0) return kNoContact;
  return f0 / (-b + std::sqrt(disc));  // the smaller root, without cancellation
}

// Entry into the side of the capsule around edge pq (the cylinder between its end
// planes); the end caps are the vertex balls.
double cylinder_entry(const Point3& p, const Point3& q, const Point3& x0, const Point3& d, double radius) {
  const Point3 u = q - p;
  const double length2 = u.squaredNorm();
  if (!(length2 > 0)) return kNoContact;
  const Point3 m = x0 - p;
  const Point3 m_perp = m - (m.dot(u) / length2) * u, d_perp = d - (d.dot(u) / length2) * u;
  const double f0 = m_perp.squaredNorm() - radius * radius;
  const double a = d_perp.squaredNorm(), b = m_perp.dot(d_perp);
  if (!(f0 > 0) || !(a > 0) || b >= 0) return kNoContact;
  const double disc = b * b - a * f0;
  if (disc < 0) return kNoContact;
  const double s = f0 / (-b + std::sqrt(disc));
  const double t = (m + s * d).dot(u) / length2;
  return t >= 0 && t <= 1 ? s : kNoContact;
}

// Entry through one of the faces offset by ±radius along the normal (x0 outside the slab).
double face_entry(const Point3& a, const Point3& b, const Point3& c, const Point3& n, const Point3& x0,
                  const Point3& d, double radius) {
  const double h0 = (x0 - a).dot(n), hd = d.dot(n);
  const double side = h0 > 0 ? 1.0 : -1.0;
  if (!(std::fabs(h0) > radius) || !(hd * side < 0)) return kNoContact;
  const double s = (side * radius - h0) / hd;
  return projects_inside(x0 + s * d, a, b, c, n) ? s : kNoContact;
}

}  // namespace

// The edges are always tried, the face's projection only when p projects inside: a point
// on an edge or a corner then gets distance 0 exactly, which the projection onto a
// sliver's plane (its normal known only to eps / sin of its smallest angle) would miss.
Point3 closest_point_on_triangle(const Point3& p, const Point3& a, const Point3& b, const Point3& c) {
  Point3 best = closest_point_on_segment(p, a, b);
  for (const auto& [u, v] : {std::pair{b, c}, std::pair{c, a}}) {
    const Point3 q = closest_point_on_segment(p, u, v);
    if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
  }
  Point3 n;
  if (face_normal(a, b, c, n) && projects_inside(p, a, b, c, n)) {
    const Point3 q = p - (p - a).dot(n) * n;
    if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
  }
  return best;
}

double sweep_triangle(const Point3& a, const Point3& b, const Point3& c, const Point3& x0, const Point3& x1,
                      double radius) {
  const Point3 d = x1 - x0;
  const Point3 m = x0 - closest_point_on_triangle(x0, a, b, c);
  const double distance2 = m.squaredNorm();
  if (distance2 <= radius * radius) {
    // Closer by more than rounding: a particle sliding on the surface (d along it, its
    // distance the contact distance to a few ulps) is not taken for one pushing in.
    if (distance2 > 0) return d.dot(m) < -kTangentTolerance * d.norm() * std::sqrt(distance2) ? 0.0 : kNoContact;
    return d.squaredNorm() > 0 ? 0.0 : kNoContact;  // on the triangle itself: any motion goes deeper
  }
  double s = kNoContact;
  Point3 n;
  if (face_normal(a, b, c, n)) s = face_entry(a, b, c, n, x0, d, radius);
  for (const auto& [p, q] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
    s = std::min(s, cylinder_entry(p, q, x0, d, radius));
  for (const Point3& v : {a, b, c}) s = std::min(s, sphere_entry(v, x0, d, radius));
  return s <= 1.0 ? std::max(s, 0.0) : kNoContact;
}

}  // namespace drape::reference
