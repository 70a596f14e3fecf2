#include "pipeline/stage_plan.hpp"

#include <algorithm>

namespace drape {

const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::Emit: return "emit";
    case Stage::Integrate: return "integrate";
    case Stage::Collide: return "collide";
    case Stage::Fluid: return "fluid";
    case Stage::BroadPhase: return "broad phase";
    case Stage::Contacts: return "contacts";
    case Stage::SelfCollision: return "self-collision";
    case Stage::Check: return "check";
  }
  return "?";
}

bool StagePlan::has(Stage stage) const {
  return std::find(step.begin(), step.end(), stage) != step.end() ||
         std::find(after_step.begin(), after_step.end(), stage) != after_step.end();
}

std::vector<Stage> StagePlan::listing() const {
  std::vector<Stage> all;
  for (std::size_t k = 0; k < kStageKinds; ++k)
    if (has(static_cast<Stage>(k))) all.push_back(static_cast<Stage>(k));
  return all;
}

StagePlan plan_stages(const Scene& scene, const SystemLayout& layout, bool stop_when_unstable) {
  StagePlan plan;
  const bool colliders = scene.has_colliders();
  plan.colliders_in_step = colliders && !scene.time.adaptive.enabled;
  plan.step.push_back(Stage::Integrate);
  if (colliders && !plan.colliders_in_step) plan.step.push_back(Stage::Collide);
  if (layout.desc.fluid.count() > 0) plan.after_step.push_back(Stage::Fluid);
  if (!scene.emitters.empty()) plan.after_step.push_back(Stage::Emit);
  if (scene.contacts.enabled) {
    plan.after_step.push_back(Stage::BroadPhase);
    if (scene.contacts.model == ContactModel::Impulse) plan.after_step.push_back(Stage::Contacts);
  }
  if (!layout.desc.self_slots.empty() || !layout.desc.cloth_triangles.empty())
    plan.after_step.push_back(Stage::SelfCollision);
  if (stop_when_unstable) plan.after_step.push_back(Stage::Check);
  return plan;
}

}  // namespace drape
