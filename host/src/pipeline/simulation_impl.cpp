// The pipeline: builds the parts from the scene and runs one step through the stages.
#include "pipeline/simulation_impl.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pipeline/collider_motion.hpp"
#include "pipeline/unstable_message.hpp"

namespace drape {
namespace {

// The scene's system as the backend will hold it, cloth attachments included. Refuses
// device features the backend lacks (Backend::supports) before anything is allocated.
SystemLayout layout_for(const Scene& scene, const ClothSurfaces& cloth, const FluidParticles& fluid,
                        const Backend& backend) {
  SystemLayout layout = build_system(scene, backend.precision());
  attach_fluid(fluid, layout.slot_of_id, layout.desc);
  if (!cloth.empty()) {
    // Slots of the declared ids (cloth vertices among them): = id without contacts;
    // with contacts spring ends come first (system_builder.hpp).
    attach_cloth_aerodynamics(cloth, layout.slot_of_id, layout.desc);
    attach_cloth_self_collision(cloth, layout.slot_of_id, layout.desc);
    attach_cloth_triangle_collision(cloth, layout.slot_of_id, layout.desc);
    attach_cloth_contacts(cloth, layout.slot_of_id, scene.contacts.cloth, layout.desc);
  }
  std::vector<const char*> needed;
  if (!layout.desc.boxes.empty()) needed.push_back(kFeatureBoxes);
  if (!layout.desc.meshes.empty()) needed.push_back(kFeatureMeshes);
  const auto& d = layout.desc;
  const bool moving = std::any_of(d.spheres.begin(), d.spheres.end(), [](const Sphere& c) { return moves(c.motion); }) ||
                      std::any_of(d.boxes.begin(), d.boxes.end(), [](const Box& c) { return moves(c.motion); }) ||
                      std::any_of(d.meshes.begin(), d.meshes.end(), [](const CollisionMesh& c) { return moves(c.motion); });
  const bool turned = std::any_of(d.boxes.begin(), d.boxes.end(), [](const Box& c) { return is_turned(c); });
  if (moving) needed.push_back(kFeatureMovingColliders);
  if (turned) needed.push_back(kFeatureOrientedBoxes);
  if (d.fluid.count() > 0 && (moving || turned))
    throw Error(ExitCode::BadInput, "fluids with moving colliders or rotated boxes are not supported yet (the fluid's "
                                    "boundary is static and axis-aligned); remove \"motion\" / \"rotation\" or the fluid");
  if (!layout.desc.triangles.empty()) needed.push_back(kFeatureTriangleAero);
  if (!layout.desc.self_slots.empty()) needed.push_back(kFeatureClothSelfCollision);
  if (!layout.desc.cloth_triangles.empty()) needed.push_back(kFeatureClothTriangleCollision);
  if (layout.desc.fluid.count() > 0) needed.push_back(kFeatureFluids);
  for (const char* feature : needed)
    if (!backend.supports(feature))
      throw Error(ExitCode::BadInput,
                  fmt::format("backend {} does not support {} yet; use --backend cpu", backend.name(), feature));
  return layout;
}

// Cloth vertices first, then the fluid particles: the ids the scene file promises.
Scene with_bodies_expanded(const Scene& scene, ClothSurfaces& cloth, FluidParticles& fluid) {
  Scene expanded = scene;
  cloth = expand_cloths(expanded);
  fluid = expand_fluids(expanded);
  return expanded;
}

}  // namespace

Simulation::Impl::Impl(const Scene& s, const RunOptions& opts)
    : scene(with_bodies_expanded(s, cloth, fluid)),
      backend(create_backend(opts.backend.value_or(s.backend), opts.precision.value_or(s.precision))),
      layout(layout_for(scene, cloth, fluid, *backend)),
      n(layout.capacity),
      time(scene.time, opts.steps),
      slots(layout, scene.emitters, scene.contacts.enabled),
      stages(plan_stages(scene, layout, opts.stop_when_unstable)),
      timer(*backend) {
  stop_when_unstable = opts.stop_when_unstable;
  contacts = scene.contacts.enabled;
  has_colliders = scene.has_colliders();
  backend->initialize(layout.desc);
  state = backend->allocate(2 * n);
  next = backend->allocate(2 * n);
  backend->upload(*state, layout.initial_state);
  backend->restart_cloth_paths(*state);

  if (time.adaptive()) {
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
  so.cg_warm_start = scene.time.cg_warm_start;
  so.xpbd_iterations = scene.time.xpbd_iterations;
  so.xpbd_substeps = scene.time.xpbd_substeps;
  so.vbd_iterations = scene.time.vbd_iterations;
  so.spring_links = static_cast<std::int64_t>(layout.desc.links.size());
  so.colliders_in_step = stages.colliders_in_step;
  stepper = std::make_unique<Stepper>(*backend, so);
  if (time.adaptive()) time.start_controller(stepper->error_order());
  if (!scene.emitters.empty())
    emission = std::make_unique<EmissionSchedule>(scene.emitters, layout.declared, layout.declared, !contacts);
  for (const Stage stage : stages.listing()) stage_timer[static_cast<std::size_t>(stage)] = timer.add(stage_name(stage));

  for (int k = 0; k < 3; ++k) box_center[k] = 0.5 * (layout.box_min[k] + layout.box_max[k]);
  double diag2 = 0.0;
  for (int k = 0; k < 3; ++k) diag2 += (layout.box_max[k] - layout.box_min[k]) * (layout.box_max[k] - layout.box_min[k]);
  const double diag = std::sqrt(diag2);
  runaway_distance = 0.5 * diag + 1e6 * std::max(1.0, diag);

  // Particles emitted at t = 0 exist in the initial frame (none with (k+1)/rate).
  if (contacts) {  // the first step's forces need a grid; the initial frame its count
    grid = std::make_unique<GridSchedule>(*backend, layout.grid_margin, 2 * n,
                                          stages.has(Stage::Contacts) || stages.has(Stage::SelfCollision));
    run_broad_phase();
    last_contacts = backend->count_contacts(*state, nullptr);
  }
  // What the after-step stages measure on every step (the skin's motion, the check), so
  // that a fused step can measure it on the way.
  const DeviceVector* motion_reference = grid && grid->margin() > 0.0 ? grid->reference() : nullptr;
  if (stages.has(Stage::Check)) backend->measure_steps(motion_reference, box_center, runaway_distance);
}

void Simulation::Impl::run_broad_phase() {
  grid->build(*state);
  slots.after_sort();
  slots_changed();
}

void Simulation::Impl::recheck_grid_after_moves() {
  if (scene.contacts.model == ContactModel::Dem && grid->margin() > 0.0 && !grid->still_exact(*state, time.dt_nominal()))
    run_broad_phase();
}

void Simulation::Impl::slots_changed() {
  slots.mark_stale();
  stepper->invalidate_cache();
  stepper->forget_guess();
  if (external) external->mark_slots_changed();
}

void Simulation::Impl::emit_reordered(const EmissionSchedule::Update& up) {
  if (!up.killed_ids.empty()) {
    backend->kill_ids(*state, up.killed_ids);
    slots.forget_emitted(up.killed_ids);
  }
  if (!up.spawned.empty()) {
    if (static_cast<std::int64_t>(up.spawned.size()) > slots.free_slots()) run_broad_phase();
    std::vector<SpawnRecord> records = up.spawned;
    slots.place_births(records);
    backend->spawn(*state, records);
  }
  grid->mark_stale();  // births sit in no cell yet (a compaction above came before them)
  slots_changed();
}

void Simulation::Impl::emit_fixed(const EmissionSchedule::Update& up) {
  if (!up.killed.empty()) backend->kill(*state, up.killed);
  if (!up.spawned.empty()) backend->spawn(*state, up.spawned);
  slots.apply_fixed(up);
  stepper->invalidate_cache();
  stepper->forget_guess();
  if (external) external->mark_slots_changed();
}

std::string Simulation::Impl::unstable_message(std::int64_t particle, bool non_finite, const std::string& what) const {
  return unstable_message_text(time.step(), time.time(), particle, non_finite, what, time.last_dt());
}

double Simulation::Impl::take_trial_step(double h) {
  const double tol = scene.time.adaptive.tolerance;
  backend->set_collider_time(time.time());
  if (!time.adaptive()) {
    stepper->step(*state, *next, h, counters);
    return 0.0;
  }
  if (scene.time.adaptive.method == AdaptiveMethod::Embedded) {
    stepper->step(*state, *next, h, counters, error.get());
    return backend->scaled_max_error(*error, *state, *next) / tol;
  }
  // Step doubling: one step of h against two of h/2; Richardson extrapolation of the
  // pair gains an order.
  const double p = stepper->order();
  const double richardson = 1.0 / (std::pow(2.0, p) - 1.0);
  stepper->step(*state, *scratch, h, counters);
  stepper->step(*state, *half, 0.5 * h, counters);
  stepper->accept();
  backend->set_collider_time(time.time() + 0.5 * h);
  stepper->step(*half, *next, 0.5 * h, counters);
  stepper->invalidate_cache();  // the cache now belongs to a sub-step, not to *state
  backend->combine(*error, *next, {-1.0}, {scratch.get()});
  backend->combine(*error, *error, {richardson - 1.0}, {error.get()});  // error *= richardson
  backend->combine(*next, *next, {1.0}, {error.get()});
  return backend->scaled_max_error(*error, *state, *next) / tol;
}

void Simulation::Impl::integrate(PlannedStep& step) {
  for (;;) {
    if (external && external->kick_first_half(*state, step.h)) stepper->invalidate_cache();
    const double err = take_trial_step(step.h);
    if (!time.adaptive() || time.accept(step, err)) return;
  }
}

void Simulation::Impl::run_step_stage(Stage stage, PlannedStep& step) {
  if (stage == Stage::Integrate)
    integrate(step);
  else if (stage == Stage::Collide)
    backend->collide(*state, *next, step.h);
}

double Simulation::Impl::commit(const PlannedStep& step) {
  std::swap(state, next);
  stepper->accept();
  if (has_colliders) stepper->invalidate_cache();
  if (external && external->active()) {
    external->kick_second_half(*state, step.h);
    stepper->invalidate_cache();
  }
  return time.complete(step);
}

void Simulation::Impl::run_after_step_stage(Stage stage, double t0) {
  switch (stage) {
    case Stage::Emit: {
      const auto up = emission->advance(t0, time.time());
      if (contacts && !up.empty())
        emit_reordered(up);
      else if (!up.empty())
        emit_fixed(up);
      break;
    }
    case Stage::BroadPhase:
      if (!grid->still_exact(*state, time.dt_nominal())) run_broad_phase();
      if (time.frame_due_now()) last_contacts = backend->count_contacts(*state, nullptr);  // before projection
      break;
    case Stage::Fluid: {
      const FluidReport report = backend->solve_fluid(*state, time.last_dt());
      stepper->invalidate_cache();  // the projection moved the state
      fluid_since_frame.add(report);
      break;
    }
    case Stage::Contacts:
      backend->resolve_contacts(*state);
      stepper->invalidate_cache();  // the state moved (without a rebuild nothing else says so)
      break;
    case Stage::SelfCollision:
      if (!layout.desc.self_slots.empty()) backend->resolve_self_collisions(*state);
      if (!layout.desc.cloth_triangles.empty()) backend->resolve_cloth_triangle_collisions(*state, time.last_dt());
      stepper->invalidate_cache();
      if (contacts) recheck_grid_after_moves();
      break;
    case Stage::Check:
      // A deferring backend (cuda) checks this step while the host goes on; the report
      // is taken during the next step, or now when a frame is due (a bad frame is never
      // written) or the run ends.
      if (check_queued) take_queued_check(/*one_step_late=*/true);
      backend->queue_unstable_check(*state, box_center, runaway_distance);
      check_queued = true;
      if (!backend->defers_unstable_checks()) take_queued_check(false);
      break;
    case Stage::Integrate:
    case Stage::Collide:
      break;  // stages of the step itself
  }
}

void Simulation::Impl::advance() {
  if (time.finished()) throw Error(ExitCode::Failure, "Simulation::advance called after the run finished");
  PlannedStep step = time.plan();
  if (contacts && external && external->active()) sync_slots();  // its refresh reads slot ids
  for (const Stage stage : stages.step) {
    auto scope = timer.time(timer_of(stage));
    run_step_stage(stage, step);
  }
  const double t0 = commit(step);
  for (const Stage stage : stages.after_step) {
    auto scope = timer.time(timer_of(stage));
    run_after_step_stage(stage, t0);
  }
  time.update_frame_schedule();
  if (check_queued && time.frame_is_due()) {
    auto scope = timer.time(timer_of(Stage::Check));
    take_queued_check(false);
  }
}

// Throws UnstableError when the queued check found a bad particle. A report one step
// late names a slot of the previous step's order (the broad phase has reordered the
// slots since), so the current state is checked again, synchronously, to name the
// particle and the step the run stops at; a particle that is back in bounds by then
// (only a runaway can be) lets the run go on.
void Simulation::Impl::take_queued_check(bool one_step_late) {
  check_queued = false;
  InstabilityReport bad = backend->take_unstable_check();
  if (bad.slot < 0) return;
  if (one_step_late) bad = backend->find_unstable(*state, box_center, runaway_distance);
  if (bad.slot < 0) return;
  sync_slots();
  throw UnstableError(unstable_message(
      slots.slot_id()[static_cast<std::size_t>(bad.slot)], bad.non_finite,
      fmt::format("went farther than {:.3g} m from the initial bounding box", runaway_distance)));
}

}  // namespace drape
