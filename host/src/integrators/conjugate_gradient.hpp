// Preconditioned conjugate gradients for implicit Euler's linear system
// A Δv = b (Baraff–Witkin), matrix-free: A·p and the block-Jacobi preconditioner are
// per-vertex gathers on the backend, so the solve runs where the state lives.
#pragma once

#include "backends/backend.hpp"

namespace drape {

inline constexpr int kConjugateGradientVectors = 6;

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
  double relative_residual = 0.0;  // |b − A x| / |b| at the end
  bool converged = false;
};

// Solves for Δv of one implicit Euler step from `state` over h; the result is left in
// ws.solution. Throws UnstableError if the iteration produces non-finite values.
ConjugateGradientResult solve_implicit_euler_system(Backend& backend, const DeviceVector& state, double h,
                                                    double tolerance, std::int64_t max_iterations,
                                                    const ConjugateGradientWorkspace& ws);

}  // namespace drape
