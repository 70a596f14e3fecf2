// "emitters": sources that spawn particles in a cone at a steady rate.
#include <fmt/format.h>

#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

Emitter parse_emitter(const Node& node, std::int64_t limit) {
  const ObjectReader emitter(node, {"position", "direction", "speed", "spread_deg", "rate", "lifetime",
                                    "max_particles", "mass", "radius", "seed"});
  Emitter result;
  result.position = emitter.vec3_or("position", result.position);
  result.direction = emitter.direction_or("direction", result.direction);
  result.speed = emitter.non_negative_or("speed", result.speed);
  result.spread_deg = emitter.in_range_or("spread_deg", 0.0, 180.0, result.spread_deg);
  result.rate = emitter.require("rate").positive();
  result.lifetime = emitter.positive_or("lifetime", result.lifetime);
  const Node max_particles = emitter.require("max_particles");
  result.max_particles = max_particles.integer_at_least(1);
  if (result.max_particles > limit) {
    max_particles.fail(fmt::format("over the limit of {} particles, {}", limit, max_particles.got()));
  }
  result.mass = emitter.require("mass").positive();
  result.radius = emitter.non_negative_or("radius", result.radius);
  result.seed = emitter.unsigned_or("seed", result.seed);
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
