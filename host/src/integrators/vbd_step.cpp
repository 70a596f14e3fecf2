// One VBD step (Chen et al. 2024) over the Backend's ops: the inertial prediction y (XPBD's
// predict: gravity and drag, explicit), x = y as the first guess, time.vbd_iterations
// Gauss–Seidel iterations of the per-vertex Newton solves of the incremental potential,
// then v = (x − x0)/h. The colliders come after, in Stepper::step, as for every scheme.
#include "integrators/stepper.hpp"

namespace drape {

void Stepper::vbd(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c) {
  backend_.xpbd_predict(u0, *vbd_target_, h);
  backend_.copy(u1, *vbd_target_);
  for (std::int64_t it = 0; it < options_.vbd_iterations; ++it) backend_.vbd_sweep(u0, *vbd_target_, u1, h);
  c.force_evaluations += options_.vbd_iterations;
  backend_.xpbd_velocity(u0, u1, h);
}

}  // namespace drape
