// Simulation::Impl, shared by simulation.cpp (the pipeline) and
// simulation_checkpoint.cpp (save_state / restore_state). Private to the library.
//
// The parts, each with its own state and checkpoint fields: TimeControl (step sizes,
// frame landing, the adaptive controller), SlotMap (which particle is in which slot),
// GridSchedule (when the contacts' grid is rebuilt), EmissionSchedule, ExternalForces
// and the Stepper. Impl holds the device state and runs the scene's StagePlan.
#pragma once

#include "drape/simulation.hpp"

#include <algorithm>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "backends/registry.hpp"
#include "integrators/stepper.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/emission_schedule.hpp"
#include "pipeline/fluid_builder.hpp"
#include "pipeline/external_forces.hpp"
#include "pipeline/grid_schedule.hpp"
#include "pipeline/slot_map.hpp"
#include "pipeline/stage_plan.hpp"
#include "pipeline/stage_timer.hpp"
#include "pipeline/system_builder.hpp"
#include "pipeline/time_control.hpp"

namespace drape {

// Hidden, although Simulation is exported: a nested class takes the visibility of the
// class around it, and none of this is libdrape's API.
struct __attribute__((visibility("hidden"))) Simulation::Impl {
  Impl(const Scene& s, const RunOptions& opts);

  void advance();

  // ---- contacts: slots reordered by the broad phase ---------------------------------
  // Builds the grid (the backend sorts the slots into cell order).
  void run_broad_phase();
  // After a stage that moved particles once the grid was checked (self-collision): the
  // check again, where the next step's forces look pairs up in the grid (dem). The
  // impulse model reads the grid only in the next step's broad-phase stage, which checks
  // the whole motion since the build (the projection's included) before it counts.
  void recheck_grid_after_moves();
  void slots_changed();
  void sync_slots() { slots.sync(*backend); }

  // ---- the instability check ----------------------------------------------------------
  // Before anything reads or changes the state between steps (frames, a library user's
  // reads and writes, checkpoints): the check of the state it sees.
  void settle_queued_check() {
    if (check_queued) take_queued_check(false);
  }
  void discard_queued_check() {
    if (check_queued) backend->take_unstable_check();
    check_queued = false;
  }
  void take_queued_check(bool one_step_late);

  std::vector<Real4> download_state() const {
    std::vector<Real4> host;
    backend->download(*state, host);
    return host;
  }

  ClothSurfaces cloth;   // first: the scene's initializer fills it
  FluidParticles fluid;  // likewise
  Scene scene;          // the cloths expanded into particles and springs
  std::unique_ptr<Backend> backend;
  SystemLayout layout;
  std::int64_t n = 0;  // slots
  std::unique_ptr<DeviceVector> state, next, error, half, scratch;
  std::unique_ptr<Stepper> stepper;
  TimeControl time;
  SlotMap slots;
  std::unique_ptr<GridSchedule> grid;            // contacts only
  std::unique_ptr<EmissionSchedule> emission;    // emitters only
  std::unique_ptr<ExternalForces> external;      // set_external_forces; null until first used
  StepCounters counters;
  std::int64_t cg_iterations_reported = 0;
  std::int64_t cg_failures_reported = 0;
  double cg_residual_since_frame = 0.0;
  std::int64_t last_contacts = 0;
  // The density projections since the last frame (stats.json's density_error and
  // pressure_iterations).
  struct FluidSinceFrame {
    std::int64_t steps = 0, iterations = 0;
    double error_sum = 0.0, max_error = 0.0;
    void add(const FluidReport& r) {
      ++steps;
      iterations += r.iterations;
      error_sum += r.average_error;
      max_error = std::max(max_error, r.max_error);
    }
  } fluid_since_frame;  // pairs found by the last broad phase before the frame

  // The stages this scene runs, and each one's timer.
  StagePlan stages;
  StageTimer timer;
  std::array<std::size_t, kStageKinds> stage_timer{};
  bool contacts = false;  // scene.contacts: the broad phase reorders the slots
  bool has_colliders = false;
  bool stop_when_unstable = true;
  bool check_queued = false;  // an instability check is queued on the backend, not yet taken
  Vec3 box_center{0, 0, 0};
  double runaway_distance = 0.0;

 private:
  std::size_t timer_of(Stage stage) const { return stage_timer[static_cast<std::size_t>(stage)]; }
  // The stages of the step (integrate, collide) on state -> next.
  void run_step_stage(Stage stage, PlannedStep& step);
  // Takes next as the state and moves the clock; returns the time the step started at.
  double commit(const PlannedStep& step);
  // The stages on the accepted state of the step that started at t0.
  void run_after_step_stage(Stage stage, double t0);
  // Trial steps until one is accepted (one without adaptive steps).
  void integrate(PlannedStep& step);
  // Error norm of a candidate step relative to the tolerance (<= 1: accept).
  double take_trial_step(double h);
  // Emission once slots are reordered: deaths by id; births into the free slots, after a
  // compaction (a sort moves the dead to the end) when too few are free.
  void emit_reordered(const EmissionSchedule::Update& up);
  void emit_fixed(const EmissionSchedule::Update& up);
  std::string unstable_message(std::int64_t particle, bool non_finite, const std::string& what) const;
};

}  // namespace drape
