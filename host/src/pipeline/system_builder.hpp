// Turns a Scene into what a backend holds: the slot layout (declared particles first,
// then each emitter's slots), the static SystemDesc and the initial state vector.
#pragma once

#include <vector>

#include "backends/backend.hpp"
#include "drape/scene.hpp"

namespace drape {

struct SystemLayout {
  std::int64_t declared = 0;  // slots [0, declared) hold the declared particles
  // Slot of each declared id: = id without contacts; with contacts spring ends come first
  // (in id order), then the free particles: slots [sortable_begin, capacity) are the
  // sortable range that the broad phase reorders, so a free particle's slot then changes
  // every step (the backend keeps ids per slot: Backend::download_ids).
  std::vector<std::int64_t> slot_of_id;
  std::int64_t sortable_begin = 0;
  std::int64_t capacity = 0;  // + every emitter's max_particles
  SystemDesc desc;
  std::vector<Real4> initial_state;  // 2N entries
  std::vector<double> slot_mass;     // per slot (0 for unused emitter slots)
  std::vector<double> slot_inv_mass; // per slot (0: pinned or unused)
  std::vector<double> rest_lengths;  // per scene spring, resolved
  Vec3 box_min{0, 0, 0}, box_max{0, 0, 0};  // initial bounding box of particles and emitters
  // contacts.skin > 0: cell size minus the largest contact distance. The grid stays exact
  // while no particle has moved more than half of it since the last build; 0: the
  // pipeline rebuilds the grid every step.
  double grid_margin = 0.0;
};

SystemLayout build_system(const Scene& scene, Precision precision);

// Whether any force depends on velocity (drag, spring damping): verlet cannot then reuse
// its end-of-step acceleration.
bool has_velocity_dependent_forces(const Scene& scene);

}  // namespace drape
