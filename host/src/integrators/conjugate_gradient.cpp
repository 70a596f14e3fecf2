#include "integrators/conjugate_gradient.hpp"

#include <algorithm>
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
  // The iterations run in Backend's CG loop: two fused passes (the product with its
  // curvature, then the update with the preconditioner and both norms) and the direction
  // update each, with the scalars on the device where the backend keeps them there. The
  // host looks at the loop every kIterationsPerWait iterations: a backend that queues them
  // waits once per batch, not twice per iteration, at the price of at most
  // kIterationsPerWait − 1 queued iterations that find the loop stopped and do nothing.
  constexpr std::int64_t kIterationsPerWait = 8;
  backend.cg_start(CgLoop{rz, b_norm, tolerance, max_iterations});
  CgOutcome out = backend.cg_outcome();
  for (std::int64_t queued = 0; out.stop == CgStop::Running && queued < max_iterations;) {
    const std::int64_t batch = std::min(kIterationsPerWait, max_iterations - queued);
    backend.cg_iterate(state, h, x, r, z, p, ap, batch);
    queued += batch;
    out = backend.cg_outcome();
  }
  result.iterations = out.iterations;
  result.relative_residual = out.r_norm / b_norm;
  switch (out.stop) {
    case CgStop::NonFiniteCurvature:
      throw UnstableError("implicit Euler: conjugate gradients met a non-finite value");
    case CgStop::NonFiniteResidual:
      throw UnstableError("implicit Euler: conjugate gradients diverged (non-finite residual)");
    case CgStop::NonPositiveCurvature:  // A is SPD by construction: a breakdown, not convergence
      result.converged = false;
      break;
    default:
      result.converged = result.relative_residual <= tolerance;
  }
  return result;
}

}  // namespace drape
