#include "integrators/conjugate_gradient.hpp"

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
  for (std::int64_t it = 0; it < max_iterations; ++it) {
    backend.implicit_matvec(state, h, p, ap);
    const double pap = backend.dot(p, ap);
    if (!(pap > 0.0) || !std::isfinite(pap)) {
      // A is SPD by construction; a non-positive curvature means non-finite input.
      result.iterations = it;
      result.relative_residual = r_norm / b_norm;
      if (!std::isfinite(pap)) throw UnstableError("implicit Euler: conjugate gradients met a non-finite value");
      return result;
    }
    const double alpha = rz / pap;
    backend.combine(x, x, {alpha}, {&p});
    backend.combine(r, r, {-alpha}, {&ap});
    r_norm = std::sqrt(backend.dot(r, r));
    result.iterations = it + 1;
    if (!std::isfinite(r_norm)) throw UnstableError("implicit Euler: conjugate gradients diverged (non-finite residual)");
    if (r_norm <= tolerance * b_norm) break;
    backend.implicit_precondition(state, h, r, z);
    const double rz_next = backend.dot(r, z);
    const double beta = rz_next / rz;
    rz = rz_next;
    backend.combine(p, z, {beta}, {&p});
  }
  result.relative_residual = r_norm / b_norm;
  result.converged = result.relative_residual <= tolerance;
  return result;
}

}  // namespace drape
