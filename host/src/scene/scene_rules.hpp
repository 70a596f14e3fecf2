// The value rules of a scene, written once: the JSON reader applies them to what it has
// read (after its own type and key checks), and drape::validate applies them to a Scene
// built in code. Each check throws SceneError("<path>: <rule>, got <value>"), the path
// being the scene file's key ("springs[3].b", "cloth[0].grid.rows"), so that both routes
// give the same message for the same mistake.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "drape/scene.hpp"

namespace drape::scene_rules {

// `run_length_required`: exactly one of steps / duration must be set (false when the
// caller fixes the step count itself: RunOptions::steps).
void check_time(const TimeSettings& time, const std::string& path, bool run_length_required);
// The group's numbers (mass, radius); checked before its points are generated.
void check_group_properties(const ParticleGroup& group, const std::string& path);
// The group's points and velocities.
void check_group_points(const ParticleGroup& group, const std::string& path);
void check_spring(const Spring& spring, const std::string& path, std::int64_t particle_count);
void check_plane(const Plane& plane, const std::string& path);
// A keyframed motion (MotionKey): at least one key, finite values, unit rotations, times
// strictly increasing. `path` names the motion ("boxes[0].motion").
void check_motion(const std::vector<MotionKey>& motion, const std::string& path);
void check_sphere(const Sphere& sphere, const std::string& path);
void check_box(const Box& box, const std::string& path);
// Transform, surface, thickness, and the mesh's vertices and triangles.
void check_mesh(const MeshCollider& mesh, const std::string& path);
void check_emitter(const Emitter& emitter, const std::string& path, std::int64_t max_particles);
void check_contacts(const ContactSettings& contacts, const std::string& path);
// The grid's size against `room` (particles left for it under `limit`), spacing and
// axes. The mesh's vertices and triangles. Everything else of a cloth.
void check_cloth_grid(const Cloth& cloth, const std::string& path, std::int64_t room, std::int64_t limit);
void check_cloth_mesh(const Cloth& cloth, const std::string& path, std::int64_t room, std::int64_t limit);
void check_cloth_properties(const Cloth& cloth, const std::string& path);
// A fluid body's numbers, before its block is expanded (fluid_rules.cpp); its points
// after. The scene-level "fluid" settings. What fluids cannot be combined with yet, and
// the one fluid phase (every body's spacing and rest_density alike).
void check_fluid_body_properties(const FluidBody& body, const std::string& path);
void check_fluid_body_points(const FluidBody& body, const std::string& path);
void check_fluid_settings(const FluidSettings& fluid, const std::string& path);
void check_fluid_scene(const Scene& scene);
// WCSPH: the speed of sound (fluid.speed_of_sound, or when 0 the default 10 · √(2|g|H)
// from the fluids' height H, or 10 × their initial speed if larger), and the step it allows:
// dt <= kWcsphCourant · spacing / c, else a SceneError at time.dt naming the fix.
inline constexpr double kWcsphCourant = 0.4;
double resolved_speed_of_sound(const Scene& scene);
void check_wcsph_step(const Scene& scene);
// Counts over the whole scene: something to simulate, particle and collider totals.
void check_totals(const Scene& scene, std::int64_t max_particles);
// Forces the scene's integrator cannot apply (XPBD: cloth aerodynamics, DEM contacts).
void check_integrator_forces(const Scene& scene);
// The scene-wide drag rate (1/s).
void check_drag(double drag, const std::string& path);
// The scene's name, when it has one: a plain path part (it may name output files).
void check_name(const std::string& name, const std::string& path);

// A direction as written (any length but zero), scaled to unit length; the JSON reader
// stores its directions so, and validate() expects them so (check_unit).
Vec3 normalised(const Vec3& direction, const std::string& path);
void check_unit(const Vec3& direction, const std::string& path);
// The same for a rotation quaternion (w, x, y, z).
std::array<double, 4> normalised_quaternion(const std::array<double, 4>& q, const std::string& path);
void check_unit_quaternion(const std::array<double, 4>& q, const std::string& path);

}  // namespace drape::scene_rules
