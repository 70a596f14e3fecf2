#include "cpu_reference/collide.hpp"

#include <cmath>
#include <limits>

namespace drape::reference {
namespace {

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

template <typename Real>
V3<Real> to_v3(const Vec3& v) { return V3<Real>(Real(v[0]), Real(v[1]), Real(v[2])); }

// The earliest contact of the segment x0 -> x1 with one collider.
template <typename Real>
struct Impact {
  Real s = Real(2);  // fraction of the segment; > 1: none
  V3<Real> point;    // centre of the particle at contact (on the inflated surface)
  V3<Real> normal;   // outward unit normal there
  Real restitution = 0, friction = 0;
};

template <typename Real>
void plane_impact(const Plane& pl, const V3<Real>& x0, const V3<Real>& x1, Real r, Impact<Real>& best) {
  const V3<Real> n = to_v3<Real>(pl.normal), p = to_v3<Real>(pl.point);
  const Real d0 = (x0 - p).dot(n) - r;
  const Real d1 = (x1 - p).dot(n) - r;
  if (d1 >= 0) return;  // ends outside: no crossing (a straight segment cannot dip in and out)
  // Started inside (initial overlap, or rounding after a previous impact): contact at s = 0.
  const Real s = d0 > 0 ? d0 / (d0 - d1) : Real(0);
  if (s >= best.s) return;
  best.s = s;
  best.point = x0 + s * (x1 - x0);
  best.point -= ((best.point - p).dot(n) - r) * n;  // exactly on the surface
  best.normal = n;
  best.restitution = Real(pl.restitution);
  best.friction = Real(pl.friction);
}

template <typename Real>
void sphere_impact(const Sphere& sp, const V3<Real>& x0, const V3<Real>& x1, Real r, Impact<Real>& best) {
  const V3<Real> c = to_v3<Real>(sp.center);
  const Real big_r = Real(sp.radius) + r;
  const V3<Real> d = x1 - x0, m = x0 - c;
  const Real f0 = m.squaredNorm() - big_r * big_r;
  Real s;
  if (f0 <= 0) {
    if ((x1 - c).squaredNorm() >= big_r * big_r && f0 == 0) return;  // touching, leaving
    s = 0;  // started inside
  } else {
    // |m + s d|^2 = R^2  ->  a s^2 + 2 b s + f0 = 0, entering root.
    const Real a = d.squaredNorm();
    const Real b = m.dot(d);
    if (a <= 0 || b >= 0) return;  // not moving, or moving away
    const Real disc = b * b - a * f0;
    if (disc < 0) return;
    s = f0 / (-b + std::sqrt(disc));  // the smaller root, in a form without cancellation
    if (s > 1) return;
  }
  if (s >= best.s) return;
  const V3<Real> at = x0 + s * d;
  V3<Real> n = at - c;
  const Real len = n.norm();
  n = len > 0 ? V3<Real>(n / len) : V3<Real>(0, 1, 0);
  best.s = s;
  best.point = c + big_r * n;
  best.normal = n;
  best.restitution = Real(sp.restitution);
  best.friction = Real(sp.friction);
}

// Reflects the velocity at impact: normal part scaled by -e, tangential part shortened by
// Coulomb friction mu * (normal impulse per mass), never reversed.
template <typename Real>
V3<Real> reflect(const V3<Real>& v, const Impact<Real>& hit) {
  const Real vn = v.dot(hit.normal);
  if (vn >= 0) return v;  // already separating
  V3<Real> vt = v - vn * hit.normal;
  const Real vt_len = vt.norm();
  const Real dvn = -(Real(1) + hit.restitution) * vn;
  if (vt_len > 0) vt *= std::max(Real(0), Real(1) - hit.friction * dvn / vt_len);
  return vt - hit.restitution * vn * hit.normal;
}

}  // namespace

template <typename Real>
void resolve_collider_impacts(ParticleMotion<Real>& mo, Real r, Real dt, const std::vector<Plane>& planes,
                              const std::vector<Sphere>& spheres) {
  if (planes.empty() && spheres.empty()) return;
  const V3<Real> accel = (mo.v1 - mo.v0) / dt;  // the step's mean acceleration
  V3<Real> x0 = mo.x0, v0 = mo.v0, x1 = mo.x1, v1 = mo.v1;
  Real remaining = dt;
  constexpr int kMaxImpactsPerStep = 4;
  for (int k = 0; k < kMaxImpactsPerStep; ++k) {
    Impact<Real> hit;
    for (const auto& pl : planes) plane_impact(pl, x0, x1, r, hit);
    for (const auto& sp : spheres) sphere_impact(sp, x0, x1, r, hit);
    if (hit.s > 1) break;
    const V3<Real> v_hit = reflect<Real>(v0 + hit.s * (v1 - v0), hit);
    remaining *= (Real(1) - hit.s);
    x0 = hit.point;
    v0 = v_hit;
    x1 = x0 + remaining * v_hit + Real(0.5) * remaining * remaining * accel;
    v1 = v_hit + remaining * accel;
  }
  // Still inside after the impacts allowed in one step (resting contact, corners):
  // project onto the surface and drop the inward normal velocity.
  for (const auto& pl : planes) {
    const V3<Real> n = to_v3<Real>(pl.normal);
    const Real d = (x1 - to_v3<Real>(pl.point)).dot(n) - r;
    if (d < 0) {
      x1 -= d * n;
      const Real vn = v1.dot(n);
      if (vn < 0) v1 -= vn * n;
    }
  }
  for (const auto& sp : spheres) {
    const V3<Real> c = to_v3<Real>(sp.center);
    const Real big_r = Real(sp.radius) + r;
    V3<Real> n = x1 - c;
    const Real len = n.norm();
    if (len < big_r) {
      n = len > 0 ? V3<Real>(n / len) : V3<Real>(0, 1, 0);
      x1 = c + big_r * n;
      const Real vn = v1.dot(n);
      if (vn < 0) v1 -= vn * n;
    }
  }
  mo.x1 = x1;
  mo.v1 = v1;
}

template void resolve_collider_impacts<float>(ParticleMotion<float>&, float, float, const std::vector<Plane>&,
                                              const std::vector<Sphere>&);
template void resolve_collider_impacts<double>(ParticleMotion<double>&, double, double, const std::vector<Plane>&,
                                               const std::vector<Sphere>&);

}  // namespace drape::reference
