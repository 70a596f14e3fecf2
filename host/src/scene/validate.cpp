// drape::validate: the JSON reader's rules (scene_rules.hpp) over a Scene built in code,
// section by section in the reader's order, so that a scene with several mistakes is
// refused for the same one either way. The enum and finiteness checks are for what only
// code can produce (a cast integer, a NaN): JSON cannot hold those.
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "scene/scene_names.hpp"
#include "scene/scene_rules.hpp"
#include "scene/validate_scene.hpp"

namespace drape {

namespace scene_rules {

namespace {

std::string item(const char* array, std::size_t index) { return fmt::format("{}[{}]", array, index); }

// The reader's message for an array over its limit ("planes: 5000 entries, over the
// limit of 4096 colliders").
void check_count(std::size_t count, std::int64_t limit, const char* array, const char* noun, const char* unit = "") {
  if (static_cast<std::uint64_t>(count) > static_cast<std::uint64_t>(limit)) {
    throw SceneError(fmt::format("{}: {} {}, over the limit of {}{}", array, count, noun, limit, unit));
  }
}

template <class E, std::size_t N>
void check_enum(E value, const std::pair<const char*, E> (&table)[N], const char* path) {
  for (const auto& entry : table)
    if (entry.second == value) return;
  throw SceneError(fmt::format("{}: must be a value of its enum, got {}", path, static_cast<long long>(value)));
}

void check_vec3(const Vec3& v, const char* path) {
  for (double x : v)
    if (!std::isfinite(x)) throw SceneError(fmt::format("{}: must be an array of 3 finite numbers, got [{}, {}, {}]", path, v[0], v[1], v[2]));
}

}  // namespace

void validate_scene(const Scene& scene, const SceneLimits& limits, bool run_length_required) {
  if (limits.max_particles < 1 || limits.max_particles > kMaxParticles) {
    throw std::invalid_argument(fmt::format("validate: SceneLimits::max_particles must be in 1..{}, got {}",
                                            kMaxParticles, limits.max_particles));
  }
  const std::int64_t limit = limits.max_particles;
  if (!scene.name.empty()) check_name(scene.name, "name");  // a scene built in code may have none
  check_enum(scene.backend, scene_names::kBackends, "backend");
  check_enum(scene.precision, scene_names::kPrecisions, "precision");
  check_time(scene.time, "time", run_length_required);
  check_vec3(scene.gravity, "gravity");
  check_drag(scene.drag, "drag");

  // Counts first: they bound the loops below.
  check_count(scene.springs.size(), kMaxSprings, "springs", "springs");
  check_count(scene.planes.size(), kMaxColliders, "planes", "entries", " colliders");
  check_count(scene.spheres.size(), kMaxColliders, "spheres", "entries", " colliders");
  check_count(scene.boxes.size(), kMaxColliders, "boxes", "entries", " colliders");
  check_count(scene.meshes.size(), kMaxColliders, "meshes", "entries", " colliders");
  check_count(scene.emitters.size(), kMaxEmitters, "emitters", "emitters");

  std::int64_t declared = 0;
  for (std::size_t i = 0; i < scene.particles.size(); ++i) {
    const ParticleGroup& group = scene.particles[i];
    check_group_properties(group, item("particles", i));
    check_group_points(group, item("particles", i));
    declared += static_cast<std::int64_t>(group.positions.size());
    if (declared > limit)
      throw SceneError(fmt::format("{}: {} particles declared up to here, over the limit of {}", item("particles", i),
                                   declared, limit));
  }
  for (std::size_t i = 0; i < scene.springs.size(); ++i) check_spring(scene.springs[i], item("springs", i), declared);
  for (std::size_t i = 0; i < scene.planes.size(); ++i) check_plane(scene.planes[i], item("planes", i));
  for (std::size_t i = 0; i < scene.spheres.size(); ++i) check_sphere(scene.spheres[i], item("spheres", i));
  for (std::size_t i = 0; i < scene.emitters.size(); ++i) check_emitter(scene.emitters[i], item("emitters", i), limit);
  check_contacts(scene.contacts, "contacts");
  for (std::size_t i = 0; i < scene.boxes.size(); ++i) check_box(scene.boxes[i], item("boxes", i));
  for (std::size_t i = 0; i < scene.meshes.size(); ++i) check_mesh(scene.meshes[i], item("meshes", i));
  std::int64_t used = declared;
  for (std::size_t i = 0; i < scene.cloths.size(); ++i) {
    const Cloth& cloth = scene.cloths[i];
    const std::string path = item("cloth", i);
    if (cloth.mesh_path.empty()) {
      check_cloth_grid(cloth, path, limit - used, limit);
    } else {
      check_cloth_mesh(cloth, path, limit - used, limit);
    }
    check_cloth_properties(cloth, path);
    used += cloth.vertex_count();
  }
  for (std::size_t i = 0; i < scene.fluids.size(); ++i) {
    check_fluid_body_properties(scene.fluids[i], item("fluids", i));
    check_fluid_body_points(scene.fluids[i], item("fluids", i));
  }
  if (!scene.fluids.empty()) check_fluid_settings(scene.fluid, "fluid");
  check_fluid_scene(scene);
  check_totals(scene, limit);
  check_integrator_forces(scene);
}

}  // namespace scene_rules

void validate(const Scene& scene, const SceneLimits& limits) { scene_rules::validate_scene(scene, limits, true); }

}  // namespace drape
