#include "integrators/conjugate_gradient.hpp"

#include <array>
#include <cmath>

#include "drape/error.hpp"

namespace drape {

ConjugateGradientResult solve_implicit_euler_system(Backend& backend, const DeviceVector& state, double h,
                                                    double tolerance, std::int64_t max_iterations,
                                                    const ConjugateGradientWorkspace& ws) {
  DeviceVector& x = *ws.solution;
  DeviceVector& b = *ws.rhs;
  DeviceVector& r = *ws.residual;
  DeviceVector& z = *ws.preconditioned;
  DeviceVector& p = *ws.direction;
  DeviceVector& ap = *ws.product;

  ConjugateGradientResult result;
  backend.implicit_rhs(state, h, b);
  backend.combine(x, b, {-1.0}, {&b});  // x = 0
  const double b_norm = std::sqrt(backend.dot(b, b));
  if (!std::isfinite(b_norm))
    throw UnstableError("implicit Euler: the force is not finite; the state diverged before the solve");
  if (b_norm == 0.0) {
    result.converged = true;
    return result;
  }
  backend.copy(r, b);
  backend.implicit_precondition(state, h, r, z);
  backend.copy(p, z);
  double rz = backend.dot(r, z);
  double r_norm = b_norm;
  // Each iteration is two fused backend passes (the product with its curvature, then the
  // update with the preconditioner and both norms) and a combine: Backend's defaults
  // compose them from the single ops, with the same bits.
  for (std::int64_t it = 0; it < max_iterations; ++it) {
    const double pap = backend.implicit_matvec_dot(state, h, p, ap);
    if (!(pap > 0.0) || !std::isfinite(pap)) {
      // A is SPD by construction; a non-positive curvature means non-finite input.
      result.iterations = it;
      result.relative_residual = r_norm / b_norm;
      if (!std::isfinite(pap)) throw UnstableError("implicit Euler: conjugate gradients met a non-finite value");
      return result;
    }
    const double alpha = rz / pap;
    const std::array<double, 2> sums = backend.implicit_cg_advance(state, h, alpha, x, r, z, p, ap);
    r_norm = std::sqrt(sums[0]);
    result.iterations = it + 1;
    if (!std::isfinite(r_norm)) throw UnstableError("implicit Euler: conjugate gradients diverged (non-finite residual)");
    if (r_norm <= tolerance * b_norm) break;
    const double rz_next = sums[1];
    const double beta = rz_next / rz;
    rz = rz_next;
    backend.combine(p, z, {beta}, {&p});
  }
  result.relative_residual = r_norm / b_norm;
  result.converged = result.relative_residual <= tolerance;
  return result;
}

}  // namespace drape
