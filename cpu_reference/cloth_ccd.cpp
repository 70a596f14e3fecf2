#include "cpu_reference/cloth_ccd.hpp"

#include <algorithm>
#include <cmath>

namespace drape::reference {
namespace {

// Below this |(b − a) × (c − a)| / (longest edge)², a triangle is handled as its edges
// (as triangle_distance.cpp does), and two edges as parallel.
constexpr double kSliverRatio = 1e-10;
constexpr int kBisections = 80;  // halves [0, 1] below 1e-24: the root to double precision

struct Cubic {
  double c0 = 0, c1 = 0, c2 = 0, c3 = 0;
  double operator()(double t) const { return ((c3 * t + c2) * t + c1) * t + c0; }
};

// ((x1 − x0) × (x2 − x0)) · (x3 − x0) over t, each e_i = A_i + t B_i.
Cubic coplanarity_cubic(const Quad& x0, const Quad& x1) {
  Point3 A[3], B[3];
  for (int i = 0; i < 3; ++i) {
    A[i] = x0[i + 1] - x0[0];
    B[i] = (x1[i + 1] - x1[0]) - A[i];
  }
  const Point3 aa = A[0].cross(A[1]), ab = A[0].cross(B[1]) + B[0].cross(A[1]), bb = B[0].cross(B[1]);
  return {aa.dot(A[2]), aa.dot(B[2]) + ab.dot(A[2]), ab.dot(B[2]) + bb.dot(A[2]), bb.dot(B[2])};
}

// The distance of the vertex nearest to the plane of the other three, scaled: |f| over
// the largest face area of the tetrahedron (twice it), so |f| <= tolerance · this means a touch.
double largest_face(const Quad& x) {
  const Point3 e1 = x[1] - x[0], e2 = x[2] - x[0], e3 = x[3] - x[0];
  return std::max({e1.cross(e2).norm(), e2.cross(e3).norm(), e3.cross(e1).norm(), (x[2] - x[1]).cross(x[3] - x[1]).norm()});
}

// Roots of c1 + 2 c2 t + 3 c3 t² in (0, 1).
int turning_points(const Cubic& f, double out[2]) {
  const double a = 3 * f.c3, b = 2 * f.c2, c = f.c1;
  const double scale = std::max({std::fabs(a), std::fabs(b), std::fabs(c)});
  int n = 0;
  auto keep = [&](double t) {
    if (t > 0 && t < 1) out[n++] = t;
  };
  if (!(scale > 0)) return 0;
  if (std::fabs(a) <= 1e-14 * scale) {
    if (std::fabs(b) > 1e-14 * scale) keep(-c / b);
    return n;
  }
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return 0;
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));  // no cancellation
  if (q != 0) keep(c / q);
  keep(q / a);
  if (n == 2 && out[0] > out[1]) std::swap(out[0], out[1]);
  return n;
}

double bisect(const Cubic& f, double lo, double hi) {
  const bool lo_negative = f(lo) < 0;
  for (int k = 0; k < kBisections && hi - lo > 0; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    ((f(mid) < 0) == lo_negative ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The unit normal the impulse acts along, turned to the first feature's side at t = 0.
Point3 impact_normal(Point3 n, const Weights& c, const Quad& x0, const Quad& x1) {
  const Point3 start = combine(c, x0), motion = combine(c, x1) - start;
  const double length = n.norm();
  if (length > 0) n /= length;
  if (!(length > 0)) {
    if (start.norm() > 0) n = start.normalized();
    else if (motion.norm() > 0) n = -motion.normalized();
    else n = Point3::UnitZ();
  }
  const double side = start.dot(n);
  if (side < 0 || (side == 0 && motion.dot(n) > 0)) n = -n;
  return n;
}

template <typename Closest, typename Normal>
Impact first_impact(const Quad& x0, const Quad& x1, double tolerance, Closest closest, Normal normal) {
  Impact impact;
  const CoplanarTimes times = coplanar_times(x0, x1, tolerance);
  for (int k = 0; k < times.count; ++k) {
    const Quad x = lerp_quad(x0, x1, times.t[k]);
    const FeatureClosest near = closest(x);
    if (!(near.distance <= tolerance)) continue;
    impact.t = times.t[k];
    impact.c = near.c;
    impact.normal = impact_normal(normal(x), near.c, x0, x1);
    return impact;
  }
  return impact;
}

// A non-degenerate normal or zero.
Point3 guarded(const Point3& n, double length2) { return n.norm() > kSliverRatio * length2 ? n : Point3::Zero(); }

}  // namespace

FeatureClosest vertex_triangle_closest(const Quad& x) {
  const Point3 &p = x[0], &a = x[1], &b = x[2], &c = x[3];
  const Point3 n = (b - a).cross(c - a);
  const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  const double n2 = n.squaredNorm();
  if (std::sqrt(n2) > kSliverRatio * longest2) {
    const double wa = (b - p).cross(c - p).dot(n) / n2, wb = (c - p).cross(a - p).dot(n) / n2;
    const double wc = 1 - wa - wb;
    if (wa >= 0 && wb >= 0 && wc >= 0) return {{1, -wa, -wb, -wc}, (p - (wa * a + wb * b + wc * c)).norm()};
  }
  // Outside the face (or a sliver): the nearest of the three edges.
  FeatureClosest best;
  best.distance = INFINITY;
  const int ends[3][2] = {{1, 2}, {2, 3}, {3, 1}};
  for (const auto& e : ends) {
    const Point3 ab = x[e[1]] - x[e[0]];
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0 ? std::clamp((p - x[e[0]]).dot(ab) / l2, 0.0, 1.0) : 0.0;
    const double d = (p - (x[e[0]] + t * ab)).norm();
    if (d < best.distance) {
      best.distance = d;
      best.c = {1, 0, 0, 0};
      best.c[e[0]] = -(1 - t);
      best.c[e[1]] = -t;
    }
  }
  return best;
}

// Ericson, Real-Time Collision Detection, 5.1.9.
FeatureClosest edge_edge_closest(const Quad& x) {
  const Point3 d1 = x[1] - x[0], d2 = x[3] - x[2], r = x[0] - x[2];
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, u = 0;
  if (a > 0 && e > 0) {
    const double c = d1.dot(r), b = d1.dot(d2), denom = a * e - b * b;
    s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;  // parallel: any s
    u = (b * s + f) / e;
    if (u < 0) {
      u = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else if (u > 1) {
      u = 1;
      s = std::clamp((b - c) / a, 0.0, 1.0);
    }
  } else if (e > 0) {
    u = std::clamp(f / e, 0.0, 1.0);
  } else if (a > 0) {
    s = std::clamp(-d1.dot(r) / a, 0.0, 1.0);
  }
  FeatureClosest out{{1 - s, s, -(1 - u), -u}, 0.0};
  out.distance = combine(out.c, x).norm();
  return out;
}

CoplanarTimes coplanar_times(const Quad& x0, const Quad& x1, double tolerance) {
  const Cubic f = coplanarity_cubic(x0, x1);
  double breaks[4] = {0, 0, 0, 1};
  double turns[2];
  const int nt = turning_points(f, turns);
  int nb = 1;
  for (int k = 0; k < nt; ++k) breaks[nb++] = turns[k];
  breaks[nb++] = 1;
  CoplanarTimes out;
  auto add = [&](double t) { out.t[out.count++] = t; };
  for (int k = 0; k < nb; ++k) {
    const double t = breaks[k], ft = f(t);
    if (ft == 0 || std::fabs(ft) <= tolerance * largest_face(lerp_quad(x0, x1, t))) add(t);  // on or near the plane
    if (k + 1 < nb) {
      const double fr = f(breaks[k + 1]);
      if ((ft < 0 && fr > 0) || (ft > 0 && fr < 0)) add(bisect(f, t, breaks[k + 1]));  // a crossing in between
    }
  }
  std::sort(out.t.begin(), out.t.begin() + out.count);
  return out;
}

Quad lerp_quad(const Quad& x0, const Quad& x1, double t) {
  Quad x;
  for (int k = 0; k < 4; ++k) x[k] = x0[k] + t * (x1[k] - x0[k]);
  return x;
}

Impact vertex_triangle_impact(const Quad& x0, const Quad& x1, double tolerance) {
  return first_impact(x0, x1, tolerance, vertex_triangle_closest, [](const Quad& x) {
    const Point3 n = (x[2] - x[1]).cross(x[3] - x[1]);
    return guarded(n, std::max({(x[2] - x[1]).squaredNorm(), (x[3] - x[2]).squaredNorm(), (x[1] - x[3]).squaredNorm()}));
  });
}

Impact edge_edge_impact(const Quad& x0, const Quad& x1, double tolerance) {
  return first_impact(x0, x1, tolerance, edge_edge_closest, [](const Quad& x) {
    const Point3 a = x[1] - x[0], b = x[3] - x[2];
    return guarded(a.cross(b), std::sqrt(a.squaredNorm() * b.squaredNorm()));
  });
}

}  // namespace drape::reference
