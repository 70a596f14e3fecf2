// "springs": damped springs between declared particles, addressed by id (the position
// of the particle across all groups, in order).
#include <fmt/format.h>

#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

std::int64_t read_particle_id(const ObjectReader& spring, std::string_view key, std::int64_t particle_count) {
  const Node node = spring.require(key);
  const std::int64_t id = node.integer();
  if (id < 0 || id >= particle_count) {
    node.fail(fmt::format("no particle with id {} (the scene declares {} particles)", id, particle_count));
  }
  return id;
}

Spring parse_spring(const Node& node, std::int64_t particle_count) {
  const ObjectReader spring(node, {"a", "b", "stiffness", "damping", "rest_length"});
  Spring result;
  result.a = read_particle_id(spring, "a", particle_count);
  result.b = read_particle_id(spring, "b", particle_count);
  if (result.a == result.b) {
    spring.require("b").fail(fmt::format("must differ from a (a spring joins two particles), got {}", result.b));
  }
  result.stiffness = spring.require("stiffness").non_negative();
  result.damping = spring.non_negative_or("damping", 0.0);
  if (const auto rest_length = spring.find("rest_length")) result.rest_length = rest_length->non_negative();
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
