// The stages a scene runs every step, chosen once from the scene: the step itself, then
// the stages on the accepted state, in the order they run.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "drape/scene.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {

enum class Stage {
  Emit,           // deaths and births within the step
  Integrate,      // the step (with the colliders at its end when colliders_in_step)
  Collide,        // the colliders, after an accepted adaptive step
  Fluid,          // SPH fluid: the density projection after the step
  BroadPhase,     // the contacts' grid where it is no longer exact; the count at frames
  Contacts,       // impulse contacts: the projection after the step
  SelfCollision,  // cloth vertex-vertex and the triangles model, after the step
  Check,          // non-finite or runaway particles
};
inline constexpr std::size_t kStageKinds = 8;

// stats.json's stage_seconds key and the first word of its Simulation::stage_list entry.
const char* stage_name(Stage stage);

struct StagePlan {
  std::vector<Stage> step;        // integrate, then collide where it is its own stage
  std::vector<Stage> after_step;  // on the accepted state: emit, broad phase, contacts, ...
  // Symplectic Euler's one pass resolves the colliders inside the step; adaptive steps
  // resolve them once accepted, as their own stage.
  bool colliders_in_step = false;

  bool has(Stage stage) const;
  // Every stage in the order stats.json and stage_list() list them: a step's cycle as
  // it starts from the emission that the previous step ended with.
  std::vector<Stage> listing() const;
};

StagePlan plan_stages(const Scene& scene, const SystemLayout& layout, bool stop_when_unstable);

}  // namespace drape
