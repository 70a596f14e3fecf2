// The cubic spline SPH kernel in 3-D with compact support h (W = 0 for r >= h), in the
// normalisation where ∫ W dV = 1: W(q) = 8/(π h³) · {6q³ − 6q² + 1 for q <= 1/2,
// 2(1 − q)³ for q <= 1}, q = r/h. On a cubic lattice of spacing h/2 the sum Σ W · spacing³
// is 0.99997, so a block laid out at that spacing starts at its rest density.
#pragma once

#include <cmath>

#include <Eigen/Core>

namespace drape::reference {

template <typename Real>
struct CubicKernel {
  using V3 = Eigen::Matrix<Real, 3, 1>;
  Real h;
  Real w_scale, grad_scale;  // 8/(π h³) and 48/(π h⁴): dW/dq · (1/h) folds into the latter

  explicit CubicKernel(Real support)
      : h(support),
        w_scale(Real(8) / (Real(M_PI) * support * support * support)),
        grad_scale(Real(48) / (Real(M_PI) * support * support * support * support)) {}

  Real value(Real r) const {
    const Real q = r / h;
    if (q <= Real(0.5)) return w_scale * (Real(6) * q * q * q - Real(6) * q * q + Real(1));
    if (q < Real(1)) {
      const Real u = Real(1) - q;
      return w_scale * Real(2) * u * u * u;
    }
    return Real(0);
  }

  // ∇_x W(|x|): along x, zero at the origin (where the kernel is flat) and beyond h.
  V3 gradient(const V3& x) const {
    const Real r = x.norm();
    const Real q = r / h;
    if (!(r > Real(0)) || q >= Real(1)) return V3::Zero();
    const Real dwdq = q <= Real(0.5) ? q * (Real(3) * q - Real(2)) : -(Real(1) - q) * (Real(1) - q);
    return (grad_scale * dwdq / r) * x;
  }
};

}  // namespace drape::reference
