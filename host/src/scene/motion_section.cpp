// The rotation and "motion" values that spheres, boxes and meshes share:
//   rotation: [w, x, y, z] | { "axis": [x, y, z], "angle_deg": a }
//   motion:   [ { "time": t, "translation": [x, y, z], "rotation": ... }, ... ]
// The values' rules (times strictly increasing, ...) are scene_rules::check_motion's,
// applied by the collider's own check, so that a Scene built in code gets the same
// messages from drape::validate.
#include <fmt/format.h>

#include <cmath>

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

MotionKey read_key(const Node& node) {
  const ObjectReader key(node, {"time", "translation", "rotation"});
  MotionKey result;
  result.time = key.require("time").number();
  result.translation = key.vec3_or("translation", result.translation);
  if (const auto rotation = key.find("rotation")) result.rotation = read_rotation(*rotation);
  return result;
}

}  // namespace

std::array<double, 4> read_rotation(const Node& node) {
  if (node.json().is_array()) return read_quaternion(node);
  if (node.json().is_object()) return read_axis_angle(node);
  node.fail(fmt::format("must be {}, {}", kRotationForms, node.got()));
}

std::vector<MotionKey> read_motion(const Node& node) {
  const auto& items = node.array("an array of keyframes {\"time\", \"translation\", \"rotation\"}");
  std::vector<MotionKey> motion;
  if (items.empty()) scene_rules::check_motion(motion, node.path());  // [] is refused, not read as static
  motion.reserve(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) motion.push_back(read_key(node.element(i)));
  return motion;
}

}  // namespace drape::scene_sections
