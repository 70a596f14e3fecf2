// "planes" (static) and "spheres" (static, or keyframed by "motion").
#include <fmt/format.h>

#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

// The readers take the keys with their types; the values' rules are scene_rules'.
template <class Collider>
void read_surface(const ObjectReader& reader, Collider& collider) {
  collider.restitution = reader.number_or("restitution", 0.0);
  collider.friction = reader.number_or("friction", 0.0);
}

Plane parse_plane(const Node& node) {
  const ObjectReader plane(node, {"point", "normal", "restitution", "friction"});
  Plane result;
  result.point = plane.vec3_or("point", result.point);
  if (const auto normal = plane.find("normal")) result.normal = scene_rules::normalised(normal->vec3(), normal->path());
  read_surface(plane, result);
  scene_rules::check_plane(result, node.path());
  return result;
}

Sphere parse_sphere(const Node& node) {
  const ObjectReader sphere(node, {"center", "radius", "restitution", "friction", "motion"});
  Sphere result;
  result.center = sphere.vec3_or("center", result.center);
  result.radius = sphere.number_or("radius", result.radius);
  read_surface(sphere, result);
  if (const auto motion = sphere.find("motion")) result.motion = read_motion(*motion);
  scene_rules::check_sphere(result, node.path());
  return result;
}

template <class Collider>
void parse_colliders(const Node& value, const char* what, Collider (*parse_one)(const Node&),
                     std::vector<Collider>& out) {
  const auto& items = value.array(what);
  if (static_cast<std::int64_t>(items.size()) > kMaxColliders) {
    value.fail(fmt::format("{} entries, over the limit of {} colliders", items.size(), kMaxColliders));
  }
  for (std::size_t i = 0; i < items.size(); ++i) out.push_back(parse_one(value.element(i)));
}

}  // namespace

void parse_planes(const Node& value, const SceneContext&, Scene& scene) {
  parse_colliders(value, "an array of planes", parse_plane, scene.planes);
}

void parse_spheres(const Node& value, const SceneContext&, Scene& scene) {
  parse_colliders(value, "an array of spheres", parse_sphere, scene.spheres);
}

}  // namespace drape::scene_sections
