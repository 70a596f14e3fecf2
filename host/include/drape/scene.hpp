// Scene description: what a simulation contains, independent of how it is stored on a
// device. Filled by the JSON parser (drape/scene_io.hpp) or built in code by a host
// program. All quantities are SI. Particle groups are already expanded to explicit
// point lists (lattice and file sources are resolved by the parser).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "drape/export.h"

namespace drape {

using Vec3 = std::array<double, 3>;

enum class BackendKind { Auto, Cpu, OpenCL, Cuda };
enum class Precision { Float32, Float64 };
enum class Integrator {
  ExplicitEuler,
  SymplecticEuler,  // velocity first: v += h a(x, v); x += h v
  Verlet,           // velocity Verlet (kick-drift-kick)
  Rk4,
  Dopri5,           // Dormand–Prince 5(4), FSAL
  CashKarp,         // Cash–Karp 5(4) (the table the lecture notes misname Dormand–Prince)
  ImplicitEuler,    // linearised backward Euler (Baraff–Witkin), solved by CG
  Xpbd,             // extended position-based dynamics on the springs (Macklin et al. 2016)
  Vbd,              // vertex block descent on the springs (Chen et al. 2024)
};
enum class AdaptiveMethod { Embedded, StepDoubling };
// Cloth self-collision models (scene key cloth[].self_collision.model).
enum class SelfCollisionModel {
  Spheres,    // vertex–vertex repulsion within the vertex thickness: cheap, edges can pass
  Triangles,  // vertex–triangle and edge–edge repulsion plus continuous collision detection
};
// Sphere–sphere contact models and broad phases (scene key "contacts").
enum class ContactModel { Impulse, Dem };
enum class BroadPhase { HashedGrid, Grid, BruteForce };
// Fluids (scene keys "fluids" and "fluid", docs/fluids.md).
enum class FluidModel { Pbf, Wcsph, Dfsph };
enum class SphKernel { Cubic, Wendland };
// The pressure the plane walls' boundary particles carry (docs/fluids.md, "Boundaries").
enum class WallPressure { Mirror, Hydrostatic };

struct AdaptiveSettings {
  bool enabled = false;
  AdaptiveMethod method = AdaptiveMethod::Embedded;
  double tolerance = 1e-6;
  double min_dt = 1e-9;
  double max_dt = 1e300;  // default: unbounded (clamped to frame spacing anyway)
};

struct TimeSettings {
  double dt = 0.0;                   // required; with adaptive on: the first step
  std::optional<std::int64_t> steps;  // exactly one of steps / duration
  std::optional<double> duration;
  std::int64_t output_every = 1;      // steps between frames (fixed stepping)
  std::optional<double> frame_dt;     // seconds between frames (replaces output_every)
  Integrator integrator = Integrator::SymplecticEuler;
  AdaptiveSettings adaptive;
  // Implicit Euler's conjugate-gradient solve.
  double cg_tolerance = 1e-8;         // relative residual
  std::int64_t cg_max_iterations = 500;
  bool cg_warm_start = true;          // start each solve from the last step's Δv
  // XPBD: Jacobi sweeps over the spring constraints per substep, and substeps per step.
  std::int64_t xpbd_iterations = 10;
  std::int64_t xpbd_substeps = 1;
  // VBD: Gauss–Seidel iterations (every vertex colour once) per step.
  std::int64_t vbd_iterations = 10;
};

struct ParticleGroup {
  std::vector<Vec3> positions;
  std::vector<Vec3> velocities;  // empty: all zero; else one per position
  double mass = 0.0;             // per particle, > 0
  double radius = 0.0;           // >= 0
  bool pinned = false;
};

struct Spring {
  std::int64_t a = 0, b = 0;  // particle ids
  double stiffness = 0.0;     // N/m
  double damping = 0.0;       // N·s/m along the spring
  std::optional<double> rest_length;  // default: initial distance
};

struct Plane {
  Vec3 point{0, 0, 0};
  Vec3 normal{0, 1, 0};  // unit length: the parser normalises, drape::validate checks
  double restitution = 0.0;
  double friction = 0.0;
};

// One key of a collider's keyframed motion (scene key "motion", docs/meshes.md): at
// `time` the body is displaced by `translation` and turned by `rotation` about its own
// origin (a sphere's or box's centre, a mesh's translation). Between keys translation is
// interpolated linearly and rotation by slerp; before the first key and after the last
// the pose is held. A motion of one key is a fixed pose (a static collider).
struct MotionKey {
  double time = 0.0;                           // s; strictly increasing along a motion
  Vec3 translation{0, 0, 0};                   // m
  std::array<double, 4> rotation{1, 0, 0, 0};  // unit quaternion (w, x, y, z)
};

struct Sphere {
  Vec3 center{0, 0, 0};
  double radius = 1.0;
  double restitution = 0.0;
  double friction = 0.0;
  std::vector<MotionKey> motion;  // empty: static
};

// A solid box: an obstacle for particles and cloth (backtracking to the time of impact
// against the box inflated by the particle's radius). Axis-aligned unless `rotation`
// turns it about its centre.
struct Box {
  Vec3 center{0, 0, 0};
  Vec3 half_extents{0.5, 0.5, 0.5};  // > 0
  double restitution = 0.0;
  double friction = 0.0;
  std::array<double, 4> rotation{1, 0, 0, 0};  // unit quaternion (w, x, y, z)
  std::vector<MotionKey> motion;               // empty: static
};

// A triangle mesh as a collider (scene key "meshes"), static or keyframed: a shell of `thickness`
// around its triangles, two-sided. A particle of radius r touches it when its centre is
// r + thickness/2 from the nearest triangle; impacts are found along the step's segment
// (continuous collision detection), so nothing passes through at any speed. World
// position of a file vertex x: translation + R(rotation) · (scale · x).
struct MeshCollider {
  std::string path;                                  // as written in the scene (for messages)
  std::vector<Vec3> vertices;                        // as read from the OBJ file (model space)
  std::vector<std::array<std::int64_t, 3>> triangles;  // 0-based indices into vertices
  double scale = 1.0;                                // > 0, uniform
  Vec3 translation{0, 0, 0};                         // m
  std::array<double, 4> rotation{1, 0, 0, 0};        // unit quaternion (w, x, y, z): the parser
                                                     // normalises, drape::validate checks
  double restitution = 0.0;                          // [0, 1]
  double friction = 0.3;                             // Coulomb coefficient, [0, 10]
  double thickness = 0.002;                          // m, > 0: the shell's full thickness
  std::vector<MotionKey> motion;                     // empty: static; about `translation`
};

// Spring parameters of one family of cloth springs (N/m, N·s/m); stiffness 0: none.
struct ClothSprings {
  double stiffness = 0.0;
  double damping = 0.0;
};

// A cloth: a grid or an OBJ mesh of vertices joined by springs. It is expanded into
// particles (ids after the declared particles, cloth by cloth, in vertex order: row-major
// r · cols + c for a grid) and springs before the system is built (pipeline/cloth_builder).
inline constexpr double kTriangleThicknessFraction = 0.25;  // of the spacing: a crease keeps its neighbours out

struct Cloth {
  // Grid: vertex (r, c) at origin + c·spacing·u + r·spacing·v.
  std::int64_t rows = 0, cols = 0;  // >= 2 each (grid); 0 for a mesh
  double spacing = 0.0;
  Vec3 origin{0, 0, 0}, u{1, 0, 0}, v{0, 0, 1};
  // Mesh (instead of the grid): vertices and triangles as read from the OBJ file.
  std::string mesh_path;                             // as written in the scene (for messages)
  std::vector<Vec3> mesh_vertices;                   // filled by the parser
  std::vector<std::array<std::int64_t, 3>> mesh_triangles;
  double total_mass = 0.0;  // kg, spread evenly over the vertices
  ClothSprings structural, shear, bend;
  bool bend_diagonal = false;  // also bend springs two apart along the diagonals (grid)
  std::vector<std::int64_t> pins;  // vertex indices (row-major for a grid)
  double thickness = 0.0;          // collision radius of each vertex, m
  Vec3 wind{0, 0, 0};              // m/s, the air's velocity
  double drag = 0.0;               // aerodynamic coefficient on triangles, kg/(m²·s)
  // Self-collision (and against the other cloths with the same model); off by default so
  // that existing scenes keep their results. Spheres: vertex–vertex within `thickness`.
  // Triangles: vertex–triangle and edge–edge (docs/cloth_collision.md) within
  // self_collision_thickness, 0 meaning kTriangleThicknessFraction × the spacing (a mesh:
  // its mean edge length).
  bool self_collision = false;
  SelfCollisionModel self_collision_model = SelfCollisionModel::Spheres;
  double self_collision_thickness = 0.0;  // m, >= 0 (triangles model only)

  std::int64_t vertex_count() const {
    return mesh_path.empty() ? rows * cols : static_cast<std::int64_t>(mesh_vertices.size());
  }
};

struct Emitter {
  Vec3 position{0, 0, 0};
  Vec3 direction{0, 1, 0};  // unit length: the parser normalises, drape::validate checks
  double speed = 0.0;
  double spread_deg = 0.0;  // half-angle of the emission cone
  double rate = 0.0;        // particles per second
  double lifetime = 1.0;    // seconds
  std::int64_t max_particles = 0;  // live particles at most
  double mass = 0.0;
  double radius = 0.0;
  std::uint64_t seed = 0;
};

// "contacts": sphere–sphere collisions between particles that are in no spring.
//   impulse: after each step, hard spheres: restitution impulse along the normal
//            (docs/numerics.md, correction 1) with Coulomb friction, overlaps pushed apart by inverse mass,
//            `iterations` Jacobi sweeps;
//   dem:     a spring–dashpot force k·overlap − c·v_n plus viscous friction capped by
//            Coulomb (friction · normal force), inside every force evaluation.
// broad_phase: hashed_grid (default: any world size), grid (bounded by the initial
// bounding box; particles outside are clamped into its border cells), brute_force (the
// O(N²) oracle). cell_size: default the largest particle diameter (+0.1%) plus the skin.
// skin (m, default 0): with skin > 0 the grid is rebuilt only when some particle has moved
// far enough since the last build that a pair could be missed (Verlet-list style: the
// cells are larger than the largest diameter by at least the skin, and a rebuild comes
// once a particle has moved half that margin, counting the next step's reach 2·dt·|v|);
// skin 0 rebuilds every step.
//
// ContactLaw is the part the backends run as given; the scene's grid choices (cell_size,
// skin, cloth) are resolved by the pipeline into the backends' own description.
struct ContactLaw {
  ContactModel model = ContactModel::Impulse;
  double restitution = 0.9;     // [0, 1]
  double friction = 0.1;        // Coulomb coefficient, >= 0
  double stiffness = 1e4;       // dem, N/m
  double damping = 10.0;        // dem, N·s/m (normal dashpot and tangential viscous friction)
  std::int64_t iterations = 4;  // impulse: sweeps per step, >= 1
  BroadPhase broad_phase = BroadPhase::HashedGrid;
  // dem with a skin: keep a Verlet neighbour list between grid builds (same contacts,
  // same sums; false scans the 27 cells in every force evaluation).
  bool neighbour_list = true;
};

struct ContactSettings : ContactLaw {
  bool enabled = false;             // the scene has a "contacts" section
  std::optional<double> cell_size;  // > 0; at least the largest diameter + skin
  double skin = 0.0;                // >= 0, m
  // Cloth vertices (contact radius: half the thickness) collide with the free particles
  // by the same model; only matters when the scene has cloth.
  bool cloth = true;
};

// A body of SPH fluid: particles on a cubic lattice of `spacing` filling a block (the
// parser expands "block" into positions at the cell centres) or at given positions.
// Each particle's mass is rest_density · spacing³; its radius (for colliders) spacing / 2.
// Every body of a scene shares spacing and rest_density (one fluid phase).
struct FluidBody {
  std::vector<Vec3> positions;
  Vec3 velocity{0, 0, 0};       // m/s, every particle's initial velocity
  double spacing = 0.0;         // m, > 0
  double rest_density = 1000.0; // kg/m³, > 0
  double viscosity = 0.01;      // XSPH coefficient, dimensionless, in [0, 1]
  double surface_tension = 0.0; // not supported yet: must be 0
};

// "fluid": how every fluid body is solved. PBF (Macklin & Müller 2013) projects the
// positions after each step until the average relative density error is at most
// max_density_error or max_iterations corrections have run; DFSPH (Bender & Koschier
// 2015) solves for a divergence-free velocity field and then for constant density, the
// latter to the same max_density_error / max_iterations; WCSPH applies the pressure
// force of a stiff equation of state once a step (docs/fluids.md).
struct FluidSettings {
  FluidModel model = FluidModel::Pbf;
  SphKernel kernel = SphKernel::Cubic;
  double max_density_error = 0.001;  // relative, in (0, 1); pbf and dfsph
  std::int64_t max_iterations = 100; // >= 1; pbf and dfsph (each of dfsph's two solves)
  // WCSPH (explicit, Tait equation of state): the speed of sound c fixes the stiffness
  // B = ρ0 c² / 7; 0 picks 10 · √(2 |g| H), H the fluids' initial height along gravity.
  double speed_of_sound = 0.0;       // m/s, >= 0; wcsph only
  // Mirror: each wall particle carries the fluid particle's own pressure. Hydrostatic:
  // that plus the depth below it, P_b = P_i + ρ0 g·(x_b − x_i) (Adami et al. 2012).
  WallPressure wall_pressure = WallPressure::Mirror;
};

struct Scene {
  std::string name;
  BackendKind backend = BackendKind::Auto;
  Precision precision = Precision::Float64;
  TimeSettings time;
  Vec3 gravity{0, -9.81, 0};
  double drag = 0.0;  // 1/s: acceleration -drag * v
  std::vector<ParticleGroup> particles;
  std::vector<Spring> springs;
  std::vector<Plane> planes;
  std::vector<Sphere> spheres;
  std::vector<Box> boxes;
  std::vector<MeshCollider> meshes;
  std::vector<Emitter> emitters;
  ContactSettings contacts;
  std::vector<Cloth> cloths;  // expanded into particles and springs by the pipeline
  std::vector<FluidBody> fluids;  // expanded into particles by the pipeline (after the cloths)
  FluidSettings fluid;

  // Number of declared (non-emitted) particles.
  std::int64_t declared_particle_count() const {
    std::int64_t n = 0;
    for (const auto& g : particles) n += static_cast<std::int64_t>(g.positions.size());
    return n;
  }
  bool has_colliders() const { return !planes.empty() || !spheres.empty() || !boxes.empty() || !meshes.empty(); }
};

// Hard limits: a scene over these is refused before anything is allocated.
inline constexpr std::int64_t kMaxParticles = 200'000'000;
inline constexpr std::int64_t kMaxSprings = 1'000'000'000;
inline constexpr std::int64_t kMaxColliders = 4096;
inline constexpr std::int64_t kMaxEmitters = 1024;
inline constexpr std::int64_t kMaxMeshTriangles = 100'000'000;  // per mesh
inline constexpr std::int64_t kMaxSteps = 1'000'000'000'000;

DRAPE_API const char* to_string(BackendKind);
DRAPE_API const char* to_string(Precision);
DRAPE_API const char* to_string(Integrator);
DRAPE_API const char* to_string(AdaptiveMethod);
DRAPE_API const char* to_string(ContactModel);
DRAPE_API const char* to_string(BroadPhase);
DRAPE_API const char* to_string(FluidModel);
DRAPE_API const char* to_string(SphKernel);

}  // namespace drape
