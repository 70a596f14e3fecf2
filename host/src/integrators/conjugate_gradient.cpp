#include "integrators/conjugate_gradient.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "drape/error.hpp"

namespace drape {

CgLoop start_conjugate_gradient(Backend& backend, const DeviceVector& state, double h, double tolerance,
                                std::int64_t max_iterations, const ConjugateGradientWorkspace& ws) {
  DeviceVector& x = *ws.solution;
  DeviceVector& b = *ws.rhs;
  DeviceVector& r = *ws.residual;
  DeviceVector& z = *ws.preconditioned;
  DeviceVector& p = *ws.direction;
  backend.implicit_rhs(state, h, b);
  backend.combine(x, b, {-1.0}, {&b});  // x = 0
  const double b_norm = std::sqrt(backend.dot(b, b));
  if (!std::isfinite(b_norm))
    throw UnstableError("implicit Euler: the force is not finite; the state diverged before the solve");
  if (b_norm == 0.0) return CgLoop{0.0, 0.0, tolerance, max_iterations};
  backend.copy(r, b);
  backend.implicit_precondition(state, h, r, z);
  backend.copy(p, z);
  return CgLoop{backend.dot(r, z), b_norm, tolerance, max_iterations};
}

namespace {

// |b − A x| / |b| of the final iterate, in ws.product: what the solve reports. CG's
// recurrence residual drifts from it once rounding dominates (float32), and one more
// product a solve costs under 1% of its iterations.
double true_relative_residual(Backend& backend, const DeviceVector& state, double h, double b_norm,
                              const ConjugateGradientWorkspace& ws) {
  backend.implicit_matvec(state, h, *ws.solution, *ws.product);
  backend.combine(*ws.product, *ws.rhs, {-1.0}, {ws.product});
  return std::sqrt(backend.dot(*ws.product, *ws.product)) / b_norm;
}

}  // namespace

ConjugateGradientResult solve_implicit_euler_system(Backend& backend, const DeviceVector& state, double h,
                                                    double tolerance, std::int64_t max_iterations,
                                                    const ConjugateGradientWorkspace& ws) {
  ConjugateGradientResult result;
  const CgLoop loop = start_conjugate_gradient(backend, state, h, tolerance, max_iterations, ws);
  if (loop.b_norm == 0.0) {
    result.converged = true;
    return result;
  }
  // The iterations run in Backend's CG loop: two fused passes (the product with its
  // curvature, then the update with the preconditioner and both norms) and the direction
  // update each, with the scalars on the device where the backend keeps them there,
  // looked at every kConjugateGradientIterationsPerWait iterations.
  backend.cg_start(loop);
  CgOutcome out = backend.cg_outcome();
  for (std::int64_t queued = 0; out.stop == CgStop::Running && queued < max_iterations;) {
    const std::int64_t batch = std::min(kConjugateGradientIterationsPerWait, max_iterations - queued);
    backend.cg_iterate(state, h, *ws.solution, *ws.residual, *ws.preconditioned, *ws.direction, *ws.product, batch);
    queued += batch;
    out = backend.cg_outcome();
  }
  result.iterations = out.iterations;
  const double recurrence_residual = out.r_norm / loop.b_norm;
  switch (out.stop) {
    case CgStop::NonFiniteCurvature:
      throw UnstableError("implicit Euler: conjugate gradients met a non-finite value");
    case CgStop::NonFiniteResidual:
      throw UnstableError("implicit Euler: conjugate gradients diverged (non-finite residual)");
    case CgStop::NonPositiveCurvature:  // A is SPD by construction: a breakdown, not convergence
      result.converged = false;
      break;
    default:
      // CG's own test, on the recurrence: in float32 the true residual levels off (near
      // 3e-7 on a 391-vertex cloth) where the recurrence keeps falling, and a tolerance
      // below that floor must not turn every solve into a failure.
      result.converged = recurrence_residual <= tolerance;
  }
  result.relative_residual = true_relative_residual(backend, state, h, loop.b_norm, ws);
  return result;
}

}  // namespace drape
