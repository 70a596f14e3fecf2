// "meshes": static triangle-mesh colliders read from OBJ files (relative to the scene).
//   { "file": "body.obj", "scale": 1, "translation": [0, 0, 0],
//     "rotation": [w, x, y, z] | { "axis": [x, y, z], "angle_deg": a },
//     "restitution": 0, "friction": 0.3, "thickness": 0.002 }
// "motion" (keyframes, issue 15) is a known key that is refused for now, so that a scene
// written for it fails with that reason rather than as a typo.
#include <fmt/format.h>

#include <cmath>

#include "scene/obj_file.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

constexpr const char* kRotationForms = "[w, x, y, z] (a quaternion) or {\"axis\": [x, y, z], \"angle_deg\": a}";

std::array<double, 4> read_axis_angle(const Node& node) {
  const ObjectReader rotation(node, {"axis", "angle_deg"});
  const Node axis_node = rotation.require("axis");
  const Vec3 axis = scene_rules::normalised(axis_node.vec3(), axis_node.path());
  const double half = 0.5 * rotation.require("angle_deg").number() * M_PI / 180.0;
  const double s = std::sin(half);
  return {std::cos(half), s * axis[0], s * axis[1], s * axis[2]};
}

std::array<double, 4> read_quaternion(const Node& node) {
  if (node.json().size() != 4) node.fail(fmt::format("must be {}, {}", kRotationForms, node.got()));
  std::array<double, 4> q{};
  for (std::size_t k = 0; k < 4; ++k) q[k] = node.element(k).number();
  return scene_rules::normalised_quaternion(q, node.path());
}

std::array<double, 4> read_rotation(const Node& node) {
  if (node.json().is_array()) return read_quaternion(node);
  if (node.json().is_object()) return read_axis_angle(node);
  node.fail(fmt::format("must be {}, {}", kRotationForms, node.got()));
}

MeshCollider parse_mesh(const Node& node, const SceneContext& context) {
  const ObjectReader mesh(node, {"file", "scale", "translation", "rotation", "restitution", "friction", "thickness",
                                 "motion"});
  if (const auto motion = mesh.find("motion")) {
    motion->fail("keyframed motion is not supported yet (meshes are static colliders for now); remove \"motion\"");
  }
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
