// The Backend interface: what a device (cpu reference, OpenCL, CUDA) must provide.
//
// A backend holds particle state on its device as arrays of 4-wide vectors. A "state
// vector" holds 2N entries: positions in [0, N) and velocities in [N, 2N), where N is
// the slot capacity (declared particles plus every emitter's max_particles).
//   position.w = inverse mass (0: pinned: never moves)
//   velocity.w = 1 for a live slot, 0 for a dead or not yet used one (it never moves,
//                and counts for nothing)
// Integrators and CG are written once in host/src/integrators on top of the vector
// operations below; a backend only supplies the data-parallel pieces. Every operation
// must be bitwise reproducible run to run (fixed reduction order).
//
// Host-side values are always double; a float32 backend converts at the boundary.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "drape/error.hpp"
#include "drape/scene.hpp"

namespace drape {

using Real4 = std::array<double, 4>;

// Opaque device array of Real4, owned by the backend that made it.
class DeviceVector {
 public:
  virtual ~DeviceVector() = default;
  virtual std::int64_t size() const = 0;  // number of Real4 entries

  // A number no vector's contents have had before, renewed by the backend whenever it
  // hands out writable access: a cache derived from the contents (the implicit Euler
  // blocks) is valid while the stamp it was built from is unchanged.
  std::uint64_t stamp() const { return stamp_; }
  void renew_stamp() { stamp_ = next_stamp(); }

 private:
  static std::uint64_t next_stamp() {
    static std::atomic<std::uint64_t> counter{0};
    return ++counter;
  }
  std::uint64_t stamp_ = next_stamp();
};

// One spring end as seen from a vertex: the per-vertex gather list (CSR).
struct SpringLink {
  std::int32_t other = 0;  // slot of the other end
  double rest_length = 0.0;
  double stiffness = 0.0;
  double damping = 0.0;
};

// A surface triangle (cloth) for aerodynamics: vertex slots, the air's velocity and the
// drag coefficient. Force on the triangle f = −drag · area · ((v_rel·n̂) n̂) with
// v_rel = (mean vertex velocity) − wind and n̂ its unit normal; a third to each vertex.
struct SurfaceTriangle {
  std::array<std::int32_t, 3> v{0, 0, 0};
  Vec3 wind{0, 0, 0};
  double drag = 0.0;
};

// Device features beyond the foundation's (see Backend::supports).
inline constexpr const char* kFeatureBoxes = "boxes";                  // SystemDesc::boxes in collide()
inline constexpr const char* kFeatureTriangleAero = "triangle_aero";  // SystemDesc::triangles in derivative()
                                                                       // and implicit_rhs()
inline constexpr const char* kFeatureClothSelfCollision = "cloth_self_collision";  // resolve_self_collisions()
inline constexpr const char* kFeatureClothTriangleCollision =
    "cloth_triangle_collision";  // resolve_cloth_triangle_collisions()
inline constexpr const char* kFeatureMeshes = "meshes";  // SystemDesc::meshes in collide()
// Spheres, boxes or meshes with a motion of two keys or more (set_collider_time()).
inline constexpr const char* kFeatureMovingColliders = "moving_colliders";
inline constexpr const char* kFeatureOrientedBoxes = "oriented_boxes";  // Box::rotation not the identity

// A triangle-mesh collider (docs/meshes.md): a two-sided shell of `thickness`; a
// particle of radius r touches it at distance r + thickness / 2 from the nearest
// triangle. Triangles in world space at the placement; with a motion (two keys or more)
// the body at time t is origin + T(t) + R(t) · (x − origin) for each placed point x.
struct CollisionMesh {
  std::vector<std::array<Vec3, 3>> triangles;
  double restitution = 0.0;
  double friction = 0.0;
  double thickness = 0.0;
  Vec3 origin{0, 0, 0};            // the point the motion turns about (the mesh's translation)
  std::vector<MotionKey> motion;   // empty: static
};

inline constexpr const char* kFeatureFluids = "fluids";                            // SystemDesc::fluid, solve_fluid()

// SPH fluid (feature "fluids", docs/fluids.md): the fluid particles are the slots
// [begin, end) (declared particles; fluid scenes have no sphere contacts, so slot = id and
// slots never move). Every fluid particle has mass particle_mass; the support radius of
// the kernel is support_radius (2 · spacing).
struct FluidDesc {
  std::int64_t begin = 0, end = 0;
  double rest_density = 1000.0;   // kg/m³
  double particle_mass = 0.0;     // rest_density · spacing³
  double support_radius = 0.0;    // m
  std::vector<double> viscosity;  // XSPH coefficient per fluid slot (end − begin entries)
  double max_density_error = 1e-3;  // pbf, dfsph (both of its solves)
  std::int64_t max_iterations = 100;  // pbf, dfsph (each of its solves)
  FluidModel model = FluidModel::Pbf;
  SphKernel kernel = SphKernel::Cubic;
  double spacing = 0.0;         // m: the particles' rest spacing (support_radius / 2)
  double speed_of_sound = 0.0;  // m/s, wcsph (resolved: > 0)
  bool hydrostatic_walls = false;  // the walls' pressure gains the depth term (WallPressure::Hydrostatic)
  std::int64_t count() const { return end - begin; }
};

// What one density projection did: corrections run, and the relative density errors
// max(ρ/ρ0 − 1, 0) (average over the fluid particles, and their largest) at its end.
struct FluidReport {
  std::int64_t iterations = 0;
  double average_error = 0.0;
  double max_error = 0.0;
};

// Sphere–sphere contacts and their broad phase (issue 3), resolved for the device.
//
// Slots are laid out [spring/cloth particles][free declared particles][emitter slots].
// Contacts act only between live slots of the "sortable range" [sortable_begin, capacity)
// (the particles in no spring); only that range is ever reordered (grid_reorder), so CSR
// lists that hold slot indices stay valid. Slots below sortable_begin take no part in
// sphere–sphere contacts, except the cloth range [cloth_begin, cloth_end) (cloth against
// free particles, below).
//
// Cell coordinates of a position x (both grids): q = floor((x − grid_origin) / cell_size)
// per axis, computed in the backend's precision, clamped to [−2^30, 2^30] as a 32-bit
// integer (a non-finite coordinate gives 0). Clamping only ever merges cells, so two
// particles closer than cell_size always get coordinates that differ by at most 1 per axis:
// the 27 cells around a particle's cell hold every sphere it can touch.
//   Grid:       q clamped further into [0, grid_dims[a]); key = qx + dx (qy + dy qz),
//               key_count = dx·dy·dz (the host caps it near max(8·slots, 2^16) by growing
//               cell_size).
//   HashedGrid: blocks of 8×8×8 cells: b = q >> 3 (arithmetic: floor(q / 8)), l = q & 7,
//               key = ((h << 9) | lx | ly << 3 | lz << 6) & (hash_table_size − 1) with
//               h = (ubx·73856093) ^ (uby·19349663) ^ (ubz·83492791) in uint32 arithmetic,
//               ub = (uint32)b, so the cells of a block are neighbours in key (and, after
//               the reorder, slot) order; key_count = hash_table_size (a power
//               of two, next_pow2(2 · keyed slots): the sortable ones, and with the scene's
//               contacts.cloth every slot, since cloth vertices share the table).
//               Distinct cells may share a key: the
//               distance test sorts them out, and a key visited twice among a particle's 27
//               neighbour cells is visited once.
//   BruteForce: no keys; contact ops test all pairs (the O(N²) oracle).
// Dead slots (velocity.w == 0) get the sentinel key key_count: after a sort they sit at
// the end of the sortable range, in no cell.
// The law (model, coefficients, Jacobi sweeps per resolve_contacts(), broad phase) is the
// scene's ContactLaw as given; the rest is the grid the pipeline resolved.
struct ContactDesc : ContactLaw {
  bool enabled = false;    // false: no grid or contact op is ever called
  double cell_size = 1.0;  // > 0 and >= the largest diameter
  Vec3 grid_origin{0, 0, 0};
  std::array<std::int64_t, 3> grid_dims{1, 1, 1};  // Grid only
  std::int64_t hash_table_size = 1;                // HashedGrid only
  std::int64_t sortable_begin = 0;
  // Cloth against free particles: the cloth vertex slots [cloth_begin, cloth_end) (spring
  // ends, below sortable_begin, never reordered; empty: none) collide with the live slots
  // of the sortable range by the same model, with contact radius half the vertex's
  // radius (half the cloth's thickness; cell_size must be >= the largest ri + rj). They
  // do not collide with one another here (that is self-collision). Found through a
  // second grid over the cloth vertices in the same key space (same cell size, origin
  // and keys), built by the same four broad-phase ops: grid_keys computes their keys and
  // cell coordinates (per cloth vertex k: cloth_cells[k], its build-time cell), grid_sort
  // sorts (key, vertex index) pairs stably, grid_cells finds the cloth cells' sorted
  // ranges; grid_reorder leaves cloth slots alone. Contacts (ContactDesc formulas, slots
  // as they are, the lower slot is always the cloth vertex's):
  //   cloth vertex a gathers over the particles in the particle cells of the 27 around
  //     its build-time cell (ascending slot), particle a over the cloth vertices in the
  //     cloth cells of the 27 around its own (ascending key, then ascending vertex);
  //     brute force: every slot of the other side, ascending;
  //   dem: derivative() adds w_a F_a to slot a's acceleration, implicit_rhs() h F_a, after
  //     the rest of its sum (F: the DEM formula below; each pair's force on the cloth
  //     vertex is exactly minus the one on the particle);
  //   impulse: the sweep's counts a and c of a slot include both kinds of contacts; the
  //     cloth-particle corrections are added after the particle-particle ones;
  //   count_contacts: counts (and lists) cloth-particle pairs too.
  std::int64_t cloth_begin = 0, cloth_end = 0;
  std::int64_t cloth_count() const { return cloth_end - cloth_begin; }
  std::int64_t key_count() const {
    return broad_phase == BroadPhase::Grid ? grid_dims[0] * grid_dims[1] * grid_dims[2] : hash_table_size;
  }
};

// Everything static a backend needs, resolved to slots.
// One answer of Backend::mesh_query.
struct MeshQueryHit {
  std::int32_t triangle = -1;
  double value = 0.0;
};

// Feature "cloth_triangle_collision": the surface triangles (as slots) of every cloth whose
// self_collision model is "triangles"; they all collide with one another. Per triangle the
// thickness of its cloth; a pair's thickness is the mean of its two primitives'.
struct ClothTriangleCollisionDesc {
  std::vector<std::array<std::int32_t, 3>> triangles;
  std::vector<double> thickness;  // size triangles.size(), > 0
  std::int32_t ccd_passes = 8;    // impulse passes before the impact zones take over
  bool empty() const { return triangles.empty(); }
};

struct SystemDesc {
  Precision precision = Precision::Float64;
  std::int64_t capacity = 0;  // N slots
  Vec3 gravity{0, -9.81, 0};
  double drag = 0.0;
  std::vector<double> radius;  // per slot (emitted slots get theirs at spawn)
  // CSR over slots: links of slot i are link_offsets[i] .. link_offsets[i+1].
  std::vector<std::int64_t> link_offsets;  // size capacity + 1
  std::vector<SpringLink> links;
  std::vector<Plane> planes;
  std::vector<Sphere> spheres;
  std::vector<Emitter> emitters;
  ContactDesc contacts;
  // Particle id of each slot at the start (−1: unused emitter slot). The backend keeps a
  // per-slot id array on the device from it: spawn() sets a record's id, kill() and
  // kill_ids() set −1, grid_reorder() permutes it with the state; download_ids() reads it.
  std::vector<std::int64_t> slot_id;  // size capacity
  std::vector<Box> boxes;  // feature "boxes"
  std::vector<CollisionMesh> meshes;  // feature "meshes"
  // Feature "triangle_aero": triangles with drag > 0, and per slot the triangles it is a
  // vertex of (CSR: triangle_offsets[i] .. triangle_offsets[i+1] into vertex_triangles;
  // both empty when there are no triangles), so each vertex gathers its share: no atomics.
  std::vector<SurfaceTriangle> triangles;
  std::vector<std::int64_t> triangle_offsets;  // size capacity + 1, or empty
  std::vector<std::int32_t> vertex_triangles;
  // Feature "cloth_self_collision" (resolve_self_collisions): the cloth vertex slots that
  // repel one another (ascending; they are spring ends, so they never move slots), and
  // per such vertex k the slots it must not repel, ascending (CSR: self_exclusion_offsets[k]
  // .. [k+1] into self_exclusions; symmetric: j excludes i iff i excludes j). All empty:
  // no self-collision. The pair distance is the mean of the two vertices' radii (the
  // cloths' thickness); self_collision_iterations Jacobi sweeps per call.
  std::vector<std::int32_t> self_slots;
  std::vector<std::int64_t> self_exclusion_offsets;  // size self_slots.size() + 1, or empty
  std::vector<std::int32_t> self_exclusions;
  std::int32_t self_collision_iterations = 4;
  ClothTriangleCollisionDesc cloth_triangles;  // feature "cloth_triangle_collision"
  FluidDesc fluid;  // feature "fluids"; count() == 0: none
};

// A particle to (re)initialise in a slot from emitter `emitter`'s `index`-th emission.
struct SpawnRecord {
  std::int32_t slot = 0;
  std::int32_t emitter = 0;
  std::uint64_t index = 0;
  std::int64_t id = -1;  // particle id the slot takes (the device's per-slot id array)
};

// Result of the instability scan: the first offending slot, or -1.
struct InstabilityReport {
  std::int64_t slot = -1;
  bool non_finite = false;  // else: too far from the initial bounding box
};

// Conjugate gradients' loop (Backend::cg_start / cg_iterate / cg_outcome): its scalars at
// the start, and where it stands. CgStop's values are the kernels' DR_CG_* (dr_cg.h).
struct CgLoop {
  double rz = 0.0;      // r · z at the start (r = b − A x0, z = P⁻¹ r, p = z)
  double b_norm = 0.0;  // |b| > 0
  double tolerance = 0.0;
  std::int64_t max_iterations = 0;
};
enum class CgStop {
  Running = 0,
  Converged = 1,             // |r| ≤ tolerance · |b|
  MaxIterations = 2,
  NonPositiveCurvature = 3,  // p · Ap ≤ 0 (finite): A is not positive definite here
  NonFiniteCurvature = 4,
  NonFiniteResidual = 5,
};
struct CgOutcome {
  std::int64_t iterations = 0;
  double r_norm = 0.0;  // |r| after the last iteration (|b| before the first)
  CgStop stop = CgStop::Running;
};
// Where a loop stands at cg_start: no iteration, |r| = |b|, stopped if it may run none.
// |b| = 0 (x = 0 solves it; so does an empty system, whose device loop would otherwise
// have no kernel to set a stop and leave its caller waiting) is converged at once.
inline CgOutcome cg_start_outcome(const CgLoop& loop) {
  CgOutcome out;
  out.r_norm = loop.b_norm;
  if (!(loop.b_norm > 0.0))
    out.stop = CgStop::Converged;
  else if (loop.max_iterations <= 0)
    out.stop = CgStop::MaxIterations;
  return out;
}

class Backend {
 public:
  virtual ~Backend() = default;

  virtual std::string name() const = 0;    // "cpu" | "opencl" | "cuda"
  virtual std::string device() const = 0;  // human-readable device name
  virtual Precision precision() const = 0;

  // Whether this backend implements a device feature. The foundation's features
  // (foundation_features(): every backend has them) default to true, anything newer to
  // false until the backend says otherwise; the pipeline refuses a scene that needs a
  // feature its backend lacks (Error BadInput) before initialize().
  static const std::vector<std::string>& foundation_features() {
    static const std::vector<std::string> features = {"gravity", "drag",     "springs",        "planes",
                                                      "spheres", "emitters", "implicit_euler", "adaptive"};
    return features;
  }
  virtual bool supports(const std::string& feature) const {
    for (const auto& f : foundation_features())
      if (f == feature) return true;
    return false;
  }

  // Uploads the static description. Called once before anything else.
  virtual void initialize(const SystemDesc& desc) = 0;

  // Waits until all queued device work is done (for stage timings). Default: nothing
  // to wait for.
  virtual void synchronize() {}

  // Device timestamps, so that stage timing need not wait for the device after every
  // stage (a host round trip per stage was most of a small CUDA step). record_mark(i)
  // puts timestamp i into the device's work queue, behind everything queued so far,
  // reusing slot i; mark_seconds(a, b) is the device time from mark a to mark b and is
  // only asked after synchronize(). A backend whose calls return with their work done
  // (cpu) or that has no cheap timestamps answers false and the caller falls back to
  // synchronize() plus the host clock. Neither call throws: a failed mark reads as 0 s.
  virtual bool record_mark(std::size_t /*index*/) noexcept { return false; }
  virtual double mark_seconds(std::size_t /*from*/, std::size_t /*to*/) noexcept { return 0.0; }

  // ---- storage -------------------------------------------------------------------
  virtual std::unique_ptr<DeviceVector> allocate(std::int64_t size) = 0;
  virtual void upload(DeviceVector& dst, const std::vector<Real4>& src) = 0;
  virtual void download(const DeviceVector& src, std::vector<Real4>& dst) = 0;
  virtual void copy(DeviceVector& dst, const DeviceVector& src) = 0;

  // ---- vector operations (over all entries; `.w` handling as stated) ---------------
  // out.xyz = base.xyz + sum_k coef[k] * terms[k].xyz;  out.w = base.w.
  // `out` may alias `base` or a term. At most 8 terms.
  virtual void combine(DeviceVector& out, const DeviceVector& base, const std::vector<double>& coef,
                       const std::vector<const DeviceVector*>& terms) = 0;
  // sum over entries of a.xyz · b.xyz, in a fixed order.
  virtual double dot(const DeviceVector& a, const DeviceVector& b) = 0;
  // max over entries and xyz components of |err| / (1 + max(|y0|, |y1|)) (live slots).
  virtual double scaled_max_error(const DeviceVector& err, const DeviceVector& y0,
                                  const DeviceVector& y1) = 0;
  // {max |x_s − x0_s|, max |v_s|} over the live slots s (velocity w != 0) of a state
  // (2n entries: positions, then velocities), with x0 the positions of `reference`, a
  // state of the same size in the same slot order. Non-finite values count as +infinity.
  // The pipeline's broad-phase rebuild test (contacts.skin).
  virtual std::array<double, 2> max_motion(const DeviceVector& state, const DeviceVector& reference) = 0;

  // In place on a state vector, for live unpinned slots: v += h_kick · a, then
  // x += h_drift · v (the new v), with a the velocities part of `deriv` (a derivative()
  // result). Symplectic Euler is (h, h); velocity Verlet's half kicks are (h/2, h), (h/2, 0).
  virtual void kick_drift(DeviceVector& state, const DeviceVector& deriv, double h_kick, double h_drift) = 0;

  // ---- physics ---------------------------------------------------------------------
  // deriv = d(state)/dt: positions part = v, velocities part = a(x, v) (gravity, drag,
  // springs, triangle aerodynamics with feature "triangle_aero"). Zero for pinned and
  // dead slots. deriv.w is unspecified.
  virtual void derivative(const DeviceVector& state, DeviceVector& deriv) = 0;

  // Resolves collider crossings of each live particle moving from `before` to `after`
  // over one step of length dt, by backtracking to the time of impact (planes, spheres,
  // boxes with feature "boxes", triangle meshes with "meshes", moving and turned ones
  // with "moving_colliders" / "oriented_boxes"; restitution, Coulomb friction). Updates
  // `after` in place.
  virtual void collide(const DeviceVector& before, DeviceVector& after, double dt) = 0;

  // The time at the start of the steps collide() is called for next: moving colliders
  // (feature "moving_colliders") take their poses over [t, t + dt] from it. The pipeline
  // sets it before each (sub)step; a backend without the feature ignores it.
  virtual void set_collider_time(double t) { (void)t; }

  // The tree walks collide() makes against mesh `mesh` (feature "meshes"; the static
  // meshes in SystemDesc order, then the moving ones in their body frame), for the tests
  // and the bench: per point, the nearest triangle within `radius` (value: its distance);
  // with `segments`, per pair of points (x0, x1), the first contact of the segment at
  // `radius` (value: s in [0, 1]). Triangle -1: none; ties to the lowest input index.
  virtual std::vector<MeshQueryHit> mesh_query(int mesh, const std::vector<Vec3>& points, double radius,
                                               bool segments);

  // Initialise spawned slots from their emitter (counter-based random direction) and
  // mark killed slots dead.
  virtual void spawn(DeviceVector& state, const std::vector<SpawnRecord>& records) = 0;
  virtual void kill(DeviceVector& state, const std::vector<std::int32_t>& slots) = 0;

  // First live slot with a non-finite value, or farther than `limit` from `center`.
  virtual InstabilityReport find_unstable(const DeviceVector& state, const Vec3& center,
                                          double limit) = 0;
  // The same check without a host round trip: queue_unstable_check() queues it and
  // take_unstable_check() returns its report (waiting for the device if need be). When
  // defers_unstable_checks(), the pipeline takes a step's report during the next step,
  // after queueing that step's work, so that the device never idles while the host
  // waits. One check is queued at a time. Default: find_unstable, synchronously.
  virtual bool defers_unstable_checks() const { return false; }
  virtual void queue_unstable_check(const DeviceVector& state, const Vec3& center, double limit) {
    queued_report_ = find_unstable(state, center, limit);
  }
  virtual InstabilityReport take_unstable_check() { return queued_report_; }
  // The pipeline's per-step measures, announced once: a backend may have its fused
  // symplectic steps measure the state they write for max_motion(u1, *reference)
  // (nullptr: no motion) and queue_unstable_check(u1, center, limit), which then need not
  // read it again. The results are the same either way. `reference` must outlive the
  // backend's later steps. Default: ignored.
  virtual void measure_steps(const DeviceVector* /*reference*/, const Vec3& /*center*/, double /*limit*/) {}

  // ---- implicit Euler (Baraff–Witkin), on velocity-sized vectors (N entries) -------
  // A = M − h ∂f/∂v − h² K̃, with K̃ the spring stiffness Jacobian whose indefinite part
  // is dropped for compressed springs (SPD); rows of pinned and dead slots act as the
  // identity (filtered CG). out = A · in.
  virtual void implicit_matvec(const DeviceVector& state, double h, const DeviceVector& in,
                               DeviceVector& out) = 0;
  // rhs = h (f(x, v) + h K̃ v), zero on pinned and dead slots. f includes the triangle
  // aerodynamics (explicit: the matrix does not, docs/numerics.md correction 7).
  virtual void implicit_rhs(const DeviceVector& state, double h, DeviceVector& rhs) = 0;
  // out = (diagonal 3×3 blocks of A)^-1 · in (block-Jacobi preconditioner); zero on
  // pinned and dead slots.
  virtual void implicit_precondition(const DeviceVector& state, double h, const DeviceVector& in,
                                     DeviceVector& out) = 0;
  // v += dv; x += h v (the new v), for live unpinned slots.
  virtual void implicit_update(DeviceVector& state, const DeviceVector& dv, double h) = 0;

  // ---- XPBD (integrators/xpbd_step.cpp; formulas: kernels/common/dr_xpbd.h) ---------
  // u1 = u0 with, for live unpinned slots, v += h (g − drag v), then x += h v (the new v);
  // fixed slots copied. u1 must not alias u0.
  virtual void xpbd_predict(const DeviceVector& u0, DeviceVector& u1, double h) = 0;
  // One Jacobi sweep over the springs' distance constraints: positions read from `from`,
  // written to `to` (velocities copied from `from`); `prev` holds the positions at the
  // start of the (sub)step (the damping term). `lambda` holds one entry (.x) per link end
  // (SystemDesc::links order); `first` treats it as zero. `to` must alias neither.
  virtual void xpbd_sweep(const DeviceVector& prev, const DeviceVector& from, DeviceVector& to,
                          DeviceVector& lambda, double h, bool first) = 0;
  // v = (x − x_prev) / h for live unpinned slots, in place.
  virtual void xpbd_velocity(const DeviceVector& prev, DeviceVector& state, double h) = 0;

  // ---- VBD (integrators/vbd_step.cpp; formulas: kernels/common/dr_vbd.h) ------------
  // One Gauss–Seidel iteration of vertex block descent, in place on `state`'s positions:
  // the vertex colours (a greedy colouring of the spring graph in slot order, made at
  // initialize) in turn, each live unpinned slot of a colour taking one damped Newton
  // step of its 3x3 block of the incremental potential
  //   E(x) = sum m/(2h^2) |x - y|^2 + sum springs k/2 (|xi - xj| - L0)^2 (+ damping),
  // y the positions of `target`, `start` the positions at the step's start. Slots of
  // one colour share no spring, so they run in parallel. `state` must alias neither.
  virtual void vbd_sweep(const DeviceVector& start, const DeviceVector& target, DeviceVector& state, double h) = 0;
  // Colours of the slot colouring (1 where there are no springs).
  virtual std::int64_t vbd_colours() const = 0;
  // Force evaluations (derivative, the symplectic steps, implicit_rhs) since initialize()
  // that read a DEM neighbour list instead of scanning the 27 cells: a diagnostic for
  // tests and benchmarks (the device backends; the cpu backend's list answers 0 here).
  virtual std::int64_t listed_force_passes() const { return 0; }

  // ---- fused steps: each equals the composition of the ops above that its default ----
  // runs, bit for bit; a device backend overrides them with one pass over memory where
  // the composition makes several (kernels/cuda/PERFORMANCE.md). Defaults in backend.cpp.
  //
  // One symplectic Euler step: u1 = u0 with v += h a(u0), then x += h v (the new v) —
  // derivative(u0, work), copy(u1, u0), kick_drift(u1, work, h, h). `work` is a state-sized
  // scratch that only the default uses.
  virtual void symplectic_euler_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h);
  // The same step followed by the colliders over it: symplectic_euler_step, then
  // collide(u0, u1, h). u1 must not alias u0 (collide needs the state before the step).
  virtual void symplectic_euler_collide_step(const DeviceVector& u0, DeviceVector& u1, DeviceVector& work, double h);
  // Conjugate gradients' product and curvature: out = A · p (implicit_matvec); returns
  // p · out (dot).
  virtual double implicit_matvec_dot(const DeviceVector& state, double h, const DeviceVector& p, DeviceVector& out);
  // Conjugate gradients' update: x += alpha p; r −= alpha ap; z = P⁻¹ r
  // (implicit_precondition); returns {r · r, r · z}.
  virtual std::array<double, 2> implicit_cg_advance(const DeviceVector& state, double h, double alpha,
                                                    DeviceVector& x, DeviceVector& r, DeviceVector& z,
                                                    const DeviceVector& p, const DeviceVector& ap);

  // Conjugate gradients' loop for implicit Euler (integrators/conjugate_gradient.cpp), after
  // its start (x = x0, r = b − A x0, z = P⁻¹ r, p = z): cg_start sets the loop's scalars;
  // cg_iterate queues `count` iterations, each
  //   pap = implicit_matvec_dot(p → ap); stop NonFiniteCurvature if pap is not finite,
  //   NonPositiveCurvature if pap ≤ 0; α = rz / pap; {rr, rz'} = implicit_cg_advance(α);
  //   |r| = √rr, one more iteration; stop NonFiniteResidual if |r| is not finite,
  //   Converged if |r| ≤ tolerance · |b|; β = rz' / rz, rz = rz'; stop MaxIterations
  //   once max_iterations are done; else p = z + β p (combine),
  // where an iteration after a stop does nothing; cg_outcome says where the loop stands
  // (it waits for the device). The defaults run the iterations at once, with the scalars
  // on the host (a read-back per reduction); a device backend keeps them on the device,
  // so that the host waits only in cg_outcome — the same arithmetic in the same order,
  // so the same bits (tests/test_fused_ops.cpp).
  virtual void cg_start(const CgLoop& loop);
  virtual void cg_iterate(const DeviceVector& state, double h, DeviceVector& x, DeviceVector& r, DeviceVector& z,
                          DeviceVector& p, DeviceVector& ap, std::int64_t count);
  virtual CgOutcome cg_outcome() { return cg_host_; }

  // ---- particle ids (per slot, on the device) ---------------------------------------
  // ids[s] = id of slot s, or −1 (unused or dead). Size capacity. The pipeline reads it
  // only after slots were reordered (contacts on); without contacts it mirrors ids itself.
  virtual void download_ids(std::vector<std::int64_t>& ids) = 0;
  // Marks dead every live slot whose id is in `sorted_ids` (ascending): velocity = 0,
  // velocity.w = 0, id = −1. For when only ids are known (slots reordered).
  virtual void kill_ids(DeviceVector& state, const std::vector<std::int64_t>& sorted_ids) = 0;

  // ---- broad phase: uniform grid by sorted cell keys (desc.contacts, see ContactDesc) --
  // Only called when desc.contacts.enabled. Four ops, so that each can be timed; the
  // pipeline runs broad_phase() = all four in order once per step on the accepted state.
  // With BroadPhase::BruteForce all four do nothing (no sort, no reorder). Let b =
  // sortable_begin, m = capacity − b.
  //
  // grid_keys: for k in [0, m): key[k] = cell key of slot b+k's position (the sentinel
  //   key_count for a dead slot), index[k] = k, and cell[k] = its cell coordinates q
  //   (before the Grid clamp to dims is fine either way: they are only used to name the
  //   27 neighbour cells, whose keys are computed exactly as the particle's own).
  virtual void grid_keys(const DeviceVector& state) = 0;
  // grid_sort: sorts the (key, index) pairs by key, stably (equal keys keep ascending
  //   index), so the result is a pure function of the keys: radix / counting sort over
  //   only the bits key_count needs.
  virtual void grid_sort() = 0;
  // grid_cells: in one pass over the sorted keys, for each key c in [0, key_count):
  //   cell c = sorted positions [start[c], end[c]) (start = end = 0 when empty). The
  //   sentinel (dead slots) has no cell.
  virtual void grid_cells() = 0;
  // grid_reorder: permutes slots [b, capacity) of `state` (positions [0, N) and velocities
  //   [N, 2N)), the per-slot radius, id and cell coordinates into sorted order: slot b+k
  //   receives what was at slot b + index[k]. Afterwards cells are slot ranges
  //   (b + start[c], b + end[c]), live slots are [b, b + live) and dead ones follow, and
  //   the slot order stays so until the next broad_phase() (DESIGN: sorted order is the
  //   master copy). Other DeviceVectors are not permuted: the caller treats them as stale.
  virtual void grid_reorder(DeviceVector& state) = 0;
  virtual void broad_phase(DeviceVector& state) {
    grid_keys(state);
    grid_sort();
    grid_cells();
    grid_reorder(state);
  }

  // ---- sphere–sphere contacts -------------------------------------------------------
  // (Cloth-particle pairs join every op below: ContactDesc::cloth_begin.)
  // A contact is a pair of live slots i != j of the sortable range with |xi − xj| < ri + rj
  // (strict; compared as squared distance < (ri + rj)², positions of the given state).
  // Candidates of i are the slots in the cells whose keys are those of the 27 cells around
  // i's build-time cell (each distinct key once) — or all slots with BruteForce. Positions
  // may have moved since the last broad_phase() (stage states of a step): pairs are still
  // found exactly while no particle has moved more than (cell_size − ri − rj)/2 since, and
  // always symmetrically (i finds j iff j finds i), so forces stay equal and opposite.
  //
  // count_contacts: the number of contacts (each pair once). When `id_pairs` is not null
  //   it receives them as particle ids {lower, higher}, sorted ascending.
  virtual std::int64_t count_contacts(const DeviceVector& state,
                                      std::vector<std::array<std::int64_t, 2>>* id_pairs) = 0;
  // resolve_contacts (model impulse; the pipeline calls it after each step, after the
  //   broad phase): `iterations` Jacobi sweeps. A sweep reads the state as it was at its
  //   start and writes the new one (no atomics: each slot gathers over its contacts in
  //   ascending slot order, so the result is independent of thread order). Per contact
  //   (i, j), with n = (xj − xi)/|xj − xi| (coincident centres: n = ±(1, 0, 0), pointing
  //   from the lower slot to the higher), w = inverse masses (0: pinned; pairs with
  //   wi + wj = 0 are skipped), u = vi − vj, un = <u, n>:
  //     a = number of approaching contacts (un > 0) of a slot, c = number of contacts of
  //     a slot, both at the sweep start; sv = 1 / max(ai, aj), sp = 1 / max(ci, cj) (the
  //     symmetric average: momentum is conserved exactly, and a slot's total correction
  //     is a convex combination of single-pair ones: nothing explodes; counting only
  //     approaching contacts for impulses lets a chain pass momentum on undiluted);
  //     if un > 0 (approaching): jn = (1 + e) un / (wi + wj)  (docs/numerics.md, correction 1),
  //           ut = u − un n, jt = min(friction · jn, |ut| / (wi + wj)) (Coulomb, sticking
  //           at most), vi −= sv wi (jn n + jt ut/|ut|), vj += sv wj (jn n + jt ut/|ut|);
  //     overlap p = ri + rj − |xi − xj|: xi −= sp p wi/(wi + wj) n, xj += sp p wj/(wi + wj) n.
  //   Convergence: an isolated pair is resolved exactly in one sweep (restitution kept);
  //   a chain passes momentum one contact per sweep or step (Newton's cradle works with
  //   small gaps); in dense piles simultaneous contacts share each correction, so sweeps
  //   converge towards non-penetration and non-approach but restitution is not kept there
  //   (piles behave more inelastically than e says) and overlaps shrink geometrically
  //   rather than vanish; more iterations help, the order never matters.
  //   Pinned slots and pairs of two pinned slots do not move.
  virtual void resolve_contacts(DeviceVector& state) = 0;

  // ---- cloth self-collision (feature "cloth_self_collision") -------------------------
  // Called after each step (after the contacts) when desc.self_slots is not empty. Pairs
  // (i, j) of self_slots, i != j, j not in i's exclusions, with |xi − xj| < d = (ri + rj)/2
  // (strict, squared distance), found through a uniform hashed grid over the self slots
  // only (cell size ≥ the largest d; 27 neighbour cells; its constants:
  // backends/self_collision_grid.hpp, the same on every backend), rebuilt at every sweep.
  // self_collision_iterations Jacobi sweeps; a sweep reads the state as it was at its
  // start and each vertex gathers over its pairs (deterministic, no atomics). Per pair,
  // n = (xj − xi)/|xj − xi| (coincident: ±(1, 0, 0), from the lower slot to the higher),
  // w = inverse masses (pairs with wi + wj = 0 skipped), un = <vi − vj, n>, a / c = the
  // numbers of approaching / all pairs of a vertex at the sweep start, sv = 1/max(ai, aj),
  // sp = 1/max(ci, cj):
  //   if un > 0: vi −= sv wi un/(wi + wj) n, vj += sv wj un/(wi + wj) n   (inelastic: the
  //              approaching normal velocity is removed, no friction);
  //   p = d − |xi − xj|: xi −= sp p wi/(wi + wj) n, xj += sp p wj/(wi + wj) n.
  // Momentum is conserved (symmetric factors); pinned vertices do not move.
  virtual void resolve_self_collisions(DeviceVector& /*state*/) {
    throw Error(ExitCode::BadInput, "backend " + name() + " does not support cloth_self_collision yet");
  }
  // ---- cloth triangle collision (feature "cloth_triangle_collision") ---------------
  // Called after each step of size dt (after resolve_self_collisions) when
  // desc.cloth_triangles is not empty: the vertex–triangle and edge–edge proximity and
  // continuous collision passes of docs/cloth_collision.md over the step's path x0 -> x,
  // x0 the positions the previous call or restart_cloth_paths left (neither yet: x − dt v).
  // Impulses change a vertex's velocity by Δv and its position by
  // dt Δv; they conserve momentum; pinned vertices do not move.
  // The state's positions are where the cloth vertices are now, not where a step took
  // them (a start, a resume, a host's move): the next call sweeps from them. Without it
  // the first call after initialize() sweeps from x − dt v.
  virtual void restart_cloth_paths(const DeviceVector& /*state*/) {}
  virtual void resolve_cloth_triangle_collisions(DeviceVector& /*state*/, double /*dt*/) {
    throw Error(ExitCode::BadInput, "backend " + name() +
                                        " does not support cloth_triangle_collision yet; use --backend cpu");
  }
  // ---- SPH fluid (feature "fluids", SystemDesc::fluid) ------------------------------
  // Called after each step (first of the after-step stages) with the step's dt; the
  // integrator has moved the fluid particles to their predicted positions p (gravity and
  // the other forces, the colliders). Position-based fluids (Macklin & Müller 2013), the
  // kernel W of support h = support_radius, m = particle_mass, ρ0 = rest_density:
  //   neighbours of i: the fluid slots j (i included) with |p_i − p_j| < h at the
  //     projection's start (a uniform grid of cell size h), kept for all iterations;
  //   per iteration: ρ_i = Σ_j m W(p_i − p_j); C_i = max(ρ_i/ρ0 − 1, 0) (unilateral: a
  //     particle short of neighbours, at the free surface or a wall, is not pulled in);
  //     stop when the average C over the fluid is <= max_density_error or after
  //     max_iterations corrections; else λ_i = −C_i / (Σ_k |∇_k C_i|² + ε),
  //     Δp_i = (m/ρ0) Σ_{j≠i} (λ_i + λ_j) ∇W(p_i − p_j) (Jacobi: all λ from the same p),
  //     p += Δp, then every fluid particle is pushed out of the planes, spheres and boxes
  //     (inflated by its radius) along the surface normal;
  //   velocities: v += (p_end − p_start)/dt, then XSPH viscosity
  //     v_i += c_i Σ_{j≠i} (m/ρ_j)(v_j − v_i) W(p_i − p_j) (ρ from the final positions,
  //     Jacobi over the velocities before it).
  // model wcsph (weakly compressible SPH, explicit): one pass at the predicted p, same
  //   neighbours and ρ_i (the planes' share included); Tait pressure
  //   P_i = max(B((ρ_i/ρ0)^7 − 1), 0), B = ρ0 c²/7, c = speed_of_sound;
  //   a_i = −Σ_{j≠i} m (P_i/ρ_i² + P_j/ρ_j²) ∇W(p_i − p_j) + 2 (P_i/ρ_i²) ρ0 slope n (the
  //   nearest plane as boundary particles of mirrored pressure); v += dt a, p += dt² a,
  //   push out of the colliders, then v += (p_pushed − p)/dt and XSPH as above
  //   (iterations reported as 1, errors from the ρ of that pass).
  // model dfsph (divergence-free SPH, Bender & Koschier 2015/2017): same neighbours (at
  //   the predicted p, kept all step), ρ_i and the diagonal D_i = Σ_k |∇_k C_i|² + ε of
  //   PBF's λ (the nearest plane's share in ∇_i C_i), and PBF's symmetric shift
  //   S_i(λ) = (m/ρ0) Σ_{j≠i} (λ_i + λ_j) ∇W_ij − λ_i slope n, here on velocities:
  //   rate_i(u) = (m/ρ0) Σ_{j≠i} (u_i − u_j)·∇W_ij − slope n·u_i ((1/ρ0) Dρ_i/Dt);
  //   constant density on dv (from 0): e_i = max(ρ_i/ρ0 − 1 + dt rate_i(dv), 0); stop
  //     when the average e is <= max_density_error or after max_iterations (counted over
  //     the whole step); else λ_i = −e_i / (dt D_i), dv += S(λ) (Jacobi); then p += dt dv,
  //     v += dv, every particle pushed out of the colliders with v += (p_pushed − p)/dt;
  //     ρ_i, D_i again at the new p; while their average error max(ρ_i/ρ0 − 1, 0) is above
  //     max_density_error (and iterations remain), again from dv = 0 at the new p (errors
  //     reported from this last measured ρ);
  //   divergence-free on v: r_i = max(rate_i(v), 0) where ρ_i > ρ0, else 0; warm start
  //     v += S(λ_prev / 2), λ_prev last step's summed λ (none: 0); stop when the average
  //     r_i is <= max_density_error per second or after max_iterations; else λ_i = −r_i / D_i,
  //     v += S(λ); then XSPH on v as above. Iterations reported: both solves' together.
  // hydrostatic_walls (fluid.wall_pressure "hydrostatic"): the nearest plane's boundary
  //   particles also carry the depth below the particle, P_b − P_i = ρ0 g·(x_b − x_i),
  //   whose force is h_i = −(moment g_n n + share g_t) (g_n, g_t gravity along n and along
  //   the plane; plane_boundary.hpp): wcsph adds h_i to a_i; pbf moves p_i += dt² h_i once,
  //   before the first iteration; dfsph does that and v_i += dt h_i, before its solves.
  // kernel: cubic spline or Wendland C2, both of support h (docs/fluids.md).
  // Non-fluid slots are untouched. Returns the iterations and the final errors.
  virtual FluidReport solve_fluid(DeviceVector& /*state*/, double /*dt*/) {
    throw Error(ExitCode::BadInput, "backend " + name() + " does not support fluids yet; use --backend cpu");
  }
  // At the state's positions as they are: each fluid particle's density ρ_i (the nearest
  // plane's share included) and its number of neighbours, as solve_fluid's first pass
  // finds them (nothing moves). For the tests that compare backends and brute force.
  virtual void fluid_densities(const DeviceVector& /*state*/, std::vector<double>& /*density*/,
                               std::vector<std::int64_t>& /*neighbours*/) {
    throw Error(ExitCode::BadInput, "backend " + name() + " does not support fluids yet; use --backend cpu");
  }

  // Model dem (no separate op): derivative() and implicit_rhs() add, for each live
  // unpinned slot i of the sortable range, the sum over its contacts j (ascending slot
  // order) of the force on i, with n = (xj − xi)/d, overlap p = ri + rj − d,
  // u = vj − vi (relative velocity of j seen from i), un = <u, n> (< 0 approaching):
  //   fn = max(0, stiffness · p − damping · un)            (spring–dashpot, repulsive only)
  //   ut = u − un n;  ft = min(damping · |ut|, friction · fn) along ut/|ut| (0 when ut = 0)
  //   F_i = −fn n + ft ut/|ut|                            (F_j = −F_i exactly)
  // and a_i += w_i F_i. Coincident centres (d = 0) give no force. Contacts stay explicit
  // in implicit Euler (docs/numerics.md, correction 7): the matrix does not include them.

 private:
  InstabilityReport queued_report_;  // the default queue/take_unstable_check
  CgLoop cg_loop_;                   // the default CG loop: its scalars (rz as it evolves)
  CgOutcome cg_host_;
};

}  // namespace drape
