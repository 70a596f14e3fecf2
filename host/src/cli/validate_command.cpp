#include <fmt/format.h>

#include "cli/commands.hpp"
#include "drape/scene_io.hpp"
#include "scene/mesh_geometry.hpp"

namespace drape::cli {

namespace {

// One line per keyframed collider: how many keys and the time they span (the collider
// holds its first pose before and its last after).
void print_motion(const char* kind, std::size_t i, const std::vector<MotionKey>& motion) {
  if (motion.empty()) return;
  if (motion.size() == 1) {
    fmt::print("  {}[{}]: motion of 1 key at t = {:.6g} s (a fixed pose)\n", kind, i, motion[0].time);
    return;
  }
  fmt::print("  {}[{}]: motion of {} keys over t = {:.6g} to {:.6g} s ({:.6g} s)\n", kind, i, motion.size(),
             motion.front().time, motion.back().time, motion.back().time - motion.front().time);
}

int validate_command(const std::string& scene_path) {
  try {
    const Scene scene = load_scene_file(scene_path);
    std::int64_t emitted = 0;
    for (const auto& e : scene.emitters) emitted += e.max_particles;
    std::int64_t cloth_vertices = 0;  // cloths are expanded into vertices only when a run builds them
    for (const auto& c : scene.cloths) cloth_vertices += c.vertex_count();
    std::int64_t fluid_particles = 0;  // the parser has expanded each block into its lattice already
    for (const auto& f : scene.fluids) fluid_particles += static_cast<std::int64_t>(f.positions.size());
    fmt::print("{}: valid scene \"{}\": {} particle(s), {} cloth(s) of {} vertices, {} fluid(s) of {} particles, "
               "{} spring(s), {} plane(s), "
               "{} sphere(s), {} box(es), {} mesh(es), {} emitter(s) (up to {} emitted), integrator {}, backend {}, precision {}\n",
               scene_path, scene.name, scene.declared_particle_count(), scene.cloths.size(), cloth_vertices,
               scene.fluids.size(), fluid_particles, scene.springs.size(), scene.planes.size(), scene.spheres.size(), scene.boxes.size(),
               scene.meshes.size(), scene.emitters.size(), emitted, to_string(scene.time.integrator),
               to_string(scene.backend), to_string(scene.precision));
    for (std::size_t i = 0; i < scene.meshes.size(); ++i) {
      const MeshCollider& mesh = scene.meshes[i];
      const Bounds box = bounds_of(world_triangles(mesh));
      fmt::print("  meshes[{}] \"{}\": {} triangle(s), bounding box [{:.6g}, {:.6g}, {:.6g}] to [{:.6g}, {:.6g}, "
                 "{:.6g}] m (world), {}\n",
                 i, mesh.path, mesh.triangles.size(), box.lo[0], box.lo[1], box.lo[2], box.hi[0], box.hi[1], box.hi[2],
                 is_closed(mesh) ? "closed" : "open (some edge is not shared by exactly two triangles)");
    }
    for (std::size_t i = 0; i < scene.spheres.size(); ++i) print_motion("spheres", i, scene.spheres[i].motion);
    for (std::size_t i = 0; i < scene.boxes.size(); ++i) print_motion("boxes", i, scene.boxes[i].motion);
    for (std::size_t i = 0; i < scene.meshes.size(); ++i) print_motion("meshes", i, scene.meshes[i].motion);
    for (const std::string& warning : scene_warnings(scene, scene.precision))
      fmt::print(stderr, "drape: warning: {}\n", warning);
    return 0;
  } catch (const Error& e) {
    fmt::print(stderr, "drape: error: {}\n", e.what());
    return static_cast<int>(e.code());
  }
}

}  // namespace

Subcommand add_validate_command(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("validate", "Check a scene file and report what it holds");
  cmd->add_option("SCENE", *path, "Scene file (JSON)")->required();
  return {cmd, [path] { return validate_command(*path); }};
}

}  // namespace drape::cli
