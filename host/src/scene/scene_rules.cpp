#include "scene/scene_rules.hpp"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "drape/error.hpp"
#include "scene/scene_names.hpp"

namespace drape::scene_rules {

namespace {

// Friction is a Coulomb coefficient: above 1 is unusual but physical (rubber on rubber),
// so the bound only catches typos.
constexpr double kMaxFriction = 10.0;
// Cloth sides are bounded only against typos whose products would overflow.
constexpr std::int64_t kMaxClothSide = 100'000;
constexpr std::int64_t kMaxContactIterations = 1000;
// A direction computed in float32 and widened is off unit length by ~1e-7.
constexpr double kUnitTolerance = 1e-6;

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw SceneError(path + ": " + what); }

std::string at(const std::string& parent, const char* key) { return parent.empty() ? key : parent + "." + key; }
std::string at(const std::string& parent, std::size_t index) { return fmt::format("{}[{}]", parent, index); }

// The value as the messages show it: the shortest round-trip form, like the JSON text.
std::string shown(double x) { return fmt::format("{}", x); }
// A 0-based vertex index as the 1-based number an OBJ file shows, without overflowing at
// the largest index (a scene built in code may hold any value there).
std::string one_based(std::int64_t index) {
  return index >= 0 ? std::to_string(static_cast<std::uint64_t>(index) + 1) : std::to_string(index + 1);
}
std::string shown(const Vec3& v) { return fmt::format("[{}, {}, {}]", v[0], v[1], v[2]); }

void finite(double x, const std::string& path) {
  if (!std::isfinite(x)) fail(path, "must be finite, got " + shown(x));
}

void finite(const Vec3& v, const std::string& path) {
  for (double x : v)
    if (!std::isfinite(x)) fail(path, "must be an array of 3 finite numbers, got " + shown(v));
}

void positive(double x, const std::string& path) {
  finite(x, path);
  if (!(x > 0.0)) fail(path, "must be > 0, got " + shown(x));
}

void non_negative(double x, const std::string& path) {
  finite(x, path);
  if (!(x >= 0.0)) fail(path, "must be >= 0, got " + shown(x));
}

void in_range(double x, double lo, double hi, const std::string& path) {
  if (!(x >= lo && x <= hi)) fail(path, fmt::format("must be in [{}, {}], got {}", lo, hi, shown(x)));
}

void at_least(std::int64_t x, std::int64_t lo, const std::string& path) {
  if (x < lo) fail(path, fmt::format("must be an integer >= {}, got {}", lo, x));
}

template <class E, std::size_t N>
void known(E value, const std::pair<const char*, E> (&table)[N], const std::string& path) {
  std::vector<std::string> names;
  for (const auto& [name, v] : table) {
    if (v == value) return;
    names.emplace_back(name);
  }
  fail(path, fmt::format("must be one of {}, got the enum value {}", fmt::join(names, ", "), static_cast<long long>(value)));
}

template <class Collider>
void check_surface(const Collider& collider, const std::string& path) {
  in_range(collider.restitution, 0.0, 1.0, at(path, "restitution"));
  in_range(collider.friction, 0.0, kMaxFriction, at(path, "friction"));
}

void check_springs_family(const ClothSprings& springs, const std::string& path) {
  non_negative(springs.stiffness, at(path, "stiffness"));
  non_negative(springs.damping, at(path, "damping"));
}

bool has_embedded_error_estimate(Integrator integrator) {
  return integrator == Integrator::Dopri5 || integrator == Integrator::CashKarp;
}

void check_adaptive(const AdaptiveSettings& adaptive, Integrator integrator, const std::string& path) {
  known(adaptive.method, scene_names::kAdaptiveMethods, at(path, "method"));
  if (adaptive.method == AdaptiveMethod::Embedded && !has_embedded_error_estimate(integrator)) {
    fail(at(path, "method"), fmt::format("\"embedded\" needs an integrator with an embedded error estimate (dopri5 or "
                                         "cash_karp), got integrator \"{}\"; use \"step_doubling\" or an embedded "
                                         "integrator",
                                         to_string(integrator)));
  }
  positive(adaptive.tolerance, at(path, "tolerance"));
  positive(adaptive.min_dt, at(path, "min_dt"));
  positive(adaptive.max_dt, at(path, "max_dt"));
  if (adaptive.min_dt > adaptive.max_dt) {
    fail(at(path, "min_dt"), fmt::format("must be <= max_dt ({}), got {}", adaptive.max_dt, adaptive.min_dt));
  }
}

void check_steps(std::int64_t steps, const std::string& path) {
  at_least(steps, 1, path);
  if (steps > kMaxSteps) fail(path, fmt::format("over the limit of {} steps, got {}", kMaxSteps, steps));
}

void check_duration(double duration, double dt, const std::string& path) {
  positive(duration, path);
  const double steps = std::ceil(duration / dt);
  if (!(steps <= static_cast<double>(kMaxSteps))) {
    fail(path, fmt::format("would take {:.3g} steps of dt {}, over the limit of {} steps, got {}", steps, dt, kMaxSteps,
                           shown(duration)));
  }
}

void check_run_length(const TimeSettings& time, const std::string& path, bool required) {
  if (time.adaptive.enabled) {
    // The number of adaptive steps is not known in advance: only a duration makes sense.
    if (time.steps) {
      fail(at(path, "steps"), "cannot be used with adaptive stepping (time.adaptive is given); give time.duration instead");
    }
    if (!time.duration) fail(at(path, "duration"), "required key is missing");
    positive(*time.duration, at(path, "duration"));
    return;
  }
  if (time.steps && time.duration) {
    fail(at(path, "duration"),
         fmt::format("cannot be given together with {}; give exactly one of \"steps\", \"duration\"", at(path, "steps")));
  }
  if (required && !time.steps && !time.duration) fail(path, "needs one of \"steps\", \"duration\", got none");
  if (time.steps) check_steps(*time.steps, at(path, "steps"));
  if (time.duration) check_duration(*time.duration, time.dt, at(path, "duration"));
}

}  // namespace

void check_time(const TimeSettings& time, const std::string& path, bool run_length_required) {
  positive(time.dt, at(path, "dt"));
  known(time.integrator, scene_names::kIntegrators, at(path, "integrator"));
  if (time.adaptive.enabled) check_adaptive(time.adaptive, time.integrator, at(path, "adaptive"));
  check_run_length(time, path, run_length_required);
  at_least(time.output_every, 1, at(path, "output_every"));
  if (time.frame_dt) positive(*time.frame_dt, at(path, "frame_dt"));
  if (!(time.cg_tolerance > 0.0 && time.cg_tolerance < 1.0)) {
    fail(at(path, "cg_tolerance"), "must be > 0 and < 1, got " + shown(time.cg_tolerance));
  }
  at_least(time.cg_max_iterations, 1, at(path, "cg_max_iterations"));
  at_least(time.xpbd_iterations, 1, at(path, "xpbd_iterations"));
  at_least(time.xpbd_substeps, 1, at(path, "xpbd_substeps"));
  at_least(time.vbd_iterations, 1, at(path, "vbd_iterations"));
  if ((time.integrator == Integrator::Xpbd || time.integrator == Integrator::Vbd) && time.adaptive.enabled) {
    fail(at(path, "adaptive"), std::string("integrator \"") + to_string(time.integrator) +
                                   "\" has no error estimate to adapt its step by; remove time.adaptive "
                                   "or use another integrator (dopri5, cash_karp, or any with \"step_doubling\")");
  }
}

void check_group_properties(const ParticleGroup& group, const std::string& path) {
  positive(group.mass, at(path, "mass"));
  non_negative(group.radius, at(path, "radius"));
}

void check_group_points(const ParticleGroup& group, const std::string& path) {
  const std::string positions = at(path, "positions");
  if (group.positions.empty()) fail(positions, "must not be empty (a group needs at least one particle)");
  for (std::size_t i = 0; i < group.positions.size(); ++i) finite(group.positions[i], at(positions, i));
  if (group.velocities.empty()) return;  // all zero
  const std::string velocities = at(path, "velocities");
  if (group.velocities.size() != group.positions.size()) {
    fail(velocities, fmt::format("must have one entry per position ({} positions), got {}", group.positions.size(),
                                 group.velocities.size()));
  }
  for (std::size_t i = 0; i < group.velocities.size(); ++i) finite(group.velocities[i], at(velocities, i));
}

void check_spring(const Spring& spring, const std::string& path, std::int64_t particle_count) {
  for (const auto& [key, id] : {std::pair{"a", spring.a}, std::pair{"b", spring.b}}) {
    if (id < 0 || id >= particle_count) {
      fail(at(path, key), fmt::format("no particle with id {} (the scene declares {} particles)", id, particle_count));
    }
  }
  if (spring.a == spring.b) {
    fail(at(path, "b"), fmt::format("must differ from a (a spring joins two particles), got {}", spring.b));
  }
  non_negative(spring.stiffness, at(path, "stiffness"));
  non_negative(spring.damping, at(path, "damping"));
  if (spring.rest_length) non_negative(*spring.rest_length, at(path, "rest_length"));
}

void check_plane(const Plane& plane, const std::string& path) {
  finite(plane.point, at(path, "point"));
  check_unit(plane.normal, at(path, "normal"));
  check_surface(plane, path);
}

void check_motion(const std::vector<MotionKey>& motion, const std::string& path) {
  if (motion.empty())
    fail(path, "must hold at least one keyframe {\"time\", \"translation\", \"rotation\"} (remove \"motion\" for a "
               "static collider)");
  for (std::size_t i = 0; i < motion.size(); ++i) {
    const std::string key = at(path, i);
    finite(motion[i].time, at(key, "time"));
    finite(motion[i].translation, at(key, "translation"));
    check_unit_quaternion(motion[i].rotation, at(key, "rotation"));
    if (i > 0 && !(motion[i].time > motion[i - 1].time))
      fail(at(key, "time"), fmt::format("must be greater than the previous key's time {} (keys in strictly increasing "
                                        "time), got {}", motion[i - 1].time, shown(motion[i].time)));
  }
}

void check_sphere(const Sphere& sphere, const std::string& path) {
  finite(sphere.center, at(path, "center"));
  positive(sphere.radius, at(path, "radius"));
  check_surface(sphere, path);
  if (!sphere.motion.empty()) check_motion(sphere.motion, at(path, "motion"));
}

void check_box(const Box& box, const std::string& path) {
  finite(box.center, at(path, "center"));
  const std::string half = at(path, "half_extents");
  finite(box.half_extents, half);
  for (double h : box.half_extents)
    if (!(h > 0.0)) fail(half, "must be > 0 in every component, got " + shown(box.half_extents));
  check_surface(box, path);
  check_unit_quaternion(box.rotation, at(path, "rotation"));
  if (!box.motion.empty()) check_motion(box.motion, at(path, "motion"));
}

void check_mesh(const MeshCollider& mesh, const std::string& path) {
  const std::string file = at(path, "file");
  const auto vertex_count = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (double x : mesh.vertices[i])
      if (!std::isfinite(x)) fail(file, fmt::format("\"{}\": vertex {} is not finite", mesh.path, i + 1));
  if (mesh.triangles.empty()) fail(file, fmt::format("\"{}\" has no faces (a mesh collider needs triangles)", mesh.path));
  if (static_cast<std::int64_t>(mesh.triangles.size()) > kMaxMeshTriangles)
    fail(file, fmt::format("\"{}\" has {} triangles, over the limit of {}", mesh.path, mesh.triangles.size(),
                           kMaxMeshTriangles));
  for (const auto& t : mesh.triangles)
    for (auto v : t)
      if (v < 0 || v >= vertex_count)
        fail(file, fmt::format("\"{}\": a face refers to vertex {}, but the file has {}", mesh.path, one_based(v), vertex_count));
  positive(mesh.scale, at(path, "scale"));
  finite(mesh.translation, at(path, "translation"));
  check_unit_quaternion(mesh.rotation, at(path, "rotation"));
  check_surface(mesh, path);
  const std::string thickness = at(path, "thickness");
  finite(mesh.thickness, thickness);
  if (!(mesh.thickness > 0.0))
    fail(thickness, "must be > 0 (the mesh is a shell of this thickness, and a zero-thickness shell has no inside "
                    "for rounding to land in), got " + shown(mesh.thickness));
  if (!mesh.motion.empty()) check_motion(mesh.motion, at(path, "motion"));
}

void check_emitter(const Emitter& emitter, const std::string& path, std::int64_t max_particles) {
  finite(emitter.position, at(path, "position"));
  check_unit(emitter.direction, at(path, "direction"));
  non_negative(emitter.speed, at(path, "speed"));
  in_range(emitter.spread_deg, 0.0, 180.0, at(path, "spread_deg"));
  positive(emitter.rate, at(path, "rate"));
  positive(emitter.lifetime, at(path, "lifetime"));
  at_least(emitter.max_particles, 1, at(path, "max_particles"));
  if (emitter.max_particles > max_particles) {
    fail(at(path, "max_particles"),
         fmt::format("over the limit of {} particles, got {}", max_particles, emitter.max_particles));
  }
  positive(emitter.mass, at(path, "mass"));
  non_negative(emitter.radius, at(path, "radius"));
}

void check_contacts(const ContactSettings& contacts, const std::string& path) {
  known(contacts.broad_phase, scene_names::kBroadPhases, at(path, "broad_phase"));
  if (!contacts.enabled) return;  // the other settings are not used
  known(contacts.model, scene_names::kContactModels, at(path, "model"));
  in_range(contacts.restitution, 0.0, 1.0, at(path, "restitution"));
  non_negative(contacts.friction, at(path, "friction"));
  non_negative(contacts.stiffness, at(path, "stiffness"));
  non_negative(contacts.damping, at(path, "damping"));
  at_least(contacts.iterations, 1, at(path, "iterations"));
  if (contacts.iterations > kMaxContactIterations) {
    fail(at(path, "iterations"), fmt::format("must be <= {}, got {}", kMaxContactIterations, contacts.iterations));
  }
  if (contacts.cell_size) positive(*contacts.cell_size, at(path, "cell_size"));
  non_negative(contacts.skin, at(path, "skin"));
}

void check_cloth_grid(const Cloth& cloth, const std::string& path, std::int64_t room, std::int64_t limit) {
  const std::string grid = at(path, "grid");
  for (const auto& [key, side] : {std::pair{"rows", cloth.rows}, std::pair{"cols", cloth.cols}}) {
    at_least(side, 2, at(grid, key));
    if (side > kMaxClothSide) fail(at(grid, key), fmt::format("must be at most {}, got {}", kMaxClothSide, side));
  }
  if (cloth.rows * cloth.cols > room) {
    fail(grid, fmt::format("{} x {} = {} vertices, over the limit of {} particles in a scene", cloth.rows, cloth.cols,
                           cloth.rows * cloth.cols, limit));
  }
  positive(cloth.spacing, at(grid, "spacing"));
  finite(cloth.origin, at(grid, "origin"));
  check_unit(cloth.u, at(grid, "u"));
  check_unit(cloth.v, at(grid, "v"));
  const Vec3& a = cloth.u;
  const Vec3& b = cloth.v;
  const Vec3 cross{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  if (std::sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]) < 1e-6) {
    fail(at(grid, "v"), "must not be parallel to u (the grid would collapse onto a line), got " + shown(cloth.v));
  }
}

void check_cloth_mesh(const Cloth& cloth, const std::string& path, std::int64_t room, std::int64_t limit) {
  const std::string mesh = at(path, "mesh");
  if (cloth.rows != 0 || cloth.cols != 0) {
    fail(mesh, fmt::format("cannot be given together with {}; give exactly one of \"grid\", \"mesh\"", at(path, "grid")));
  }
  const std::string& name = cloth.mesh_path;
  const auto vertex_count = static_cast<std::int64_t>(cloth.mesh_vertices.size());
  if (vertex_count > room) {
    fail(mesh, fmt::format("\"{}\" has {} vertices, over the limit of {} particles", name, vertex_count, limit));
  }
  for (std::size_t i = 0; i < cloth.mesh_vertices.size(); ++i) {
    for (double x : cloth.mesh_vertices[i])
      if (!std::isfinite(x)) fail(mesh, fmt::format("\"{}\": vertex {} is not finite", name, i + 1));
  }
  for (std::size_t f = 0; f < cloth.mesh_triangles.size(); ++f) {
    const auto& t = cloth.mesh_triangles[f];
    for (auto v : t)
      if (v < 0 || v >= vertex_count)
        fail(mesh, fmt::format("\"{}\": a face refers to vertex {}, but the file has {}", name, one_based(v), vertex_count));
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) fail(mesh, fmt::format("\"{}\": face {} repeats a vertex", name, f + 1));
  }
  if (cloth.mesh_triangles.empty()) fail(mesh, fmt::format("\"{}\" has no faces (a cloth mesh needs triangles)", name));
}

void check_cloth_properties(const Cloth& cloth, const std::string& path) {
  const bool mesh = !cloth.mesh_path.empty();
  positive(cloth.total_mass, at(path, "total_mass"));
  check_springs_family(cloth.structural, at(path, "structural"));
  check_springs_family(cloth.shear, at(path, "shear"));
  check_springs_family(cloth.bend, at(path, "bend"));
  if (mesh && (cloth.shear.stiffness != 0.0 || cloth.shear.damping != 0.0))
    fail(at(path, "shear"), "is for grids only (a mesh has structural springs on its edges and bend springs across them)");
  if (mesh && cloth.bend_diagonal) fail(at(path, "bend"), "\"diagonal\": true is for grids only");
  const std::int64_t count = cloth.vertex_count();
  std::set<std::int64_t> seen;
  for (std::size_t k = 0; k < cloth.pins.size(); ++k) {
    const std::int64_t index = cloth.pins[k];
    const std::string pin = at(at(path, "pins"), k);
    if (index < 0 || index >= count) fail(pin, fmt::format("no vertex {} (the cloth has {} vertices), got {}", index, count, index));
    if (!seen.insert(index).second) fail(pin, fmt::format("vertex {} is pinned twice", index));
  }
  non_negative(cloth.thickness, at(path, "thickness"));
  finite(cloth.wind, at(path, "wind"));
  non_negative(cloth.drag, at(path, "drag"));
  non_negative(cloth.self_collision_thickness, at(at(path, "self_collision"), "thickness"));
  known(cloth.self_collision_model, scene_names::kSelfCollisionModels, at(at(path, "self_collision"), "model"));
}

void check_totals(const Scene& scene, std::int64_t max_particles) {
  if (scene.particles.empty() && scene.emitters.empty() && scene.cloths.empty() && scene.fluids.empty()) {
    fail("particles", "the scene has no particles and no emitters");
  }
  std::int64_t emitted = 0;  // each emitter is <= max_particles and there are <= kMaxEmitters: no overflow
  for (const Emitter& emitter : scene.emitters) emitted += emitter.max_particles;
  std::int64_t declared = scene.declared_particle_count();
  for (const Cloth& cloth : scene.cloths) declared += cloth.vertex_count();  // each <= max_particles (checked before)
  for (const FluidBody& body : scene.fluids) declared += static_cast<std::int64_t>(body.positions.size());
  if (declared + emitted > max_particles) {
    fail("emitters", fmt::format("the scene would hold up to {} particles ({} declared + {} from emitters' "
                                 "max_particles), over the limit of {}",
                                 declared + emitted, declared, emitted, max_particles));
  }
  const auto colliders =
      static_cast<std::int64_t>(scene.planes.size() + scene.spheres.size() + scene.boxes.size() + scene.meshes.size());
  if (colliders > kMaxColliders) {
    fail("spheres", fmt::format("the scene has {} colliders (planes, spheres, boxes and meshes), over the limit of {}", colliders,
                                kMaxColliders));
  }
}

// XPBD's predict step applies gravity and the scene's drag only: forces it would silently
// drop are refused rather than ignored.
// VBD solves for the springs' positions: without springs it is symplectic Euler under
// another name, so such a scene is pointed at that.
void check_integrator_forces(const Scene& scene) {
  const Integrator integrator = scene.time.integrator;
  if (integrator != Integrator::Xpbd && integrator != Integrator::Vbd) return;
  const std::string name = to_string(integrator);
  for (std::size_t i = 0; i < scene.cloths.size(); ++i)
    if (scene.cloths[i].drag > 0.0)
      fail(at(at("cloths", i), "drag"),
           "triangle aerodynamics (cloth drag and wind) are not in time.integrator \"" + name + "\" yet; set the "
           "cloth's drag to 0 or use \"implicit_euler\"");
  if (scene.contacts.enabled && scene.contacts.model == ContactModel::Dem)
    fail("contacts.model", "\"dem\" contact forces are not in time.integrator \"" + name + "\"; use the \"impulse\" "
                           "model (resolved after each step) or another integrator");
  if (integrator == Integrator::Vbd && scene.springs.empty() && scene.cloths.empty())
    fail("time.integrator", "\"vbd\" solves for springs and cloth, and the scene has neither: add \"springs\" or "
                            "\"cloths\", or use \"symplectic_euler\" (what vbd reduces to without them)");
}

void check_drag(double drag, const std::string& path) { non_negative(drag, path); }

void check_name(const std::string& name, const std::string& path) {
  if (name.empty() || name == "." || name == "..") fail(path, fmt::format("must be a non-empty name, got \"{}\"", name));
  for (const char c : name) {
    if (c == '/' || c == '\\' || static_cast<unsigned char>(c) < 0x20) {
      fail(path, fmt::format("must not contain path separators or control characters, got \"{}\"", name));
    }
  }
}

Vec3 normalised(const Vec3& direction, const std::string& path) {
  finite(direction, path);
  const double length = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
  // Also refuses vectors so short (1e-200) that squaring underflows.
  if (!(length > 0.0) || !std::isfinite(length)) fail(path, "must be a non-zero vector, got " + shown(direction));
  return {direction[0] / length, direction[1] / length, direction[2] / length};
}

void check_unit(const Vec3& direction, const std::string& path) {
  normalised(direction, path);  // finite and non-zero
  const double length = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] + direction[2] * direction[2]);
  if (!(std::fabs(length - 1.0) <= kUnitTolerance)) {
    fail(path, fmt::format("must be a unit vector, got {} of length {:.6g}: divide it by its length (a scene file's "
                           "directions are scaled so on reading)",
                           shown(direction), length));
  }
}

std::array<double, 4> normalised_quaternion(const std::array<double, 4>& q, const std::string& path) {
  for (double x : q)
    if (!std::isfinite(x)) fail(path, fmt::format("must be 4 finite numbers [w, x, y, z], got [{}, {}, {}, {}]", q[0], q[1], q[2], q[3]));
  const double length = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(length > 0.0) || !std::isfinite(length))
    fail(path, fmt::format("must be a non-zero quaternion [w, x, y, z] (the identity is [1, 0, 0, 0]), got [{}, {}, {}, {}]",
                           q[0], q[1], q[2], q[3]));
  return {q[0] / length, q[1] / length, q[2] / length, q[3] / length};
}

void check_unit_quaternion(const std::array<double, 4>& q, const std::string& path) {
  normalised_quaternion(q, path);  // finite and non-zero
  const double length = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(std::fabs(length - 1.0) <= kUnitTolerance)) {
    fail(path, fmt::format("must be a unit quaternion, got [{}, {}, {}, {}] of length {:.6g}: divide it by its length "
                           "(a scene file's rotations are scaled so on reading)",
                           q[0], q[1], q[2], q[3], length));
  }
}

}  // namespace drape::scene_rules
