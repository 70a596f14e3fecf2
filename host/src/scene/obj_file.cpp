#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>

#include "scene/obj_file.hpp"

#include <fmt/format.h>

#include <filesystem>

#include "scene/read_file.hpp"

namespace drape::scene_sections {

ObjMesh read_obj_mesh(const scene_json::Node& node, const SceneContext& context) {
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
  ObjMesh mesh;
  const auto& xyz = reader.GetAttrib().vertices;
  mesh.vertices.reserve(xyz.size() / 3);
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) mesh.vertices.push_back({xyz[i], xyz[i + 1], xyz[i + 2]});
  for (const auto& shape : reader.GetShapes()) {
    const auto& idx = shape.mesh.indices;
    for (std::size_t f = 0; f + 2 < idx.size(); f += 3)
      mesh.triangles.push_back({idx[f].vertex_index, idx[f + 1].vertex_index, idx[f + 2].vertex_index});
  }
  return mesh;
}

}  // namespace drape::scene_sections
