#include "integrators/conjugate_gradient.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "drape/error.hpp"

namespace drape {

CgLoop start_conjugate_gradient(Backend& backend, const DeviceVector& state, double h, double tolerance,
                                std::int64_t max_iterations, const ConjugateGradientWorkspace& ws, CgStart start,
                                bool* warm) {
  DeviceVector& x = *ws.solution;
  DeviceVector& b = *ws.rhs;
  DeviceVector& r = *ws.residual;
  DeviceVector& z = *ws.preconditioned;
  DeviceVector& p = *ws.direction;
  if (warm) *warm = false;
  backend.implicit_rhs(state, h, b);
  const double b_norm = std::sqrt(backend.dot(b, b));
  if (!std::isfinite(b_norm))
    throw UnstableError("implicit Euler: the force is not finite; the state diverged before the solve");
  bool from_guess = start == CgStart::Guess && b_norm > 0.0;
  if (from_guess) {  // r = b − A x0: one product more than a cold start
    backend.implicit_matvec(state, h, x, r);
    backend.combine(r, b, {-1.0}, {&r});
    const double r_norm = std::sqrt(backend.dot(r, r));
    from_guess = std::isfinite(r_norm) && r_norm < b_norm;
  }
  if (!from_guess) {
    backend.combine(x, b, {-1.0}, {&b});  // x = 0
    backend.copy(r, b);
  }
  if (warm) *warm = from_guess;
  if (b_norm == 0.0) return CgLoop{0.0, 0.0, tolerance, max_iterations};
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

double unit_roundoff(Precision p) {
  return p == Precision::Float32 ? double(std::numeric_limits<float>::epsilon())
                                 : std::numeric_limits<double>::epsilon();
}

// Watches for the precision floor between batches of the loop: once the recurrence
// residual is inside the window, the true residual is computed (one product) each time
// the recurrence has halved since the last look.
struct FloorWatch {
  double window;
  double next_look;
  bool due(double recurrence) const { return recurrence <= window && recurrence <= next_look; }
};

}  // namespace

ConjugateGradientResult solve_implicit_euler_system(Backend& backend, const DeviceVector& state, double h,
                                                    double tolerance, std::int64_t max_iterations,
                                                    const ConjugateGradientWorkspace& ws, CgStart start, bool restart) {
  ConjugateGradientResult result;
  const CgLoop loop = start_conjugate_gradient(backend, state, h, tolerance, max_iterations, ws, start, &result.warm);
  if (loop.b_norm == 0.0) {
    result.converged = true;
    return result;
  }
  // The iterations run in Backend's CG loop: two fused passes (the product with its
  // curvature, then the update with the preconditioner and both norms) and the direction
  // update each, with the scalars on the device where the backend keeps them there,
  // looked at every kConjugateGradientIterationsPerWait iterations.
  const double window = kConjugateGradientFloorWindow * unit_roundoff(backend.precision());
  FloorWatch watch{window, window};
  double truth_at_floor = 0.0;
  backend.cg_start(loop);
  CgOutcome out = backend.cg_outcome();
  for (std::int64_t queued = 0; out.stop == CgStop::Running && queued < max_iterations;) {
    const std::int64_t batch = std::min(kConjugateGradientIterationsPerWait, max_iterations - queued);
    backend.cg_iterate(state, h, *ws.solution, *ws.residual, *ws.preconditioned, *ws.direction, *ws.product, batch);
    queued += batch;
    out = backend.cg_outcome();
    const double recurrence = out.r_norm / loop.b_norm;
    if (out.stop != CgStop::Running || !watch.due(recurrence)) continue;
    // The true residual is the recurrence's plus the rounding gap b − A x − r, which
    // further iterations do not shrink: once the recurrence is below half the true
    // residual the gap dominates it, and the true residual can no longer fall by more
    // than a factor of about 3, so iterating on buys nothing.
    const double truth = true_relative_residual(backend, state, h, loop.b_norm, ws);
    if (recurrence <= 0.5 * truth) {
      result.at_floor = true;
      truth_at_floor = truth;
      break;
    }
    watch.next_look = 0.5 * recurrence;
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
      result.at_floor = false;
      break;
    default:
      result.converged = recurrence_residual <= tolerance || result.at_floor;
  }
  result.relative_residual =
      result.at_floor ? truth_at_floor : true_relative_residual(backend, state, h, loop.b_norm, ws);
  // The recurrence residual met the tolerance but the true one did not: in float32 near
  // its floor the two drift apart (issue 16's cloth solver: 1.8% over at 1e-4 on a stiff
  // 8 × 8 cloth). Restart once from x (r = b − A x), with the iterations left: the solve
  // then reaches the tolerance, or the floor rule stops it there, or it says it failed.
  if (restart && result.converged && !result.at_floor && result.relative_residual > tolerance &&
      result.iterations < max_iterations) {
    const ConjugateGradientResult again = solve_implicit_euler_system(
        backend, state, h, tolerance, max_iterations - result.iterations, ws, CgStart::Guess, false);
    const bool warm = result.warm;
    const std::int64_t iterations = result.iterations + again.iterations;
    result = again;
    result.iterations = iterations;
    result.warm = warm;
  }
  return result;
}

}  // namespace drape
