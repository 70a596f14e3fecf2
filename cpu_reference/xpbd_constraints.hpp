// XPBD on the spring links (Macklin, Müller & Chentanais 2016), the oracle's version,
// written independently of kernels/: one distance constraint C = |xi − xj| − L0 per
// spring, compliance α = 1/k, the paper's damping with β = the spring's damping c:
//   α̃ = α / h², γ = α̃ β h = c / (k h), u = (xi − xi⁰) − (xj − xj⁰),
//   Δλ = (−C − α̃ λ − γ ∇C·u) / ((1 + γ)(wi + wj) m + α̃),   λ += Δλ,   xi += wi Δλ n.
// The sweep is Jacobi rather than the paper's Gauss–Seidel: every slot reads the
// positions as they were at the sweep's start and gathers over its own links, so slots
// run in parallel and the result does not depend on thread order (the same on every
// backend); it converges more slowly. m = max(links of i, links of j) bounds the row sums
// of the constraints' coupling (Gershgorin), so the iteration cannot overshoot; it scales
// only the mass term, so where compliance dominates (soft springs, small h) a sweep still
// takes the whole correction. Both ends compute the same Δλ, so λ kept per link end is
// the spring's λ.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/packed_links.hpp"
#include "cpu_reference/spring_terms.hpp"

namespace drape::reference {

template <typename Real>
bool xpbd_slot_free(const std::vector<Vec4Of<Real>>& s, std::int64_t n, std::int64_t i) {
  return s[i][3] != Real(0) && s[n + i][3] != Real(0);
}

template <typename Real>
Vec3R<Real> xpbd_xyz(const Vec4Of<Real>& a) {
  return Vec3R<Real>(a[0], a[1], a[2]);
}

// v += h (g − drag v), x += h v (the new v) for live unpinned slots; the rest copied.
template <typename Real>
void xpbd_predict_slots(const std::vector<Vec4Of<Real>>& u0, std::vector<Vec4Of<Real>>& u1, std::int64_t n, Real h,
                        const Vec3R<Real>& g, Real drag) {
  u1.resize(u0.size());
#pragma omp parallel for schedule(static) if (n >= 4096)
  for (std::int64_t i = 0; i < n; ++i) {
    Vec4Of<Real> x = u0[i], v = u0[n + i];
    if (xpbd_slot_free(u0, n, i)) {
      const Vec3R<Real> v0 = xpbd_xyz(v);
      const Vec3R<Real> v1 = v0 + h * (g - drag * v0);
      const Vec3R<Real> x1 = xpbd_xyz(x) + h * v1;
      for (int d = 0; d < 3; ++d) {
        v[d] = v1[d];
        x[d] = x1[d];
      }
    }
    u1[i] = x;
    u1[n + i] = v;
  }
}

template <typename Real>
void xpbd_sweep_slots(const std::vector<Vec4Of<Real>>& prev, const std::vector<Vec4Of<Real>>& from,
                      std::vector<Vec4Of<Real>>& to, std::vector<Vec4Of<Real>>& lambda, std::int64_t n, Real h,
                      bool first, const std::vector<std::int64_t>& offsets, const std::vector<PackedLink>& links,
                      const std::vector<LinkParams<Real>>& params) {
  to.resize(from.size());
  auto inverse_mass = [&](std::int64_t j) { return xpbd_slot_free(from, n, j) ? from[j][3] : Real(0); };
#pragma omp parallel for schedule(static) if (n >= 4096)
  for (std::int64_t i = 0; i < n; ++i) {
    to[n + i] = from[n + i];
    to[i] = from[i];
    const Real wi = inverse_mass(i);
    if (wi == Real(0)) continue;
    const Vec3R<Real> xi = xpbd_xyz(from[i]);
    const Vec3R<Real> moved_i = xi - xpbd_xyz(prev[i]);
    const std::int64_t links_i = offsets[i + 1] - offsets[i];
    Vec3R<Real> correction = Vec3R<Real>::Zero();
    for (std::int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      const PackedLink& link = links[k];
      const LinkParams<Real>& q = params[link.param];
      const Real lam = first ? Real(0) : lambda[k][0];
      lambda[k] = {lam, 0, 0, 0};
      const Vec3R<Real> xj = xpbd_xyz(from[link.other]);
      Vec3R<Real> dir;
      Real length;
      if (!(q.stiffness > Real(0)) || !spring_direction<Real>(xi, xj, dir, length)) continue;
      const Real wj = inverse_mass(link.other);
      const std::int64_t links_j = offsets[link.other + 1] - offsets[link.other];
      const Real most = Real(std::max(links_i, links_j));
      const Real alpha_tilde = Real(1) / (q.stiffness * (h * h));
      const Real gamma = q.damping / (q.stiffness * h);
      const Vec3R<Real> relative = moved_i - (xj - xpbd_xyz(prev[link.other]));
      const Real numerator = -(length - q.rest_length) - alpha_tilde * lam - gamma * dir.dot(relative);
      const Real dlambda = numerator / ((Real(1) + gamma) * (wi + wj) * most + alpha_tilde);
      lambda[k][0] = lam + dlambda;
      correction += (wi * dlambda) * dir;
    }
    const Vec3R<Real> x1 = xi + correction;
    for (int d = 0; d < 3; ++d) to[i][d] = x1[d];
  }
}

// v = (x − x_prev) / h for live unpinned slots.
template <typename Real>
void xpbd_velocity_slots(const std::vector<Vec4Of<Real>>& prev, std::vector<Vec4Of<Real>>& s, std::int64_t n,
                         Real h) {
#pragma omp parallel for schedule(static) if (n >= 4096)
  for (std::int64_t i = 0; i < n; ++i) {
    if (!xpbd_slot_free(s, n, i)) continue;
    const Vec3R<Real> v = (Real(1) / h) * (xpbd_xyz(s[i]) - xpbd_xyz(prev[i]));
    for (int d = 0; d < 3; ++d) s[n + i][d] = v[d];
  }
}

}  // namespace drape::reference
