// "contacts": sphere–sphere collisions between particles (issue 3).
//   { "model": "impulse" | "dem", "restitution": 0.9, "friction": 0.1, "stiffness": 1e4,
//     "damping": 10, "iterations": 4, "broad_phase": "hashed_grid" | "grid" | "brute_force",
//     "cell_size": <m, default: the largest particle diameter + skin>, "skin": 0,
//     "cloth": true, "neighbour_list": true }
// "skin" (m, >= 0): rebuild the grid only once a particle may have moved half the margin
// by which the cells exceed the largest diameter (scene.hpp ContactSettings).
// Every key is optional; the section's presence turns contacts on. "cloth" (default true):
// the cloths' vertices collide with the free particles too (sphere radius: half the
// cloth's thickness); false keeps the cloths out of the contacts. "neighbour_list" (dem with
// a skin, default true): evaluate the forces over a Verlet list kept between grid builds;
// false scans the 27 cells every time (the same contacts and sums: a speed switch).
#include "scene/scene_names.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

// Reads the keys with their types; the values' rules are scene_rules::check_contacts'.
void parse_contacts(const Node& value, const SceneContext&, Scene& scene) {
  const ObjectReader c(value, {"model", "restitution", "friction", "stiffness", "damping", "iterations",
                               "broad_phase", "cell_size", "skin", "cloth", "neighbour_list"});
  ContactSettings& s = scene.contacts;
  s.enabled = true;
  if (const auto m = c.find("model")) s.model = m->enumerated(scene_names::kContactModels);
  s.restitution = c.number_or("restitution", s.restitution);
  s.friction = c.number_or("friction", s.friction);
  s.stiffness = c.number_or("stiffness", s.stiffness);
  s.damping = c.number_or("damping", s.damping);
  if (const auto it = c.find("iterations")) s.iterations = it->integer();
  if (const auto b = c.find("broad_phase")) s.broad_phase = b->enumerated(scene_names::kBroadPhases);
  if (const auto cs = c.find("cell_size")) s.cell_size = cs->number();
  s.skin = c.number_or("skin", s.skin);
  s.cloth = c.boolean_or("cloth", s.cloth);
  s.neighbour_list = c.boolean_or("neighbour_list", s.neighbour_list);
  scene_rules::check_contacts(s, value.path());
}

}  // namespace drape::scene_sections
