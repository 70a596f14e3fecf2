// "meshes": triangle-mesh colliders read from OBJ files (relative to the scene).
//   { "file": "body.obj", "scale": 1, "translation": [0, 0, 0],
//     "rotation": [w, x, y, z] | { "axis": [x, y, z], "angle_deg": a },
//     "restitution": 0, "friction": 0.3, "thickness": 0.002, "motion": [keyframes] }
#include <fmt/format.h>

#include <cmath>

#include "scene/obj_file.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

MeshCollider parse_mesh(const Node& node, const SceneContext& context) {
  const ObjectReader mesh(node, {"file", "scale", "translation", "rotation", "restitution", "friction", "thickness",
                                 "motion"});
  MeshCollider result;
  const Node file = mesh.require("file");
  ObjMesh obj = read_obj_mesh(file, context);
  result.path = file.string();
  result.vertices = std::move(obj.vertices);
  result.triangles = std::move(obj.triangles);
  result.scale = mesh.number_or("scale", result.scale);
  result.translation = mesh.vec3_or("translation", result.translation);
  if (const auto rotation = mesh.find("rotation")) result.rotation = read_rotation(*rotation);
  result.restitution = mesh.number_or("restitution", result.restitution);
  result.friction = mesh.number_or("friction", result.friction);
  result.thickness = mesh.number_or("thickness", result.thickness);
  if (const auto motion = mesh.find("motion")) result.motion = read_motion(*motion);
  scene_rules::check_mesh(result, node.path());
  return result;
}

}  // namespace

void parse_meshes(const Node& value, const SceneContext& context, Scene& scene) {
  const auto& items = value.array("an array of meshes");
  if (static_cast<std::int64_t>(items.size()) > kMaxColliders) {
    value.fail(fmt::format("{} entries, over the limit of {} colliders", items.size(), kMaxColliders));
  }
  for (std::size_t i = 0; i < items.size(); ++i) scene.meshes.push_back(parse_mesh(value.element(i), context));
}

}  // namespace drape::scene_sections
