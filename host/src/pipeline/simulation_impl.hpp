// Simulation::Impl, shared by simulation.cpp (the pipeline) and
// simulation_checkpoint.cpp (save_state / restore_state). Private to the library.
#pragma once

#include "drape/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include "backends/registry.hpp"
#include "integrators/step_controller.hpp"
#include "integrators/stepper.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/emission_schedule.hpp"
#include "pipeline/external_forces.hpp"
#include "pipeline/stage_timer.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {

struct Simulation::Impl {
  Scene scene;
  std::unique_ptr<Backend> backend;
  SystemLayout layout;
  ClothSurfaces cloth;  // the cloths, expanded into scene.particles / scene.springs
  std::int64_t n = 0;  // slots
  std::unique_ptr<DeviceVector> state, next, error, half, scratch;
  std::unique_ptr<Stepper> stepper;
  std::unique_ptr<StepController> controller;  // adaptive steps only
  std::unique_ptr<EmissionSchedule> emission;
  std::vector<std::int64_t> slot_id;  // -1: unused slot
  // Contacts (scene.contacts): the broad phase reorders the sortable range every step, so
  // slot_id and the per-slot mirrors (layout.slot_mass / slot_inv_mass / desc.radius) are
  // re-read from the device's per-slot ids when needed (sync_slots). Spawned particles
  // take the first free slots [live_end, ...) of the sortable range: after a sort the
  // live ones come first and the dead ones follow.
  bool contacts = false;
  bool slots_stale = false;
  std::int64_t live_end = 0;
  std::int64_t last_contacts = 0;  // pairs found by the last broad phase before the frame
  // contacts.skin > 0 (layout.grid_margin > 0): the grid is rebuilt only when a particle
  // may have moved half the margin since the last build. grid_reference holds the state
  // as it was at the last build (same slot order), for Backend::max_motion and for
  // checkpoints, which rebuild the grid from it: kept with a skin, and where a stage
  // after the build moves particles (impulse projection, self-collision), so that a
  // resumed run sorts the positions the grid was built from. Null otherwise.
  std::unique_ptr<DeviceVector> grid_reference;
  bool grid_stale = false;                  // emission or a host write changed the slots: rebuild
  std::int64_t broad_phase_builds = 0;      // cumulative
  std::int64_t broad_phase_builds_reported = 0;
  std::vector<double> id_mass, id_inv_mass, id_radius;        // declared ids
  std::unordered_map<std::int64_t, std::int32_t> emitted_of;  // live emitted id -> emitter
  std::size_t stage_broad = 0, stage_contacts = 0;
  bool self_collision = false;  // cloth self-collision (desc.self_slots), after each step
  std::size_t stage_self = 0;
  std::unique_ptr<ExternalForces> external;  // set_external_forces; null until first used
  StageTimer timer;
  std::size_t stage_integrate = 0, stage_collide = 0, stage_emit = 0, stage_check = 0;
  bool has_colliders = false, has_emitters = false;
  bool colliders_in_step = false;  // the stepper resolves the colliders (no collide stage)
  bool stop_when_unstable = true;
  bool check_queued = false;  // an instability check is queued on the backend, not yet taken

  // Time control.
  bool adaptive = false;
  std::optional<std::int64_t> step_limit;  // fixed-steps mode, or --steps cap
  std::optional<double> end_time;          // duration mode
  double dt_nominal = 0.0;                 // fixed dt, or the controller's proposal
  double last_dt = 0.0;
  std::int64_t step = 0;
  double t = 0.0;
  std::int64_t frames_written = 1;  // the initial frame
  std::int64_t steps_since_frame = 0;
  bool frame_is_due = true;  // the initial state
  bool finished = false;

  // Counters.
  StepCounters counters;
  std::int64_t cg_iterations_reported = 0;
  std::int64_t cg_failures_reported = 0;
  double cg_residual_since_frame = 0.0;

  Vec3 box_center{0, 0, 0};
  double runaway_distance = 0.0;

  Impl(const Scene& s, const RunOptions& opts)
      : scene(s),
        backend(create_backend(opts.backend.value_or(s.backend), opts.precision.value_or(s.precision))),
        timer(*backend) {
    stop_when_unstable = opts.stop_when_unstable;
    cloth = expand_cloths(scene);
    layout = build_system(scene, backend->precision());
    n = layout.capacity;
    if (!cloth.empty()) {
      // Slots of the declared ids (cloth vertices among them): = id without contacts;
      // with contacts spring ends come first (system_builder.hpp).
      attach_cloth_aerodynamics(cloth, layout.slot_of_id, layout.desc);
      attach_cloth_self_collision(cloth, layout.slot_of_id, layout.desc);
      attach_cloth_contacts(cloth, layout.slot_of_id, scene.contacts.cloth, layout.desc);
    }
    refuse_unsupported_features();
    backend->initialize(layout.desc);
    state = backend->allocate(2 * n);
    next = backend->allocate(2 * n);
    backend->upload(*state, layout.initial_state);

    adaptive = scene.time.adaptive.enabled;
    if (adaptive) {
      error = backend->allocate(2 * n);
      if (scene.time.adaptive.method == AdaptiveMethod::StepDoubling) {
        half = backend->allocate(2 * n);
        scratch = backend->allocate(2 * n);
      }
    }
    StepperOptions so;
    so.integrator = scene.time.integrator;
    so.size = 2 * n;
    so.velocity_dependent_forces = has_velocity_dependent_forces(scene) || !layout.desc.triangles.empty();
    so.cg_tolerance = scene.time.cg_tolerance;
    so.cg_max_iterations = scene.time.cg_max_iterations;
    has_colliders = !scene.planes.empty() || !scene.spheres.empty() || !scene.boxes.empty();
    // Without adaptive steps the colliders run inside the step (symplectic Euler's one
    // pass), with them after the accepted step, as their own stage.
    so.colliders_in_step = has_colliders && !adaptive;
    colliders_in_step = so.colliders_in_step;
    stepper = std::make_unique<Stepper>(*backend, so);
    if (adaptive) controller = std::make_unique<StepController>(stepper->error_order());

    slot_id = layout.desc.slot_id;
    contacts = scene.contacts.enabled;
    live_end = layout.declared;
    for (std::int64_t id = 0; id < layout.declared; ++id) {
      const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(id)]);
      id_mass.push_back(layout.slot_mass[slot]);
      id_inv_mass.push_back(layout.slot_inv_mass[slot]);
      id_radius.push_back(layout.desc.radius[slot]);
    }
    has_emitters = !scene.emitters.empty();
    if (has_emitters)
      emission = std::make_unique<EmissionSchedule>(scene.emitters, layout.declared, layout.declared, !contacts);

    if (has_emitters) stage_emit = timer.add("emit");
    stage_integrate = timer.add("integrate");
    if (has_colliders && !colliders_in_step) stage_collide = timer.add("collide");
    if (contacts) stage_broad = timer.add("broad phase");
    if (contacts && scene.contacts.model == ContactModel::Impulse) stage_contacts = timer.add("contacts");
    self_collision = !layout.desc.self_slots.empty();
    if (self_collision) stage_self = timer.add("self-collision");
    if (stop_when_unstable) stage_check = timer.add("check");

    dt_nominal = scene.time.dt;
    last_dt = scene.time.dt;
    if (opts.steps) {
      step_limit = *opts.steps;
      if (adaptive) end_time = scene.time.duration;
    } else if (scene.time.steps) {
      step_limit = *scene.time.steps;
    } else {
      end_time = scene.time.duration;
    }
    for (int k = 0; k < 3; ++k) box_center[k] = 0.5 * (layout.box_min[k] + layout.box_max[k]);
    double diag2 = 0.0;
    for (int k = 0; k < 3; ++k) diag2 += (layout.box_max[k] - layout.box_min[k]) * (layout.box_max[k] - layout.box_min[k]);
    const double diag = std::sqrt(diag2);
    runaway_distance = 0.5 * diag + 1e6 * std::max(1.0, diag);

    // Particles emitted at t = 0 exist in the initial frame (none with (k+1)/rate).
    if (contacts && (layout.grid_margin > 0.0 || scene.contacts.model == ContactModel::Impulse ||
                     !layout.desc.self_slots.empty()))
      grid_reference = backend->allocate(2 * n);
    if (contacts) {  // the first step's forces need a grid; the initial frame its count
      run_broad_phase();
      last_contacts = backend->count_contacts(*state, nullptr);
    }
  }

  // Device features beyond the foundation's that this scene needs (Backend::supports).
  void refuse_unsupported_features() const {
    std::vector<const char*> needed;
    if (!layout.desc.boxes.empty()) needed.push_back(kFeatureBoxes);
    if (!layout.desc.triangles.empty()) needed.push_back(kFeatureTriangleAero);
    if (!layout.desc.self_slots.empty()) needed.push_back(kFeatureClothSelfCollision);
    for (const char* feature : needed)
      if (!backend->supports(feature))
        throw Error(ExitCode::BadInput, fmt::format("backend {} does not support {} yet; use --backend cpu",
                                                    backend->name(), feature));
  }

  // ---- contacts: slots reordered by the broad phase ---------------------------------
  void run_broad_phase() {
    backend->broad_phase(*state);
    live_end = layout.declared + static_cast<std::int64_t>(emitted_of.size());
    if (grid_reference) backend->copy(*grid_reference, *state);
    grid_stale = false;
    ++broad_phase_builds;
    slots_changed();
  }
  // After a step: whether the grid of the last build still finds every pair now and
  // through the next step. Pairs are found exactly while no particle has moved more than
  // half the margin since the build (Backend's contract); the next step's force
  // evaluations may look up to about dt·|v| past the state (stage states, Verlet's end
  // of step), and 2·dt·|v| leaves room for the velocity to change within that step.
  //   Exact for symplectic Euler (its forces are evaluated at the checked state only);
  // for the multi-stage integrators the reach is an estimate that a stiff contact's
  // acceleration (h²|a|/2) can exceed: a thicker skin covers it.
  bool grid_still_exact() {
    if (layout.grid_margin <= 0.0 || grid_stale) return false;
    const auto [moved, speed] = backend->max_motion(*state, *grid_reference);
    return moved + 2.0 * dt_nominal * speed <= 0.5 * layout.grid_margin;
  }
  // After a stage that moved particles once the grid was checked (self-collision): the
  // check again, where the next step's forces look pairs up in the grid (dem). The
  // impulse model reads the grid only in the next step's broad-phase stage, which checks
  // the whole motion since the build (the projection's included) before it counts.
  void recheck_grid_after_moves() {
    if (scene.contacts.model == ContactModel::Dem && layout.grid_margin > 0.0 && !grid_still_exact())
      run_broad_phase();
  }
  void slots_changed() {
    slots_stale = true;
    stepper->invalidate_cache();
    if (external) external->mark_slots_changed();
  }
  // Re-reads slot ids from the device and rebuilds the per-slot mirrors.
  void sync_slots() {
    if (!contacts || !slots_stale) return;
    backend->download_ids(slot_id);
    for (std::int64_t s = 0; s < n; ++s) {
      const auto k = static_cast<std::size_t>(s);
      const std::int64_t id = slot_id[k];
      double mass = 0.0, inv = 0.0, radius = 0.0;
      if (id >= 0 && id < layout.declared) {
        mass = id_mass[static_cast<std::size_t>(id)];
        inv = id_inv_mass[static_cast<std::size_t>(id)];
        radius = id_radius[static_cast<std::size_t>(id)];
      } else if (id >= 0) {
        const Emitter& em = scene.emitters[static_cast<std::size_t>(emitted_of.at(id))];
        mass = em.mass;
        inv = 1.0 / em.mass;
        radius = em.radius;
      }
      layout.slot_mass[k] = mass;
      layout.slot_inv_mass[k] = inv;
      layout.desc.radius[k] = radius;
    }
    slots_stale = false;
  }
  // Emission once slots are reordered: deaths by id; births into [live_end, ...), after a
  // compaction (a sort moves the dead to the end) when the free tail is too short.
  void emit_reordered(const EmissionSchedule::Update& up) {
    if (!up.killed_ids.empty()) {
      backend->kill_ids(*state, up.killed_ids);
      for (auto id : up.killed_ids) emitted_of.erase(id);
    }
    if (!up.spawned.empty()) {
      const auto births = static_cast<std::int64_t>(up.spawned.size());
      if (live_end + births > n) run_broad_phase();
      if (live_end + births > n) throw std::logic_error("emission: no free slot after compaction");
      std::vector<SpawnRecord> records = up.spawned;
      for (auto& r : records) {
        r.slot = static_cast<std::int32_t>(live_end++);
        emitted_of[r.id] = r.emitter;
      }
      backend->spawn(*state, records);
    }
    grid_stale = true;  // births sit in no cell yet (a compaction above came before them)
    slots_changed();
  }
  // Whether the step just taken ends on a frame (update_frame_schedule's rule, no update).
  bool frame_due_now() const {
    if ((step_limit && step >= *step_limit) || (end_time && t >= *end_time)) return true;
    if (scene.time.frame_dt) return t >= frame_time(frames_written) * (1.0 - 1e-12);
    return steps_since_frame >= scene.time.output_every;
  }

  double frame_time(std::int64_t frame) const { return static_cast<double>(frame) * *scene.time.frame_dt; }

  // The time this step must not overshoot: the end of the run, or the next frame time
  // when frames are spaced in seconds (steps land on them exactly).
  std::optional<double> landing_target() const {
    std::optional<double> target = end_time;
    if (scene.time.frame_dt && (end_time || adaptive)) {
      const double f = frame_time(frames_written);
      if (!target || f < *target) target = f;
    }
    return target;
  }

  // Chooses h and whether this step lands exactly on `target`.
  double choose_step(bool& lands, double& target_time) const {
    double h = dt_nominal;
    if (adaptive) h = std::min(h, scene.time.adaptive.max_dt);
    lands = false;
    if (const auto target = landing_target()) {
      const double remaining = *target - t;
      // Land when the step would reach or pass the target, or stop a hair short of it.
      if (h >= remaining * (1.0 - 1e-9)) {
        h = remaining;
        lands = true;
        target_time = *target;
      }
    }
    return h;
  }

  std::string unstable_message(std::int64_t particle, bool non_finite, const std::string& what) const {
    return fmt::format(
        "the run became unstable at step {} (t = {:.9g} s): particle {} {}. Remedy: a smaller time.dt "
        "(now {:g} s), stiffer-safe time.integrator \"implicit_euler\", or an adaptive step (time.adaptive).",
        step, t, particle, non_finite ? "has a non-finite position or velocity" : what, last_dt);
  }

  // Error norm of a candidate step relative to the tolerance (<= 1: accept).
  double take_trial_step(double h) {
    const double tol = scene.time.adaptive.tolerance;
    if (!adaptive) {
      stepper->step(*state, *next, h, counters);
      return 0.0;
    }
    if (scene.time.adaptive.method == AdaptiveMethod::Embedded) {
      stepper->step(*state, *next, h, counters, error.get());
      return backend->scaled_max_error(*error, *state, *next) / tol;
    }
    // Step doubling: one step of h against two of h/2; Richardson extrapolation of the
    // pair gains an order (docs/numerics.md, correction 10).
    const double p = stepper->order();
    const double richardson = 1.0 / (std::pow(2.0, p) - 1.0);
    stepper->step(*state, *scratch, h, counters);
    stepper->step(*state, *half, 0.5 * h, counters);
    stepper->accept();
    stepper->step(*half, *next, 0.5 * h, counters);
    stepper->invalidate_cache();  // the cache now belongs to a sub-step, not to *state
    backend->combine(*error, *next, {-1.0}, {scratch.get()});
    backend->combine(*error, *error, {richardson - 1.0}, {error.get()});  // error *= richardson
    backend->combine(*next, *next, {1.0}, {error.get()});
    return backend->scaled_max_error(*error, *state, *next) / tol;
  }

  void advance() {
    if (finished) throw Error(ExitCode::Failure, "Simulation::advance called after the run finished");
    bool lands = false;
    double target = 0.0;
    double h = choose_step(lands, target);
    // The controller's size, before a landing on a frame or the end shortened it.
    double h_free = adaptive ? std::min(dt_nominal, scene.time.adaptive.max_dt) : h;
    if (contacts && external && external->active()) sync_slots();  // its refresh reads slot ids
    {
      auto scope = timer.time(stage_integrate);
      for (;;) {
        if (external && external->kick_first_half(*state, h)) stepper->invalidate_cache();
        const double err = take_trial_step(h);
        if (!adaptive) break;
        const StepController::Decision d = controller->judge(err, h);
        if (d.accept) {
          // A step shortened to land on a frame says nothing against the size it was cut from.
          dt_nominal = lands ? std::max(d.next_h, h_free) : d.next_h;
          break;
        }
        h = h_free = d.next_h;
        lands = false;
        if (h < scene.time.adaptive.min_dt)
          throw UnstableError(fmt::format(
              "the run became unstable at step {} (t = {:.9g} s): the adaptive step fell to {:.3g} s, below "
              "time.adaptive.min_dt = {:g} s. Remedy: loosen time.adaptive.tolerance (now {:g}), lower min_dt, or "
              "use time.integrator \"implicit_euler\" for stiff springs.",
              step, t, h, scene.time.adaptive.min_dt, scene.time.adaptive.tolerance));
        if (const auto tgt = landing_target(); tgt && h >= (*tgt - t) * (1.0 - 1e-9)) {
          h = *tgt - t;
          lands = true;
          target = *tgt;
        }
      }
    }
    if (has_colliders && !colliders_in_step) {
      auto scope = timer.time(stage_collide);
      backend->collide(*state, *next, h);
    }
    std::swap(state, next);
    stepper->accept();
    if (has_colliders) stepper->invalidate_cache();
    if (external && external->active()) {
      external->kick_second_half(*state, h);
      stepper->invalidate_cache();
    }
    const double t0 = t;
    t = lands ? target : t + h;
    last_dt = h;
    ++step;
    ++steps_since_frame;

    if (has_emitters) {
      auto scope = timer.time(stage_emit);
      const auto up = emission->advance(t0, t);
      if (contacts && !up.empty()) {
        emit_reordered(up);
      } else if (!up.empty()) {
        if (!up.killed.empty()) backend->kill(*state, up.killed);
        if (!up.spawned.empty()) backend->spawn(*state, up.spawned);
        for (auto s : up.killed) slot_id[static_cast<std::size_t>(s)] = -1;
        for (std::size_t k = 0; k < up.spawned.size(); ++k) {
          slot_id[static_cast<std::size_t>(up.spawned[k].slot)] = up.spawned_ids[k];
          const Emitter& em = scene.emitters[static_cast<std::size_t>(up.spawned[k].emitter)];
          layout.slot_mass[static_cast<std::size_t>(up.spawned[k].slot)] = em.mass;
          layout.slot_inv_mass[static_cast<std::size_t>(up.spawned[k].slot)] = 1.0 / em.mass;
          layout.desc.radius[static_cast<std::size_t>(up.spawned[k].slot)] = em.radius;
        }
        stepper->invalidate_cache();
        if (external) external->mark_slots_changed();
      }
    }
    if (contacts) {
      {
        auto scope = timer.time(stage_broad);
        if (!grid_still_exact()) run_broad_phase();
        if (frame_due_now()) last_contacts = backend->count_contacts(*state, nullptr);  // before projection
      }
      if (scene.contacts.model == ContactModel::Impulse) {
        auto scope = timer.time(stage_contacts);
        backend->resolve_contacts(*state);
        stepper->invalidate_cache();  // the state moved (without a rebuild nothing else says so)
      }
    }
    if (self_collision) {
      auto scope = timer.time(stage_self);
      backend->resolve_self_collisions(*state);
      stepper->invalidate_cache();
      if (contacts) recheck_grid_after_moves();
    }
    if (stop_when_unstable) {
      auto scope = timer.time(stage_check);
      // A deferring backend (cuda) checks this step while the host goes on; the report
      // is taken during the next step, or now when a frame is due (a bad frame is never
      // written) or the run ends.
      if (check_queued) take_queued_check(/*one_step_late=*/true);
      backend->queue_unstable_check(*state, box_center, runaway_distance);
      check_queued = true;
      if (!backend->defers_unstable_checks()) take_queued_check(false);
    }
    update_frame_schedule();
    if (check_queued && frame_is_due) {
      auto scope = timer.time(stage_check);
      take_queued_check(false);
    }
  }

  // Before anything reads or changes the state between steps (frames, a library user's
  // reads and writes, checkpoints): the check of the state it sees.
  void settle_queued_check() {
    if (check_queued) take_queued_check(false);
  }
  void discard_queued_check() {
    if (check_queued) backend->take_unstable_check();
    check_queued = false;
  }

  // Throws UnstableError when the queued check found a bad particle. A report one step
  // late names a slot of the previous step's order (the broad phase has reordered the
  // slots since), so the current state is checked again, synchronously, to name the
  // particle and the step the run stops at; a particle that is back in bounds by then
  // (only a runaway can be) lets the run go on.
  void take_queued_check(bool one_step_late) {
    check_queued = false;
    InstabilityReport bad = backend->take_unstable_check();
    if (bad.slot < 0) return;
    if (one_step_late) bad = backend->find_unstable(*state, box_center, runaway_distance);
    if (bad.slot < 0) return;
    sync_slots();
    throw UnstableError(unstable_message(
        slot_id[static_cast<std::size_t>(bad.slot)], bad.non_finite,
        fmt::format("went farther than {:.3g} m from the initial bounding box", runaway_distance)));
  }

  void update_frame_schedule() {
    finished = (step_limit && step >= *step_limit) || (end_time && t >= *end_time);
    bool due = false;
    if (scene.time.frame_dt) {
      const double f = frame_time(frames_written);
      if (t >= f * (1.0 - 1e-12)) due = true;
    } else if (steps_since_frame >= scene.time.output_every) {
      due = true;
    }
    frame_is_due = due || finished;
    if (frame_is_due) {
      ++frames_written;
      steps_since_frame = 0;
    }
  }

  std::vector<Real4> download_state() const {
    std::vector<Real4> host;
    backend->download(*state, host);
    return host;
  }
};

}  // namespace drape
