// The SPH kernels in 3-D with compact support h (W = 0 for r >= h), both normalised so
// that ∫ W dV = 1, q = r/h:
//   cubic spline: W = 8/(π h³) · {6q³ − 6q² + 1 for q <= 1/2, 2(1 − q)³ for q <= 1};
//   Wendland C2:  W = 21/(2π h³) · (1 − q)⁴ (1 + 4q).
// On a cubic lattice of spacing s the sum Σ W s³ is 0.99997 for the cubic at h = 2s and
// 1.0031 for Wendland at h = 3s (1.034 at h = 2s: its flatter peak needs the wider
// support), so a block laid out at s starts at its rest density (the host picks h so:
// pipeline/fluid_builder.cpp).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "drape/scene.hpp"

namespace drape::reference {

template <typename Real>
struct SmoothingKernel {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  SphKernel kind;
  Real h;
  Real w_scale, grad_scale;  // the value's prefactor, and the gradient's with dq/dr = 1/h folded in

  SmoothingKernel(SphKernel k, Real support) : kind(k), h(support) {
    const Real h3 = support * support * support;
    if (kind == SphKernel::Wendland) {
      w_scale = Real(21) / (Real(2 * M_PI) * h3);
      grad_scale = Real(210) / (Real(M_PI) * h3 * support * support);  // dW/dq = −20q(1−q)³ · 21/(2πh³)
    } else {
      w_scale = Real(8) / (Real(M_PI) * h3);
      grad_scale = Real(48) / (Real(M_PI) * h3 * support);
    }
  }

  Real value(Real r) const {
    const Real q = r / h;
    if (!(q < Real(1))) return Real(0);
    const Real u = Real(1) - q;
    if (kind == SphKernel::Wendland) return w_scale * u * u * u * u * (Real(1) + Real(4) * q);
    if (q <= Real(0.5)) return w_scale * (Real(6) * q * q * q - Real(6) * q * q + Real(1));
    return w_scale * Real(2) * u * u * u;
  }

  // ∇_x W(|x|): along x, zero at the origin (where both kernels are flat) and beyond h.
  V3 gradient(const V3& x) const {
    const Real r = x.norm();
    const Real q = r / h;
    if (!(r > Real(0)) || q >= Real(1)) return V3::Zero();
    const Real u = Real(1) - q;
    if (kind == SphKernel::Wendland) return (-grad_scale * u * u * u) * x;  // −210/(π h⁵) (1−q)³ x
    const Real dwdq = q <= Real(0.5) ? q * (Real(3) * q - Real(2)) : -u * u;
    return (grad_scale * dwdq / r) * x;
  }
};

}  // namespace drape::reference
