// "cloth": grids or OBJ meshes of vertices joined by structural, shear and bending
// springs. The parser only reads and checks; pipeline/cloth_builder expands each cloth
// into particles, springs and surface triangles.
//
//   { "grid": { "rows": 64, "cols": 64, "spacing": 0.02, "origin": [0, 1, 0],
//               "u": [1, 0, 0], "v": [0, 0, 1] } | "mesh": "path.obj",
//     "total_mass": 0.2, "structural": { "stiffness": 5000, "damping": 1 },
//     "shear": { ... }, "bend": { ..., "diagonal": false },
//     "pins": [[0, 0], [0, 63]] | [vertex indices],
//     "thickness": 0.005, "wind": [0, 0, 0], "drag": 0.0,
//     "self_collision": true | false | { "model": "spheres" | "triangles", "thickness": 0.002 } }
//
// A mesh is read here (scene/obj_file: faces are triangulated), so that its errors name
// the key and the file, and a Cloth built in code needs no file at all.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "scene/obj_file.hpp"
#include "scene/scene_names.hpp"
#include "scene/scene_rules.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

ClothSprings read_springs(const ObjectReader& cloth, const char* key, bool* diagonal) {
  ClothSprings result;
  const auto node = cloth.find(key);
  if (!node) return result;
  std::vector<std::string> keys = {"stiffness", "damping"};
  if (diagonal) keys.emplace_back("diagonal");
  const ObjectReader springs(*node, keys);
  result.stiffness = springs.require("stiffness").number();
  result.damping = springs.number_or("damping", 0.0);
  if (diagonal) *diagonal = springs.boolean_or("diagonal", false);
  return result;
}

void read_grid(const Node& node, Cloth& cloth) {
  const ObjectReader grid(node, {"rows", "cols", "spacing", "origin", "u", "v"});
  cloth.rows = grid.require("rows").integer();
  cloth.cols = grid.require("cols").integer();
  cloth.spacing = grid.require("spacing").number();
  cloth.origin = grid.vec3_or("origin", cloth.origin);
  if (const auto u = grid.find("u")) cloth.u = scene_rules::normalised(u->vec3(), u->path());
  if (const auto v = grid.find("v")) cloth.v = scene_rules::normalised(v->vec3(), v->path());
}

void read_mesh(const Node& node, const SceneContext& context, std::int64_t room, Cloth& cloth) {
  ObjMesh mesh = read_obj_mesh(node, context);
  const auto vertex_count = static_cast<std::int64_t>(mesh.vertices.size());
  if (vertex_count > room)  // scene_rules::check_cloth_mesh says it again for code-built meshes
    node.fail(fmt::format("\"{}\" has {} vertices, over the limit of {} particles", node.string(), vertex_count,
                          context.max_particles));
  cloth.mesh_path = node.string();
  cloth.mesh_vertices = std::move(mesh.vertices);
  cloth.mesh_triangles = std::move(mesh.triangles);
}

// true / false, or an object choosing the model; `true` is the spheres model.
void read_self_collision(const Node& node, Cloth& cloth) {
  if (node.json().is_boolean()) {
    cloth.self_collision = node.boolean();
    return;
  }
  if (!node.json().is_object())
    node.fail("must be true, false or {\"model\": \"spheres\" | \"triangles\", \"thickness\": m}, " + node.got());
  const ObjectReader self(node, {"model", "thickness"});
  cloth.self_collision = true;
  cloth.self_collision_model = self.require("model").enumerated(scene_names::kSelfCollisionModels);
  if (const auto thickness = self.find("thickness")) {
    if (cloth.self_collision_model != SelfCollisionModel::Triangles)
      thickness->fail("is for \"model\": \"triangles\" (spheres use the cloth's \"thickness\")");
    cloth.self_collision_thickness = thickness->positive();
  }
}

void read_pins(const Node& node, Cloth& cloth) {
  const auto& items = node.array("an array of [row, col] pairs or vertex indices");
  const bool grid = cloth.mesh_path.empty();
  for (std::size_t k = 0; k < items.size(); ++k) {
    const Node pin = node.element(k);
    std::int64_t index = 0;
    if (pin.json().is_array()) {
      if (!grid) pin.fail("must be a vertex index (a mesh has no rows and columns), " + pin.got());
      if (pin.json().size() != 2) pin.fail("must be a [row, col] pair, " + pin.got());
      const std::int64_t r = pin.element(0).integer(), c = pin.element(1).integer();
      if (r < 0 || r >= cloth.rows)
        pin.element(0).fail(fmt::format("row must be in [0, {}], {}", cloth.rows - 1, pin.element(0).got()));
      if (c < 0 || c >= cloth.cols)
        pin.element(1).fail(fmt::format("column must be in [0, {}], {}", cloth.cols - 1, pin.element(1).got()));
      index = r * cloth.cols + c;
    } else {
      index = pin.integer();
    }
    cloth.pins.push_back(index);
  }
}

// Reads the keys with their types; the values' rules are scene_rules'. The key checks
// that only JSON can fail (shear written for a mesh) stay here.
Cloth parse_one_cloth(const Node& node, const SceneContext& context, std::int64_t room) {
  const ObjectReader cloth(node, {"grid", "mesh", "total_mass", "structural", "shear", "bend", "pins", "thickness",
                                  "wind", "drag", "self_collision"});
  Cloth result;
  const std::string source = cloth.require_one_of({"grid", "mesh"});
  if (source == "grid") {
    read_grid(cloth.require("grid"), result);
    scene_rules::check_cloth_grid(result, node.path(), room, context.max_particles);
  } else {
    read_mesh(cloth.require("mesh"), context, room, result);
    scene_rules::check_cloth_mesh(result, node.path(), room, context.max_particles);
  }
  result.total_mass = cloth.require("total_mass").number();
  if (!cloth.has("structural")) cloth.require("structural");  // "cloth[0].structural: required key is missing"
  result.structural = read_springs(cloth, "structural", nullptr);
  if (!result.mesh_path.empty() && cloth.has("shear"))
    cloth.require("shear").fail("is for grids only (a mesh has structural springs on its edges and bend springs across them)");
  result.shear = read_springs(cloth, "shear", nullptr);
  result.bend = read_springs(cloth, "bend", &result.bend_diagonal);
  if (const auto pins = cloth.find("pins")) read_pins(*pins, result);
  result.thickness = cloth.number_or("thickness", 0.0);
  result.wind = cloth.vec3_or("wind", result.wind);
  result.drag = cloth.number_or("drag", 0.0);
  if (const auto self = cloth.find("self_collision")) read_self_collision(*self, result);
  scene_rules::check_cloth_properties(result, node.path());
  std::sort(result.pins.begin(), result.pins.end());  // after the checks, whose messages name the pin as written
  return result;
}

}  // namespace

void parse_cloth(const Node& value, const SceneContext& context, Scene& scene) {
  const auto& items = value.array("an array of cloths");
  std::int64_t used = scene.declared_particle_count();
  for (const auto& c : scene.cloths) used += c.vertex_count();
  for (std::size_t i = 0; i < items.size(); ++i) {
    scene.cloths.push_back(parse_one_cloth(value.element(i), context, context.max_particles - used));
    used += scene.cloths.back().vertex_count();
  }
}

}  // namespace drape::scene_sections
