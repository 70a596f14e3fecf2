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
// The precision floor's watch (solve_implicit_euler_system) starts once the recurrence
// residual is below this many units of the backend's rounding: on the issue-16 cloth
// (100 × 100, float32) the true residual levels off near 250 ε, well inside the window.
inline constexpr double kConjugateGradientFloorWindow = 1e4;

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
  // CG's test on its recurrence residual (≤ tolerance), or the precision floor reached
  // (at_floor); false at max_iterations above both, or at a breakdown.
  bool converged = false;
  // The solve stopped above the tolerance because the true residual had levelled off at
  // what the precision resolves: relative_residual is then within a small factor of it.
  bool at_floor = false;
  bool warm = false;  // it started from the guess in ws.solution (not from x = 0)
};

// Where the solve starts: x = 0, or the guess that ws.solution holds (warm start; any
// finite x with zeros on pinned and dead slots is a valid one).
enum class CgStart { Zero, Guess };

// The solve's start: b = implicit_rhs, x = 0 or the guess, r = b − A x, z = P⁻¹ r,
// p = z, and the loop's scalars (rz = r·z, |b|) for Backend::cg_start. A guess whose
// residual is not finite or not below |b| (worse than x = 0) is replaced by x = 0;
// `warm` (optional) says which start was taken. Throws UnstableError if |b| is not
// finite; |b| = 0 (the loop's b_norm) means x = 0 is the answer and the loop must not run.
CgLoop start_conjugate_gradient(Backend& backend, const DeviceVector& state, double h, double tolerance,
                                std::int64_t max_iterations, const ConjugateGradientWorkspace& ws,
                                CgStart start = CgStart::Zero, bool* warm = nullptr);

// Solves for Δv of one implicit Euler step from `state` over h; the result is left in
// ws.solution. Throws UnstableError if the iteration produces non-finite values. With
// `restart`, a solve whose recurrence residual met the tolerance while the true residual
// did not (and not at the floor) restarts once from its x with the iterations left.
ConjugateGradientResult solve_implicit_euler_system(Backend& backend, const DeviceVector& state, double h,
                                                    double tolerance, std::int64_t max_iterations,
                                                    const ConjugateGradientWorkspace& ws,
                                                    CgStart start = CgStart::Zero, bool restart = true);

}  // namespace drape
