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
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "drape/scene.hpp"

namespace drape {

using Real4 = std::array<double, 4>;

// Opaque device array of Real4, owned by the backend that made it.
class DeviceVector {
 public:
  virtual ~DeviceVector() = default;
  virtual std::int64_t size() const = 0;  // number of Real4 entries
};

// One spring end as seen from a vertex: the per-vertex gather list (CSR).
struct SpringLink {
  std::int32_t other = 0;  // slot of the other end
  double rest_length = 0.0;
  double stiffness = 0.0;
  double damping = 0.0;
};

// Everything static a backend needs, resolved to slots.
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
};

// A particle to (re)initialise in a slot from emitter `emitter`'s `index`-th emission.
struct SpawnRecord {
  std::int32_t slot = 0;
  std::int32_t emitter = 0;
  std::uint64_t index = 0;
};

// Result of the instability scan: the first offending slot, or -1.
struct InstabilityReport {
  std::int64_t slot = -1;
  bool non_finite = false;  // else: too far from the initial bounding box
};

class Backend {
 public:
  virtual ~Backend() = default;

  virtual std::string name() const = 0;    // "cpu" | "opencl" | "cuda"
  virtual std::string device() const = 0;  // human-readable device name
  virtual Precision precision() const = 0;

  // Uploads the static description. Called once before anything else.
  virtual void initialize(const SystemDesc& desc) = 0;

  // Waits until all queued device work is done (for stage timings). Default: nothing
  // to wait for.
  virtual void synchronize() {}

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

  // In place on a state vector, for live unpinned slots: v += h_kick · a, then
  // x += h_drift · v (the new v), with a the velocities part of `deriv` (a derivative()
  // result). Symplectic Euler is (h, h); velocity Verlet's half kicks are (h/2, h), (h/2, 0).
  virtual void kick_drift(DeviceVector& state, const DeviceVector& deriv, double h_kick, double h_drift) = 0;

  // ---- physics ---------------------------------------------------------------------
  // deriv = d(state)/dt: positions part = v, velocities part = a(x, v) (gravity, drag,
  // springs). Zero for pinned and dead slots. deriv.w is unspecified.
  virtual void derivative(const DeviceVector& state, DeviceVector& deriv) = 0;

  // Resolves collider crossings of each live particle moving from `before` to `after`
  // over one step of length dt, by backtracking to the time of impact (planes, static
  // spheres; restitution, Coulomb friction). Updates `after` in place.
  virtual void collide(const DeviceVector& before, DeviceVector& after, double dt) = 0;

  // Initialise spawned slots from their emitter (counter-based random direction) and
  // mark killed slots dead.
  virtual void spawn(DeviceVector& state, const std::vector<SpawnRecord>& records) = 0;
  virtual void kill(DeviceVector& state, const std::vector<std::int32_t>& slots) = 0;

  // First live slot with a non-finite value, or farther than `limit` from `center`.
  virtual InstabilityReport find_unstable(const DeviceVector& state, const Vec3& center,
                                          double limit) = 0;

  // ---- implicit Euler (Baraff–Witkin), on velocity-sized vectors (N entries) -------
  // A = M − h ∂f/∂v − h² K̃, with K̃ the spring stiffness Jacobian whose indefinite part
  // is dropped for compressed springs (SPD); rows of pinned and dead slots act as the
  // identity (filtered CG). out = A · in.
  virtual void implicit_matvec(const DeviceVector& state, double h, const DeviceVector& in,
                               DeviceVector& out) = 0;
  // rhs = h (f(x, v) + h K̃ v), zero on pinned and dead slots.
  virtual void implicit_rhs(const DeviceVector& state, double h, DeviceVector& rhs) = 0;
  // out = (diagonal 3×3 blocks of A)^-1 · in (block-Jacobi preconditioner); zero on
  // pinned and dead slots.
  virtual void implicit_precondition(const DeviceVector& state, double h, const DeviceVector& in,
                                     DeviceVector& out) = 0;
  // v += dv; x += h v (the new v), for live unpinned slots.
  virtual void implicit_update(DeviceVector& state, const DeviceVector& dv, double h) = 0;
};

}  // namespace drape
