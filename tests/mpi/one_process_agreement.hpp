// A decomposed run stepped beside the single-process Simulation of the same scene (which
// every rank also runs): ownership checked after every step, stats and trajectories at
// every frame. Shared by the decomposition's tests; every call is collective.
#pragma once

#include <cstdint>
#include <functional>

#include "mpi/decomposed_simulation.hpp"

namespace drape::mpi {

struct Agreement {
  std::int64_t frames = 0;
  std::int64_t migrations = 0;   // owner changes seen (rank 0)
  double fastest_migrant = 0.0;  // |v_x| of the fastest particle seen changing owner (rank 0)
  double worst = 0.0;            // largest difference of a position or of v·dt at a frame (rank 0)
  std::int64_t most_contacts = 0;  // the largest contact count of a frame
};

// Steps `sim` to its end beside a Simulation of `scene`. After every step: the owned ids
// of all ranks are every id exactly once (EXPECT: the ranks stay in step on failure),
// then `after_step` (may be collective). At every frame: the contact count, particle
// count, step and time equal, energies and momentum within 1e-12; positions and v·dt
// compared into `worst`.
Agreement step_beside_one_process(const Scene& scene, DecomposedSimulation& sim,
                                  const std::function<void()>& after_step = {});

}  // namespace drape::mpi
