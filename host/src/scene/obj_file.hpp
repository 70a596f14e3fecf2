// OBJ triangle meshes for the scene sections that name one (cloth "mesh", "meshes"
// "file"): read relative to the scene file and triangulated by tinyobjloader, with errors
// that name the key and the file.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "drape/scene.hpp"
#include "scene/json_reader.hpp"
#include "scene/scene_sections.hpp"

namespace drape::scene_sections {

struct ObjMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::int64_t, 3>> triangles;  // 0-based, every face triangulated
};

// `node` holds the file name as written (a string). Fails at the node when the name is
// empty, the file cannot be read or is not OBJ.
ObjMesh read_obj_mesh(const scene_json::Node& node, const SceneContext& context);

}  // namespace drape::scene_sections
