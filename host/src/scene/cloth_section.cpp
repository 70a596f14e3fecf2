// "cloth": grids or OBJ meshes of vertices joined by structural, shear and bending
// springs. The parser only reads and checks; pipeline/cloth_builder expands each cloth
// into particles, springs and surface triangles.
//
//   { "grid": { "rows": 64, "cols": 64, "spacing": 0.02, "origin": [0, 1, 0],
//               "u": [1, 0, 0], "v": [0, 0, 1] } | "mesh": "path.obj",
//     "total_mass": 0.2, "structural": { "stiffness": 5000, "damping": 1 },
//     "shear": { ... }, "bend": { ..., "diagonal": false },
//     "pins": [[0, 0], [0, 63]] | [vertex indices],
//     "thickness": 0.005, "wind": [0, 0, 0], "drag": 0.0 }
//
// A mesh is read here (tinyobjloader; faces are triangulated), so that its errors name
// the key and the file, and a Cloth built in code needs no file at all.
#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "scene/read_file.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

using scene_json::Node;
using scene_json::ObjectReader;

namespace {

// Spacing, stiffness and mass are bounded only against typos that would overflow.
constexpr std::int64_t kMaxClothSide = 100'000;

ClothSprings read_springs(const ObjectReader& cloth, const char* key, bool* diagonal) {
  ClothSprings result;
  const auto node = cloth.find(key);
  if (!node) return result;
  std::vector<std::string> keys = {"stiffness", "damping"};
  if (diagonal) keys.emplace_back("diagonal");
  const ObjectReader springs(*node, keys);
  result.stiffness = springs.require("stiffness").non_negative();
  result.damping = springs.non_negative_or("damping", 0.0);
  if (diagonal) *diagonal = springs.boolean_or("diagonal", false);
  return result;
}

void read_grid(const Node& node, std::int64_t room, std::int64_t limit, Cloth& cloth) {
  const ObjectReader grid(node, {"rows", "cols", "spacing", "origin", "u", "v"});
  const Node rows = grid.require("rows"), cols = grid.require("cols");
  cloth.rows = rows.integer_at_least(2);
  cloth.cols = cols.integer_at_least(2);
  if (cloth.rows > kMaxClothSide) rows.fail(fmt::format("must be at most {}, {}", kMaxClothSide, rows.got()));
  if (cloth.cols > kMaxClothSide) cols.fail(fmt::format("must be at most {}, {}", kMaxClothSide, cols.got()));
  if (cloth.rows * cloth.cols > room) {
    node.fail(fmt::format("{} x {} = {} vertices, over the limit of {} particles in a scene", cloth.rows, cloth.cols,
                          cloth.rows * cloth.cols, limit));
  }
  cloth.spacing = grid.require("spacing").positive();
  cloth.origin = grid.vec3_or("origin", cloth.origin);
  cloth.u = grid.direction_or("u", cloth.u);
  cloth.v = grid.direction_or("v", cloth.v);
  const Vec3& a = cloth.u;
  const Vec3& b = cloth.v;
  const Vec3 cross{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  if (std::sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]) < 1e-6) {
    grid.require("v").fail("must not be parallel to u (the grid would collapse onto a line), " +
                           grid.require("v").got());
  }
}

void read_mesh(const Node& node, const SceneContext& context, std::int64_t room, Cloth& cloth) {
  const std::string written = node.string();
  if (written.empty()) node.fail("must name an OBJ file, got \"\"");
  std::filesystem::path file(written);
  if (file.is_relative()) file = context.base_dir / file;
  std::string reason;
  const auto text = scene_io_detail::read_file_bytes(file, reason);
  if (!text) node.fail(fmt::format("cannot open mesh file \"{}\": {}", file.string(), reason));
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(*text, "", config)) {
    std::string why = reader.Error();
    while (!why.empty() && (why.back() == '\n' || why.back() == '\r')) why.pop_back();
    node.fail(fmt::format("\"{}\" is not a readable OBJ mesh: {}", written, why.empty() ? "parse error" : why));
  }
  const auto& xyz = reader.GetAttrib().vertices;
  const auto vertex_count = static_cast<std::int64_t>(xyz.size() / 3);
  if (vertex_count > room)
    node.fail(fmt::format("\"{}\" has {} vertices, over the limit of {} particles", written, vertex_count,
                          context.max_particles));
  cloth.mesh_path = written;
  cloth.mesh_vertices.reserve(static_cast<std::size_t>(vertex_count));
  for (std::int64_t i = 0; i < vertex_count; ++i) {
    const Vec3 p{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      node.fail(fmt::format("\"{}\": vertex {} is not finite", written, i + 1));
    cloth.mesh_vertices.push_back(p);
  }
  for (const auto& shape : reader.GetShapes()) {
    const auto& idx = shape.mesh.indices;
    for (std::size_t f = 0; f + 2 < idx.size(); f += 3) {
      std::array<std::int64_t, 3> t{idx[f].vertex_index, idx[f + 1].vertex_index, idx[f + 2].vertex_index};
      for (auto v : t)
        if (v < 0 || v >= vertex_count)
          node.fail(fmt::format("\"{}\": a face refers to vertex {}, but the file has {}", written, v + 1, vertex_count));
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
        node.fail(fmt::format("\"{}\": face {} repeats a vertex", written, cloth.mesh_triangles.size() + 1));
      cloth.mesh_triangles.push_back(t);
    }
  }
  if (cloth.mesh_triangles.empty()) node.fail(fmt::format("\"{}\" has no faces (a cloth mesh needs triangles)", written));
}

void read_pins(const Node& node, Cloth& cloth) {
  const auto& items = node.array("an array of [row, col] pairs or vertex indices");
  const bool grid = cloth.mesh_path.empty();
  const std::int64_t count = cloth.vertex_count();
  std::set<std::int64_t> seen;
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
      if (index < 0 || index >= count)
        pin.fail(fmt::format("no vertex {} (the cloth has {} vertices), {}", index, count, pin.got()));
    }
    if (!seen.insert(index).second) pin.fail(fmt::format("vertex {} is pinned twice", index));
    cloth.pins.push_back(index);
  }
  std::sort(cloth.pins.begin(), cloth.pins.end());
}

Cloth parse_one_cloth(const Node& node, const SceneContext& context, std::int64_t room) {
  const ObjectReader cloth(node, {"grid", "mesh", "total_mass", "structural", "shear", "bend", "pins", "thickness",
                                  "wind", "drag", "self_collision"});
  Cloth result;
  const std::string source = cloth.require_one_of({"grid", "mesh"});
  if (source == "grid") {
    read_grid(cloth.require("grid"), room, context.max_particles, result);
  } else {
    read_mesh(cloth.require("mesh"), context, room, result);
  }
  result.total_mass = cloth.require("total_mass").positive();
  if (!cloth.has("structural")) cloth.require("structural");  // "cloth[0].structural: required key is missing"
  result.structural = read_springs(cloth, "structural", nullptr);
  if (!result.mesh_path.empty() && cloth.has("shear"))
    cloth.require("shear").fail("is for grids only (a mesh has structural springs on its edges and bend springs across them)");
  result.shear = read_springs(cloth, "shear", nullptr);
  result.bend = read_springs(cloth, "bend", &result.bend_diagonal);
  if (!result.mesh_path.empty() && result.bend_diagonal)
    cloth.require("bend").fail("\"diagonal\": true is for grids only");
  if (const auto pins = cloth.find("pins")) read_pins(*pins, result);
  result.thickness = cloth.non_negative_or("thickness", 0.0);
  result.wind = cloth.vec3_or("wind", result.wind);
  result.drag = cloth.non_negative_or("drag", 0.0);
  result.self_collision = cloth.boolean_or("self_collision", false);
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
