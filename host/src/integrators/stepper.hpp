// One step of every time integrator, written once over the Backend's vector operations.
//
// A step maps a state vector u0 (positions then velocities, see backends/backend.hpp) to
// u1 over a step h; the embedded pairs also return their error estimate. Collisions,
// emission and step-size control are the pipeline's business, not the stepper's.
#pragma once

#include <memory>
#include <vector>

#include "backends/backend.hpp"
#include "drape/scene.hpp"
#include "integrators/tableau.hpp"

namespace drape {

struct StepCounters {
  std::int64_t force_evaluations = 0;  // right-hand-side evaluations (a reused FSAL stage is not counted);
                                       // XPBD: its sweeps (each gathers every spring once, as an evaluation)
  std::int64_t cg_iterations = 0;
  double cg_residual = 0.0;            // largest final relative residual
  std::int64_t cg_failures = 0;        // solves that stopped at the iteration limit (above the floor)
};

struct StepperOptions {
  Integrator integrator = Integrator::SymplecticEuler;
  std::int64_t size = 0;                  // entries of a state vector (2N)
  bool velocity_dependent_forces = false;  // drag or spring damping present
  double cg_tolerance = 1e-8;
  std::int64_t cg_max_iterations = 500;
  bool cg_warm_start = true;  // CG starts from the last solve's Δv (scaled to h)
  std::int64_t xpbd_iterations = 10;
  std::int64_t xpbd_substeps = 1;
  std::int64_t vbd_iterations = 10;
  std::int64_t spring_links = 0;  // SystemDesc::links.size(): XPBD keeps a λ per link end
  // step() ends with the colliders over the step (Backend::collide(u0, u1, h)), inside
  // symplectic Euler's fused pass where the backend has one. Off with adaptive steps
  // (the error estimate and the step-doubling sub-steps come before any collision).
  bool colliders_in_step = false;
};

class Stepper {
 public:
  Stepper(Backend& backend, const StepperOptions& options);

  // Order of the propagated solution (1 for the Euler schemes, 2 verlet, 4 rk4, 5 pairs).
  int order() const;
  bool has_embedded_error() const;
  // Order of the lower member of an embedded pair (the controller's exponent).
  int error_order() const;

  // u1 = step of u0 over h (then resolved against the colliders: colliders_in_step). u1
  // must not alias u0. When `error` is given (embedded pairs only) it receives the
  // difference between the pair's two solutions.
  void step(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& counters,
            DeviceVector* error = nullptr);

  // The cached derivative at u0 (FSAL stage, verlet's acceleration) is valid only while
  // u0 is exactly the last accepted result; the pipeline calls this after it changes the
  // state (collisions, emission; a rejected step's retry keeps it valid). Also drops
  // the last step's F(u1), for a u1 that was changed before it is accepted.
  void invalidate_cache() {
    cache_valid_ = false;
    pending_cache_ = false;
    start_stage_of_ = nullptr;
  }
  // Marks `u1` of the last step() as the new u0 (accepting it); its F(u1), where the
  // step computed one, becomes the cache.
  void accept();

  // Checkpoints: the cached derivative (valid or not) and its restoration.
  bool cache_valid() const { return cache_valid_; }
  const DeviceVector& cached_derivative() const { return *cached_derivative_; }
  void restore_cache(const std::vector<Real4>& derivative) {
    backend_.upload(*cached_derivative_, derivative);
    cache_valid_ = true;
    pending_cache_ = false;
    start_stage_of_ = nullptr;
  }

  // Implicit Euler's warm start: the last solve's Δv and its step, kept for the next
  // solve. forget_guess() after the slots move, die or are born: a guess must hold zeros
  // on pinned and dead slots (CG's filter never corrects those rows), and a permuted one
  // would be a poor start. Checkpoints save and restore it so that a resumed run repeats
  // the same solves bit for bit.
  bool has_guess() const { return guess_valid_; }
  double guess_step() const { return guess_h_; }
  const DeviceVector& guess() const { return *cg_[0]; }
  void forget_guess() { guess_valid_ = false; }
  void restore_guess(const std::vector<Real4>& dv, double h) {
    backend_.upload(*cg_[0], dv);
    guess_valid_ = true;
    guess_h_ = h;
  }

 private:
  void explicit_euler(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c);
  void symplectic_euler(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c);
  void verlet(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c);
  void runge_kutta(const ButcherTableau& t, const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c,
                   DeviceVector* error);
  void implicit_euler(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c);
  void xpbd(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c);  // integrators/xpbd_step.cpp
  void vbd(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c);   // integrators/vbd_step.cpp
  void derivative_at_start(const DeviceVector& u0, DeviceVector& k, StepCounters& c);

  Backend& backend_;
  StepperOptions options_;
  std::vector<std::unique_ptr<DeviceVector>> stages_;  // k_1 .. k_s (state-sized)
  std::unique_ptr<DeviceVector> scratch_;              // stage argument (state-sized)
  std::unique_ptr<DeviceVector> cached_derivative_;    // F(u0) when cache_valid_
  bool cache_valid_ = false;
  bool pending_cache_ = false;  // the last step computed F(u1) (FSAL / verlet) ...
  int pending_stage_ = 0;       // ... into this stage vector
  // The state whose F stages_[0] holds since the last accept() or invalidate_cache():
  // a rejected step's retry, and step doubling's h/2 step, start from it again.
  const DeviceVector* start_stage_of_ = nullptr;
  bool collided_in_pass_ = false;  // this step's fused pass resolved the colliders
  // Velocity-sized vectors of the conjugate-gradient solve.
  std::vector<std::unique_ptr<DeviceVector>> cg_;
  bool guess_valid_ = false;  // cg_[0] holds the Δv of the last solve, over guess_h_
  double guess_h_ = 0.0;
  // XPBD: the substep's start state (substeps > 1) and the λ per link end.
  std::unique_ptr<DeviceVector> xpbd_start_, xpbd_lambda_;
  std::unique_ptr<DeviceVector> vbd_target_;  // VBD: the inertial prediction y
};

}  // namespace drape
