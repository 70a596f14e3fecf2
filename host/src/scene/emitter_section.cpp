// "emitters": sources that spawn particles in a cone at a steady rate.
#include <fmt/format.h>

#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

// Reads the keys with their types; the values' rules are scene_rules::check_emitter's.
Emitter parse_emitter(const Node& node, std::int64_t limit) {
  const ObjectReader emitter(node, {"position", "direction", "speed", "spread_deg", "rate", "lifetime",
                                    "max_particles", "mass", "radius", "seed"});
  Emitter result;
  result.position = emitter.vec3_or("position", result.position);
  if (const auto direction = emitter.find("direction"))
    result.direction = scene_rules::normalised(direction->vec3(), direction->path());
  result.speed = emitter.number_or("speed", result.speed);
  result.spread_deg = emitter.number_or("spread_deg", result.spread_deg);
  result.rate = emitter.require("rate").number();
  result.lifetime = emitter.number_or("lifetime", result.lifetime);
  result.max_particles = emitter.require("max_particles").integer();
  result.mass = emitter.require("mass").number();
  result.radius = emitter.number_or("radius", result.radius);
  result.seed = emitter.unsigned_or("seed", result.seed);
  scene_rules::check_emitter(result, node.path(), limit);
  return result;
}

}  // namespace

void parse_emitters(const Node& value, const SceneContext& context, Scene& scene) {
  const auto& emitters = value.array("an array of emitters");
  if (static_cast<std::int64_t>(emitters.size()) > kMaxEmitters) {
    value.fail(fmt::format("{} emitters, over the limit of {}", emitters.size(), kMaxEmitters));
  }
  for (std::size_t i = 0; i < emitters.size(); ++i) scene.emitters.push_back(parse_emitter(value.element(i), context.max_particles));
}

}  // namespace drape::scene_sections
