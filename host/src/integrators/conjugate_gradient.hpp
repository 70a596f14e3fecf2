// Preconditioned conjugate gradients for implicit Euler's linear system
// A Δv = b (Baraff–Witkin), matrix-free: A·p and the block-Jacobi preconditioner are
// per-vertex gathers on the backend, so the solve runs where the state lives.
#pragma once

#include "backends/backend.hpp"

namespace drape {

inline constexpr int kConjugateGradientVectors = 6;
// The solve looks at Backend's CG loop every this many iterations: a backend that keeps the
// scalars on the device waits once per batch, not twice per iteration, at the price of at
// most this − 1 queued iterations that find the loop stopped and do nothing.
inline constexpr std::int64_t kConjugateGradientIterationsPerWait = 8;

struct ConjugateGradientWorkspace {  // velocity-sized (N) vectors
  DeviceVector* solution;
  DeviceVector* rhs;
  DeviceVector* residual;
  DeviceVector* preconditioned;
  DeviceVector* direction;
  DeviceVector* product;
};

struct ConjugateGradientResult {
  std::int64_t iterations = 0;
  double relative_residual = 0.0;  // |b − A x| / |b| of the final x, computed after the loop
  // CG's test on its recurrence residual (≤ tolerance), or false at max_iterations above
  // it or a breakdown. In float32 relative_residual can stay above a tolerance that the
  // recurrence reaches: the tolerance is then below what float32 resolves.
  bool converged = false;
};

// The solve's start: b = implicit_rhs, x = 0, r = b, z = P⁻¹ r, p = z, and the loop's
// scalars (rz = r·z, |b|) for Backend::cg_start. Throws UnstableError if |b| is not finite;
// |b| = 0 (the loop's b_norm) means x = 0 is the answer and the loop must not run.
CgLoop start_conjugate_gradient(Backend& backend, const DeviceVector& state, double h, double tolerance,
                                std::int64_t max_iterations, const ConjugateGradientWorkspace& ws);

// Solves for Δv of one implicit Euler step from `state` over h; the result is left in
// ws.solution. Throws UnstableError if the iteration produces non-finite values.
ConjugateGradientResult solve_implicit_euler_system(Backend& backend, const DeviceVector& state, double h,
                                                    double tolerance, std::int64_t max_iterations,
                                                    const ConjugateGradientWorkspace& ws);

}  // namespace drape
