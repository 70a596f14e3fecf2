// "contacts": sphere–sphere collisions between particles (issue 3).
//   { "model": "impulse" | "dem", "restitution": 0.9, "friction": 0.1, "stiffness": 1e4,
//     "damping": 10, "iterations": 4, "broad_phase": "hashed_grid" | "grid" | "brute_force",
//     "cell_size": <m, default: the largest particle diameter + skin>, "skin": 0,
//     "cloth": true }
// "skin" (m, >= 0): rebuild the grid only once a particle may have moved half the margin
// by which the cells exceed the largest diameter (scene.hpp ContactSettings).
// Every key is optional; the section's presence turns contacts on. "cloth" (default true):
// the cloths' vertices collide with the free particles too (sphere radius: half the
// cloth's thickness); false keeps the cloths out of the contacts.
#include <fmt/format.h>

#include "scene/scene_names.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

void parse_contacts(const Node& value, const SceneContext&, Scene& scene) {
  const ObjectReader c(value, {"model", "restitution", "friction", "stiffness", "damping", "iterations",
                               "broad_phase", "cell_size", "skin", "cloth"});
  ContactSettings& s = scene.contacts;
  s.enabled = true;
  if (const auto m = c.find("model")) s.model = m->enumerated(scene_names::kContactModels);
  s.restitution = c.in_range_or("restitution", 0.0, 1.0, s.restitution);
  s.friction = c.non_negative_or("friction", s.friction);
  s.stiffness = c.non_negative_or("stiffness", s.stiffness);
  s.damping = c.non_negative_or("damping", s.damping);
  if (const auto it = c.find("iterations")) {
    s.iterations = it->integer_at_least(1);
    if (s.iterations > 1000) it->fail(fmt::format("must be <= 1000, {}", it->got()));
  }
  if (const auto b = c.find("broad_phase")) s.broad_phase = b->enumerated(scene_names::kBroadPhases);
  if (const auto cs = c.find("cell_size")) s.cell_size = cs->positive();
  s.skin = c.non_negative_or("skin", s.skin);
  s.cloth = c.boolean_or("cloth", s.cloth);
}

}  // namespace drape::scene_sections
