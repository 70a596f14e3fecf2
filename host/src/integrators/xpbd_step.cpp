// One XPBD step (Macklin, Müller & Chentanais 2016) over the Backend's three XPBD ops: per
// substep of h/substeps, predict with the external forces (gravity, drag), run the Jacobi
// sweeps over the spring constraints from λ = 0, and take the velocity from the motion.
// The colliders come after, in Stepper::step (colliders_in_step), as for every scheme.
#include <utility>

#include "integrators/stepper.hpp"

namespace drape {

void Stepper::xpbd(const DeviceVector& u0, DeviceVector& u1, double h, StepCounters& c) {
  const double hs = h / static_cast<double>(options_.xpbd_substeps);
  for (std::int64_t sub = 0; sub < options_.xpbd_substeps; ++sub) {
    const DeviceVector* start = &u0;
    if (sub > 0) {  // the last substep's result is this one's start: kept apart from u1
      backend_.copy(*xpbd_start_, u1);
      start = xpbd_start_.get();
    }
    backend_.xpbd_predict(*start, u1, hs);
    // Jacobi reads one vector and writes another: the sweeps alternate u1 and scratch_.
    DeviceVector* from = &u1;
    DeviceVector* to = scratch_.get();
    for (std::int64_t it = 0; it < options_.xpbd_iterations; ++it) {
      backend_.xpbd_sweep(*start, *from, *to, *xpbd_lambda_, hs, it == 0);
      std::swap(from, to);
    }
    c.force_evaluations += options_.xpbd_iterations;
    if (from != &u1) backend_.copy(u1, *from);
    backend_.xpbd_velocity(*start, u1, hs);
  }
}

}  // namespace drape
