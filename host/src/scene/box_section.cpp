// "boxes": static axis-aligned solid boxes, obstacles for particles and cloth.
//   { "center": [0, 0.5, 0], "half_extents": [0.5, 0.5, 0.5], "restitution": 0, "friction": 0 }
#include <fmt/format.h>

#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

constexpr double kMaxFriction = 10.0;  // as for planes and spheres: catches typos only

Box parse_box(const Node& node) {
  const ObjectReader box(node, {"center", "half_extents", "restitution", "friction"});
  Box result;
  result.center = box.vec3_or("center", result.center);
  const Node half = box.require("half_extents");
  result.half_extents = half.vec3();
  for (double h : result.half_extents)
    if (!(h > 0.0)) half.fail("must be > 0 in every component, " + half.got());
  result.restitution = box.in_range_or("restitution", 0.0, 1.0, 0.0);
  result.friction = box.in_range_or("friction", 0.0, kMaxFriction, 0.0);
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
