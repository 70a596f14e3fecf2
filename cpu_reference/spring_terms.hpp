// One spring seen from its end i: force, and the blocks of its Jacobians that implicit
// Euler (Baraff–Witkin) needs. With d = xi − xj, l = |d|, n = d / l:
//   f_i     = k (L0 − l) n − c ((vi − vj)·n) n          (the usual 3D spring + damping)
//   ∂f_i/∂xi = −k [ n nᵀ + (1 − L0/l)(I − n nᵀ) ]  (exact, the damping term's x-derivative dropped)
//   ∂f_i/∂vi = −c n nᵀ
// For a compressed spring (l < L0) the second term is indefinite; dropping it (Choi & Ko
// 2002; docs/numerics.md, correction 7) keeps the system matrix symmetric positive definite.
#pragma once

#include <Eigen/Core>

#include "backends/backend.hpp"

namespace drape::reference {

template <typename Real>
using Vec3R = Eigen::Matrix<Real, 3, 1>;
template <typename Real>
using Mat3R = Eigen::Matrix<Real, 3, 3>;

// Where the two ends coincide the direction is undefined: the spring exerts no force.
template <typename Real>
inline bool spring_direction(const Vec3R<Real>& xi, const Vec3R<Real>& xj, Vec3R<Real>& n, Real& l) {
  const Vec3R<Real> d = xi - xj;
  l = d.norm();
  if (!(l > Real(0))) return false;
  n = d / l;
  return true;
}

template <typename Real>
inline Vec3R<Real> spring_force(const Vec3R<Real>& xi, const Vec3R<Real>& vi, const Vec3R<Real>& xj,
                                const Vec3R<Real>& vj, const SpringLink& link) {
  Vec3R<Real> n;
  Real l;
  if (!spring_direction(xi, xj, n, l)) return Vec3R<Real>::Zero();
  const Real elastic = Real(link.stiffness) * (Real(link.rest_length) - l);
  const Real damping = Real(link.damping) * (vi - vj).dot(n);
  return (elastic - damping) * n;
}

// −∂f_i/∂xi, with the indefinite part dropped for compressed springs when `filtered`.
template <typename Real>
inline Mat3R<Real> spring_stiffness_block(const Vec3R<Real>& xi, const Vec3R<Real>& xj, const SpringLink& link,
                                          bool filtered = true) {
  Vec3R<Real> n;
  Real l;
  if (!spring_direction(xi, xj, n, l)) return Mat3R<Real>::Zero();
  const Mat3R<Real> nn = n * n.transpose();
  Real lateral = Real(1) - Real(link.rest_length) / l;
  if (filtered && lateral < Real(0)) lateral = Real(0);
  return Real(link.stiffness) * (nn + lateral * (Mat3R<Real>::Identity() - nn));
}

// The spring's contribution to the diagonal block of A = M − h ∂f/∂v − h² ∂f/∂x
// (also minus its off-diagonal block i, j).
template <typename Real>
inline Mat3R<Real> spring_system_block(const Vec3R<Real>& xi, const Vec3R<Real>& xj, const SpringLink& link, Real h) {
  Vec3R<Real> n;
  Real l;
  if (!spring_direction(xi, xj, n, l)) return Mat3R<Real>::Zero();
  return h * Real(link.damping) * (n * n.transpose()) + h * h * spring_stiffness_block<Real>(xi, xj, link);
}

}  // namespace drape::reference
