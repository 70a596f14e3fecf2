// Vertex block descent on the spring links (Chen, Liu, Yang & Yuksel 2024), the
// oracle's version, written independently of kernels/. A step minimises implicit Euler's
// incremental potential
//   E(x) = Σ m/(2h²)|xi − yi|² + Σ_springs k/2 (|xi − xj| − L0)² + damping,
// y the inertial prediction, by Gauss–Seidel over vertex colours: each vertex of a colour
// takes one Newton step of its own 3×3 block, its neighbours held. The Hessian drops a
// compressed spring's lateral term (kept positive definite); the spring damping c enters
// as the quadratic c/(2h) (n0·Δu)², n0 the direction when the vertex's update began, Δu
// the two ends' motion over the step, so gradient and Hessian are exact for the function
// the backtracking line search (1, ½, … eight tries, else stay) checks: no update raises E.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/packed_links.hpp"

namespace drape::reference {

// Greedy colouring in slot order: a slot takes the smallest colour that none of its
// lower-numbered spring neighbours took. Returns the slots of each colour, ascending.
inline std::vector<std::vector<std::int64_t>> vbd_colour_slots(std::int64_t n,
                                                               const std::vector<std::int64_t>& offsets,
                                                               const std::vector<PackedLink>& links) {
  std::vector<int> colour_of(static_cast<std::size_t>(n), 0);
  std::vector<std::vector<std::int64_t>> groups;
  for (std::int64_t i = 0; i < n; ++i) {
    std::vector<bool> used;
    for (std::int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
      const std::int64_t j = links[static_cast<std::size_t>(k)].other;
      if (j >= i) continue;
      const int c = colour_of[static_cast<std::size_t>(j)];
      if (static_cast<int>(used.size()) <= c) used.resize(static_cast<std::size_t>(c) + 1, false);
      used[static_cast<std::size_t>(c)] = true;
    }
    const int c = static_cast<int>(std::find(used.begin(), used.end(), false) - used.begin());
    colour_of[static_cast<std::size_t>(i)] = c;
    if (static_cast<int>(groups.size()) <= c) groups.resize(static_cast<std::size_t>(c) + 1);
    groups[static_cast<std::size_t>(c)].push_back(i);
  }
  return groups;
}

template <typename Real>
class VbdVertex {
 public:
  using V3 = Eigen::Matrix<Real, 3, 1>;
  using M3 = Eigen::Matrix<Real, 3, 3>;

  VbdVertex(const std::vector<Vec4Of<Real>>& start, const std::vector<Vec4Of<Real>>& target,
            const std::vector<Vec4Of<Real>>& state, std::int64_t i, Real h, const std::vector<std::int64_t>& offsets,
            const std::vector<PackedLink>& links, const std::vector<LinkParams<Real>>& params)
      : start_(start), state_(state), h_(h), lo_(offsets[i]), hi_(offsets[i + 1]), links_(links), params_(params) {
    at_ = xyz(state[i]);
    y_ = xyz(target[i]);
    x0_ = xyz(start[i]);
    inertia_ = Real(1) / (state[i][3] * (h * h));
  }

  // The new position: a Newton step scaled back until E_i does not rise.
  V3 solve() const {
    V3 grad = inertia_ * (at_ - y_);
    M3 hess = inertia_ * M3::Identity();
    for (std::int64_t k = lo_; k < hi_; ++k) {
      const LinkParams<Real>& q = params_[links_[k].param];
      const V3 xj = xyz(state_[links_[k].other]);
      const V3 d = at_ - xj;
      const Real l = d.norm();
      if (!(l > Real(0))) continue;
      const V3 u = d / l;
      const Real rate = q.damping / h_;
      const V3 moved = (at_ - x0_) - (xj - xyz(start_[links_[k].other]));
      grad += (q.stiffness * (l - q.rest_length) + rate * u.dot(moved)) * u;
      const M3 uu = u * u.transpose();
      const Real lateral = std::max(Real(0), Real(1) - q.rest_length / l);
      hess += q.stiffness * (uu + lateral * (M3::Identity() - uu)) + rate * uu;
    }
    const V3 step = -(hess.inverse() * grad);
    const Real e0 = energy(at_);
    Real scale = 1;
    for (int t = 0; t < 8; ++t, scale *= Real(0.5)) {
      const V3 x = at_ + scale * step;
      if (energy(x) <= e0) return x;
    }
    return at_;
  }

  // E restricted to this vertex at x, the damping's directions taken at the update's start.
  Real energy(const V3& x) const {
    Real e = Real(0.5) * inertia_ * (x - y_).squaredNorm();
    for (std::int64_t k = lo_; k < hi_; ++k) {
      const LinkParams<Real>& q = params_[links_[k].param];
      const V3 xj = xyz(state_[links_[k].other]);
      const Real stretch = (x - xj).norm() - q.rest_length;
      e += Real(0.5) * q.stiffness * stretch * stretch;
      const Real l0 = (at_ - xj).norm();
      if (!(q.damping > Real(0)) || !(l0 > Real(0))) continue;
      const Real r = ((at_ - xj) / l0).dot((x - x0_) - (xj - xyz(start_[links_[k].other])));
      e += Real(0.5) * (q.damping / h_) * r * r;
    }
    return e;
  }

 private:
  static V3 xyz(const Vec4Of<Real>& a) { return V3(a[0], a[1], a[2]); }
  const std::vector<Vec4Of<Real>>& start_;
  const std::vector<Vec4Of<Real>>& state_;
  Real h_;
  std::int64_t lo_, hi_;
  const std::vector<PackedLink>& links_;
  const std::vector<LinkParams<Real>>& params_;
  V3 at_, y_, x0_;
  Real inertia_;
};

// One Gauss–Seidel iteration: the colours in order, the slots of a colour in parallel
// (they share no spring). Pinned (x.w = 0) and dead (v.w = 0) slots stay.
template <typename Real>
void vbd_sweep_slots(const std::vector<Vec4Of<Real>>& start, const std::vector<Vec4Of<Real>>& target,
                     std::vector<Vec4Of<Real>>& state, std::int64_t n, Real h,
                     const std::vector<std::vector<std::int64_t>>& colours, const std::vector<std::int64_t>& offsets,
                     const std::vector<PackedLink>& links, const std::vector<LinkParams<Real>>& params) {
  for (const auto& slots : colours) {
    const std::int64_t count = static_cast<std::int64_t>(slots.size());
#pragma omp parallel for schedule(static) if (count >= 4096)
    for (std::int64_t s = 0; s < count; ++s) {
      const std::int64_t i = slots[static_cast<std::size_t>(s)];
      if (state[i][3] == Real(0) || state[n + i][3] == Real(0)) continue;
      const auto x = VbdVertex<Real>(start, target, state, i, h, offsets, links, params).solve();
      for (int d = 0; d < 3; ++d) state[i][d] = x[d];
    }
  }
}

}  // namespace drape::reference
