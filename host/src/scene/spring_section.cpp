// "springs": damped springs between declared particles, addressed by id (the position
// of the particle across all groups, in order).
#include <fmt/format.h>

#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

// Reads the keys with their types; the values' rules are scene_rules::check_spring's.
Spring parse_spring(const Node& node, std::int64_t particle_count) {
  const ObjectReader spring(node, {"a", "b", "stiffness", "damping", "rest_length"});
  Spring result;
  result.a = spring.require("a").integer();
  result.b = spring.require("b").integer();
  result.stiffness = spring.require("stiffness").number();
  result.damping = spring.number_or("damping", 0.0);
  if (const auto rest_length = spring.find("rest_length")) result.rest_length = rest_length->number();
  scene_rules::check_spring(result, node.path(), particle_count);
  return result;
}

}  // namespace

void parse_springs(const Node& value, const SceneContext&, Scene& scene) {
  const auto& springs = value.array("an array of springs");
  if (static_cast<std::int64_t>(springs.size()) > kMaxSprings) {
    value.fail(fmt::format("{} springs, over the limit of {}", springs.size(), kMaxSprings));
  }
  const std::int64_t particle_count = scene.declared_particle_count();
  scene.springs.reserve(springs.size());
  for (std::size_t i = 0; i < springs.size(); ++i) {
    scene.springs.push_back(parse_spring(value.element(i), particle_count));
  }
}

}  // namespace drape::scene_sections
