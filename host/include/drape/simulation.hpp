// drape's C++ API: build a Scene (from JSON or in code), create a Simulation on a
// backend, step it, read the particles back in id order.
//
//   drape::Simulation sim(drape::load_scene_file("scene.json"));
//   while (!sim.done()) { sim.advance(); if (sim.frame_due()) use(sim.particles()); }
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "drape/error.hpp"
#include "drape/scene.hpp"

namespace drape {

struct RunOptions {
  std::optional<BackendKind> backend;    // overrides scene.backend
  std::optional<Precision> precision;    // overrides scene.precision
  std::optional<std::int64_t> steps;     // overrides time.steps / time.duration (fixed
                                         // stepping); caps the step count when adaptive
  // Stop with UnstableError at the first non-finite or runaway particle. Sweeps that
  // include unstable members on purpose (stability measurements) turn it off.
  bool stop_when_unstable = true;
};

// Live particles in ascending id order.
struct ParticleSnapshot {
  std::vector<std::int64_t> ids;
  std::vector<Vec3> positions;
  std::vector<Vec3> velocities;
  std::vector<double> radii;
  // Cloth surfaces: triangles as triples of indices into the arrays above.
  std::vector<std::array<std::int64_t, 3>> triangles;
};

struct SimulationStats {
  std::int64_t step = 0;
  double time = 0.0;
  double dt = 0.0;  // the last step taken (the first step before any)
  double kinetic_energy = 0.0;
  double potential_energy = 0.0;  // gravity + springs
  Vec3 momentum{0, 0, 0};
  double max_speed = 0.0;
  std::int64_t particles = 0;            // alive
  // Sphere–sphere contacts (pairs with |xi − xj| < ri + rj) found by the broad phase in
  // the last step before this frame, before any projection (0 without "contacts").
  std::int64_t contacts = 0;
  // Grid builds of the broad phase since the last stats() call (0 without "contacts");
  // one a step unless contacts.skin > 0.
  std::int64_t broad_phase_builds = 0;
  std::int64_t force_evaluations = 0;    // cumulative
  std::int64_t rejected_steps = 0;       // cumulative: adaptive trial steps rejected (retried)
  std::vector<std::pair<std::string, double>> stage_seconds;  // since the last stats() call
  std::int64_t cg_iterations = 0;        // since the last stats() call (implicit Euler)
  double cg_residual = 0.0;              // largest final relative residual since then
  std::int64_t cg_failures = 0;          // solves since then that stopped at cg_max_iterations
                                         // above cg_tolerance
  // Fluid scenes (docs/fluids.md), over the steps since the last stats() call: the
  // relative density error max(ρ/ρ0 − 1, 0) after each step's projection, averaged over
  // the fluid particles and then over those steps, and the largest of any particle; the
  // projection's iterations in all.
  double density_error_average = 0.0;
  double density_error_max = 0.0;
  std::int64_t pressure_iterations = 0;
};

class DRAPE_API Simulation {
 public:
  explicit Simulation(const Scene& scene, const RunOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  std::string backend_name() const;
  std::string device() const;
  Precision precision() const;
  const Scene& scene() const;
  // The stages this scene runs, in order, with what each does ("integrate: rk4 ...").
  std::vector<std::string> stage_list() const;

  bool done() const;       // the run has reached its last step
  void advance();          // one accepted step; throws UnstableError (exit 3)
  bool frame_due() const;  // the last step ended on a frame (or is the final state)
  std::int64_t step_index() const;
  double time() const;

  ParticleSnapshot particles() const;
  SimulationStats stats();  // also restarts the per-frame stage timers and CG counters

  // ---- a host program steering the run (call between advance() calls) -------------
  // All of these speak in particle ids, whatever order the backend keeps internally;
  // `ids` may come in any order, each id at most once, and must name live particles.
  // A bad id, a length mismatch or a non-finite value throws Error(BadInput) and
  // changes nothing.
  //
  // Overwrite positions (a pinned particle may be moved: an animated pin; it still never
  // moves by itself) or velocities (a pinned particle's velocity stays zero).
  void set_positions(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& positions);
  void set_velocities(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& velocities);
  // Both at once, for a caller that overwrites some particles every step (a coupling;
  // the MPI halo refresh, docs/mpi.md): one upload, and with contacts.skin > 0 the kept
  // grid is rebuilt only where the new states have moved past half the skin, as after
  // a step, rather than every call. The same checks; the same result as the two calls.
  void set_states(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& positions,
                  const std::vector<Vec3>& velocities);

  // External forces in newtons, one per id, replacing all earlier ones; they stay
  // constant until the next call (an empty call removes them). Particles not listed get
  // none; a listed emitted particle's force ends when it dies. A force that changes
  // every step (a coupling to another solver) is simply set before each advance().
  //
  // How they act: as velocity kicks, F/m · h/2 before each step and h/2 after it
  // (Strang splitting), not as a term inside the backends' force evaluation. That is
  // second-order accurate with every integrator and exact with velocity Verlet when the
  // scene's own forces do not depend on velocity (a constant force then moves a
  // particle exactly like gravity). It costs two vector operations per step on the
  // device; without external forces nothing changes.
  void set_external_forces(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& forces);

  // ---- checkpoints (drape run --checkpoint-every / --resume) ----------------------
  // The whole run state between advance() calls as an opaque byte string: the state
  // vector in the backend's slot order, the per-slot ids and host tables, the adaptive
  // step proposal, the stepper's cached derivative (FSAL / verlet), the emission
  // schedule, the step/frame counters, time and the force-evaluation and CG counters.
  // restore_state() on a Simulation freshly built from the same scene and options
  // continues the run so that it produces the same bytes as the uninterrupted one (same
  // backend and build). With contacts the slots are saved in the broad phase's order
  // (with the emitted particles' emitters and, where one is kept, the grid's build
  // positions) and the grid is rebuilt from them on restore. External forces are saved
  // by id, and restore_state() replaces those set before with the saved ones.
  std::string save_state() const;
  void restore_state(const std::string& bytes);  // throws Error(BadInput) on a mismatch

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace drape
