// One parser per top-level scene key. Each reads the key's JSON value into `scene`,
// refusing anything invalid with a SceneError that names the key path (json_reader.hpp).
// parse_scene.cpp holds the table that maps key names to these functions.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "drape/scene.hpp"
#include "scene/json_reader.hpp"

namespace drape::scene_sections {

struct SceneContext {
  std::string source_name;         // the default scene name
  std::filesystem::path base_dir;  // where relative particle files are looked up
  std::int64_t max_particles;      // SceneLimits::max_particles (drape/scene_io.hpp)
};

using SectionParser = void (*)(const scene_json::Node& value, const SceneContext& context, Scene& scene);

void parse_time(const scene_json::Node& value, const SceneContext& context, Scene& scene);
void parse_particles(const scene_json::Node& value, const SceneContext& context, Scene& scene);
// Springs refer to particles by id: call after parse_particles.
void parse_springs(const scene_json::Node& value, const SceneContext& context, Scene& scene);
void parse_planes(const scene_json::Node& value, const SceneContext& context, Scene& scene);
void parse_spheres(const scene_json::Node& value, const SceneContext& context, Scene& scene);
void parse_emitters(const scene_json::Node& value, const SceneContext& context, Scene& scene);
void parse_contacts(const scene_json::Node& value, const SceneContext& context, Scene& scene);
void parse_boxes(const scene_json::Node& value, const SceneContext& context, Scene& scene);
// Mesh colliders read their OBJ files relative to context.base_dir.
void parse_meshes(const scene_json::Node& value, const SceneContext& context, Scene& scene);
// Cloth vertices take the ids after the declared particles: call after parse_particles.
void parse_cloth(const scene_json::Node& value, const SceneContext& context, Scene& scene);
// Fluid particles take the ids after the cloth vertices: call after parse_cloth.
void parse_fluids(const scene_json::Node& value, const SceneContext& context, Scene& scene);
void parse_fluid(const scene_json::Node& value, const SceneContext& context, Scene& scene);

// Values shared by the collider sections (motion_section.cpp): a rotation as
// [w, x, y, z] or {"axis", "angle_deg"} (a unit quaternion), and a keyframed motion.
std::array<double, 4> read_rotation(const scene_json::Node& node);
std::vector<MotionKey> read_motion(const scene_json::Node& node);

}  // namespace drape::scene_sections
