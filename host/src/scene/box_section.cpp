// "boxes": solid boxes, obstacles for particles and cloth, axis-aligned unless turned.
//   { "center": [0, 0.5, 0], "half_extents": [0.5, 0.5, 0.5], "restitution": 0, "friction": 0,
//     "rotation": [w, x, y, z] | {"axis", "angle_deg"}, "motion": [keyframes] }
#include <fmt/format.h>

#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

// Reads the keys with their types; the values' rules are scene_rules::check_box's.
Box parse_box(const Node& node) {
  const ObjectReader box(node, {"center", "half_extents", "restitution", "friction", "rotation", "motion"});
  Box result;
  result.center = box.vec3_or("center", result.center);
  result.half_extents = box.require("half_extents").vec3();
  result.restitution = box.number_or("restitution", 0.0);
  result.friction = box.number_or("friction", 0.0);
  if (const auto rotation = box.find("rotation")) result.rotation = read_rotation(*rotation);
  if (const auto motion = box.find("motion")) result.motion = read_motion(*motion);
  scene_rules::check_box(result, node.path());
  return result;
}

}  // namespace

void parse_boxes(const Node& value, const SceneContext&, Scene& scene) {
  const auto& items = value.array("an array of boxes");
  if (static_cast<std::int64_t>(items.size()) > kMaxColliders) {
    value.fail(fmt::format("{} entries, over the limit of {} colliders", items.size(), kMaxColliders));
  }
  for (std::size_t i = 0; i < items.size(); ++i) scene.boxes.push_back(parse_box(value.element(i)));
}

}  // namespace drape::scene_sections
