// Simulation's public interface over its Impl (pipeline/simulation_impl.hpp): the
// stage descriptions, the snapshots and stats, and a host program's writes.
#include "drape/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "pipeline/simulation_impl.hpp"
#include "scene/validate_scene.hpp"

namespace drape {

namespace {

// (id, slot) of the live slots, ascending id. Ids below the slot count (every scene
// without emitters, whose ids run past it) are placed directly, in O(N): the halo
// refresh of a decomposed run (docs/mpi.md) calls this every step. Otherwise a sort.
std::vector<std::pair<std::int64_t, std::int64_t>> live_by_id(const std::vector<std::int64_t>& slot_id) {
  const std::size_t n = slot_id.size();
  std::vector<std::pair<std::int64_t, std::int64_t>> live;
  std::vector<std::int64_t> slot_of(n, -1);
  bool dense = true;
  for (std::size_t s = 0; s < n && dense; ++s) {
    const std::int64_t id = slot_id[s];
    if (id < 0) continue;
    if (static_cast<std::size_t>(id) >= n) dense = false;
    else slot_of[static_cast<std::size_t>(id)] = static_cast<std::int64_t>(s);
  }
  if (dense) {
    for (std::size_t id = 0; id < n; ++id)
      if (slot_of[id] >= 0) live.emplace_back(static_cast<std::int64_t>(id), slot_of[id]);
    return live;
  }
  for (std::size_t s = 0; s < n; ++s)
    if (slot_id[s] >= 0) live.emplace_back(slot_id[s], static_cast<std::int64_t>(s));
  std::sort(live.begin(), live.end());
  return live;
}

// drape::validate before anything is built: no scene reaches a backend unchecked. A step
// count fixed by the caller replaces time.steps / time.duration.
const Scene& validated(const Scene& scene, const RunOptions& options) {
  scene_rules::validate_scene(scene, SceneLimits{}, !options.steps);
  return scene;
}

}  // namespace

Simulation::Simulation(const Scene& scene, const RunOptions& options)
    : impl_(std::make_unique<Impl>(validated(scene, options), options)) {}
Simulation::~Simulation() = default;

std::string Simulation::backend_name() const { return impl_->backend->name(); }
std::string Simulation::device() const { return impl_->backend->device(); }
Precision Simulation::precision() const { return impl_->backend->precision(); }
const Scene& Simulation::scene() const { return impl_->scene; }
bool Simulation::done() const { return impl_->time.finished(); }
void Simulation::advance() { impl_->advance(); }
bool Simulation::frame_due() const { return impl_->time.frame_is_due(); }
std::int64_t Simulation::step_index() const { return impl_->time.step(); }
double Simulation::time() const { return impl_->time.time(); }

std::vector<std::string> Simulation::stage_list() const {
  const Scene& s = impl_->scene;
  std::vector<std::string> stages;
  if (!s.emitters.empty()) stages.push_back(fmt::format("emit: {} emitter(s), counter-based random directions", s.emitters.size()));
  std::string forces = "gravity";
  if (s.drag != 0.0) forces += ", drag";
  if (!s.springs.empty()) forces += fmt::format(", {} spring(s) (per-vertex gather)", s.springs.size());
  if (!impl_->cloth.empty())
    forces += fmt::format(" of which {} cloth(s) with {} vertices, {} triangle(s)", impl_->cloth.cloths.size(),
                          impl_->cloth.vertex_count, impl_->cloth.triangles.size());
  if (!impl_->layout.desc.triangles.empty())
    forces += fmt::format(", aerodynamic drag and wind on {} triangle(s) (per-vertex gather)",
                          impl_->layout.desc.triangles.size());
  std::string scheme = to_string(s.time.integrator);
  if (s.time.adaptive.enabled) scheme += fmt::format(", adaptive {} tol {:g}", to_string(s.time.adaptive.method), s.time.adaptive.tolerance);
  stages.push_back(fmt::format("integrate: {} (forces: {})", scheme, forces));
  if (s.has_colliders())
    stages.push_back(fmt::format("collide: {} plane(s), {} sphere(s), {} box(es), {} mesh(es), backtracking to the "
                                 "time of impact{}",
                                 s.planes.size(), s.spheres.size(), s.boxes.size(), s.meshes.size(),
                                 impl_->stages.colliders_in_step ? " (inside the integrate stage, as the end of each step)" : ""));
  if (impl_->layout.desc.fluid.count() > 0) {
    const FluidDesc& f = impl_->layout.desc.fluid;
    if (f.model == FluidModel::Wcsph)
      stages.push_back(fmt::format("fluid: {} particle(s), weakly compressible SPH ({} kernel, support {:g} m), Tait "
                                   "pressure with speed of sound {:g} m/s, one explicit pass a step, XSPH viscosity",
                                   f.count(), to_string(f.kernel), f.support_radius, f.speed_of_sound));
    else if (f.model == FluidModel::Dfsph)
      stages.push_back(fmt::format("fluid: {} particle(s), divergence-free SPH ({} kernel, support {:g} m), a "
                                   "constant-density solve until the average density error is <= {:g} and a "
                                   "divergence-free one until the average density rate is <= {:g} per second, "
                                   "at most {} iteration(s) each, XSPH viscosity",
                                   f.count(), to_string(f.kernel), f.support_radius, f.max_density_error, f.max_density_error,
                                   f.max_iterations));
    else
      stages.push_back(fmt::format("fluid: {} particle(s), position-based fluids ({} kernel, support {:g} m), "
                                   "until the average density error is <= {:g} or {} iteration(s), XSPH viscosity",
                                   f.count(), to_string(f.kernel), f.support_radius, f.max_density_error,
                                   f.max_iterations));
  }
  if (s.contacts.enabled) {
    const ContactDesc& c = impl_->layout.desc.contacts;
    const std::int64_t m = impl_->n - c.sortable_begin;
    if (c.broad_phase == BroadPhase::BruteForce)
      stages.push_back(fmt::format("broad phase: brute force over {} slot(s), all pairs (O(N²))", m));
    else
      stages.push_back(fmt::format("broad phase: {} of {} key(s), cell {:g} m, over {} slot(s): cell keys, sort, "
                                   "cell ranges, reorder into cell order, {}",
                                   to_string(c.broad_phase), c.key_count(), c.cell_size, m,
                                   impl_->layout.grid_margin > 0.0
                                       ? fmt::format("rebuilt once a particle may have moved {:g} m (half the "
                                                     "margin of skin {:g} m)",
                                                     0.5 * impl_->layout.grid_margin, s.contacts.skin)
                                       : std::string("every step")));
    if (c.model == ContactModel::Impulse)
      stages.push_back(fmt::format("contacts: impulse, restitution {:g}, friction {:g}, {} Jacobi iteration(s)",
                                   c.restitution, c.friction, c.iterations));
    else
      stages.push_back(fmt::format("contacts: dem (in every force evaluation), stiffness {:g} N/m, damping {:g} N·s/m, "
                                   "friction {:g}",
                                   c.stiffness, c.damping, c.friction));
    if (c.cloth_count() > 0)
      stages.push_back(fmt::format("cloth contacts: {} cloth vertices (radius: half the thickness) against the free "
                                   "particles, by the same model, through a grid over the vertices in the same keys",
                                   c.cloth_count()));
  }
  if (!impl_->layout.desc.self_slots.empty())
    stages.push_back(fmt::format("self-collision: {} cloth vertices, vertex–vertex within the thickness through their own "
                                 "hashed grid, {} Jacobi iteration(s), pairs within {} rings of the rest mesh skipped",
                                 impl_->layout.desc.self_slots.size(), impl_->layout.desc.self_collision_iterations,
                                 kSelfExclusionRings));
  if (!impl_->layout.desc.cloth_triangles.empty())
    stages.push_back(fmt::format("self-collision (triangles): {} cloth triangles, vertex–triangle and edge–edge "
                                 "proximity, then continuous collision detection ({} passes, then impact zones)",
                                 impl_->layout.desc.cloth_triangles.triangles.size(),
                                 impl_->layout.desc.cloth_triangles.ccd_passes));
  stages.push_back("check: non-finite or runaway particles");
  return stages;
}

ParticleSnapshot Simulation::particles() const {
  impl_->settle_queued_check();
  impl_->sync_slots();
  const auto host = impl_->download_state();
  const std::int64_t n = impl_->n;
  const std::vector<std::pair<std::int64_t, std::int64_t>> order = live_by_id(impl_->slots.slot_id());  // (id, slot)
  ParticleSnapshot snap;
  for (const auto& [id, s] : order) {
    const Real4& x = host[static_cast<std::size_t>(s)];
    const Real4& v = host[static_cast<std::size_t>(n + s)];
    snap.ids.push_back(id);
    snap.positions.push_back({x[0], x[1], x[2]});
    snap.velocities.push_back({v[0], v[1], v[2]});
    snap.radii.push_back(impl_->slots.radius()[static_cast<std::size_t>(s)]);
  }
  // Cloth surfaces: vertex ids -> indices into the arrays above (cloth vertices never die).
  snap.triangles.reserve(impl_->cloth.triangles.size());
  for (const auto& tri : impl_->cloth.triangles) {
    std::array<std::int64_t, 3> t{};
    for (int k = 0; k < 3; ++k)
      t[k] = std::lower_bound(snap.ids.begin(), snap.ids.end(), tri[k]) - snap.ids.begin();
    snap.triangles.push_back(t);
  }
  return snap;
}

SimulationStats Simulation::stats() {
  Impl& m = *impl_;
  m.settle_queued_check();
  m.sync_slots();
  const auto host = m.download_state();
  const std::int64_t n = m.n;
  SimulationStats st;
  st.step = m.time.step();
  st.time = m.time.time();
  st.dt = m.time.last_dt();
  st.contacts = m.last_contacts;
  if (m.grid) st.broad_phase_builds = m.grid->take_builds_since_report();
  const Vec3 g = m.scene.gravity;
  for (std::int64_t s = 0; s < n; ++s) {
    if (m.slots.slot_id()[static_cast<std::size_t>(s)] < 0) continue;
    const Real4& x = host[static_cast<std::size_t>(s)];
    const Real4& v = host[static_cast<std::size_t>(n + s)];
    const double mass = m.slots.mass()[static_cast<std::size_t>(s)];
    const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    ++st.particles;
    st.max_speed = std::max(st.max_speed, std::sqrt(v2));
    st.potential_energy -= mass * (g[0] * x[0] + g[1] * x[1] + g[2] * x[2]);
    if (x[3] == 0.0) continue;  // pinned: never moves, carries no momentum
    st.kinetic_energy += 0.5 * mass * v2;
    for (int k = 0; k < 3; ++k) st.momentum[k] += mass * v[k];
  }
  for (std::size_t k = 0; k < m.scene.springs.size(); ++k) {
    // Springs name ids; with contacts a spring end's slot is not its id (system_builder.hpp).
    const Spring& sp = m.scene.springs[k];
    const Real4& a = host[static_cast<std::size_t>(m.layout.slot_of_id[static_cast<std::size_t>(sp.a)])];
    const Real4& b = host[static_cast<std::size_t>(m.layout.slot_of_id[static_cast<std::size_t>(sp.b)])];
    const double l = std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
    const double stretch = l - m.layout.rest_lengths[k];
    st.potential_energy += 0.5 * sp.stiffness * stretch * stretch;
  }
  st.force_evaluations = m.counters.force_evaluations;
  st.rejected_steps = m.time.rejected_steps();
  st.stage_seconds = m.timer.take();
  st.cg_iterations = m.counters.cg_iterations - m.cg_iterations_reported;
  m.cg_iterations_reported = m.counters.cg_iterations;
  st.cg_residual = m.counters.cg_residual;
  m.counters.cg_residual = 0.0;
  st.cg_failures = m.counters.cg_failures - m.cg_failures_reported;
  m.cg_failures_reported = m.counters.cg_failures;
  const auto& fluid = m.fluid_since_frame;
  if (fluid.steps > 0) st.density_error_average = fluid.error_sum / static_cast<double>(fluid.steps);
  st.density_error_max = fluid.max_error;
  st.pressure_iterations = fluid.iterations;
  m.fluid_since_frame = {};
  return st;
}

// ---- a host program steering the run ---------------------------------------------------

namespace {

// Slots of `ids` (checked: live, distinct, one value each, finite). Throws
// Error(BadInput) naming the call, before anything is changed.
std::vector<std::int64_t> slots_of(const char* call, const std::vector<std::int64_t>& slot_id,
                                   const std::vector<std::int64_t>& ids, const std::vector<Vec3>& values) {
  if (ids.size() != values.size())
    throw Error(ExitCode::BadInput, fmt::format("{}: {} ids but {} values", call, ids.size(), values.size()));
  const std::vector<std::pair<std::int64_t, std::int64_t>> live = live_by_id(slot_id);  // (id, slot), ascending id
  std::vector<std::int64_t> slots;
  std::vector<bool> seen(slot_id.size(), false);
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const auto it = std::lower_bound(live.begin(), live.end(), std::make_pair(ids[k], std::int64_t{-1}));
    if (it == live.end() || it->first != ids[k])
      throw Error(ExitCode::BadInput, fmt::format("{}: no live particle with id {}", call, ids[k]));
    if (seen[static_cast<std::size_t>(it->second)])
      throw Error(ExitCode::BadInput, fmt::format("{}: id {} given twice", call, ids[k]));
    for (double x : values[k])
      if (!std::isfinite(x)) throw Error(ExitCode::BadInput, fmt::format("{}: non-finite value for id {}", call, ids[k]));
    seen[static_cast<std::size_t>(it->second)] = true;
    slots.push_back(it->second);
  }
  return slots;
}

}  // namespace

void Simulation::set_positions(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& positions) {
  Impl& m = *impl_;
  m.settle_queued_check();
  m.sync_slots();
  const auto slots = slots_of("set_positions", m.slots.slot_id(), ids, positions);
  auto host = m.download_state();
  for (std::size_t k = 0; k < slots.size(); ++k)
    for (std::size_t c = 0; c < 3; ++c) host[static_cast<std::size_t>(slots[k])][c] = positions[k][c];
  m.backend->upload(*m.state, host);
  m.backend->restart_cloth_paths(*m.state);  // a move, not a step: nothing to sweep
  m.stepper->invalidate_cache();
  if (m.contacts) m.run_broad_phase();  // the grid must match the moved particles
}

void Simulation::set_velocities(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& velocities) {
  Impl& m = *impl_;
  m.settle_queued_check();
  m.sync_slots();
  const auto slots = slots_of("set_velocities", m.slots.slot_id(), ids, velocities);
  auto host = m.download_state();
  for (std::size_t k = 0; k < slots.size(); ++k) {
    const auto s = static_cast<std::size_t>(slots[k]);
    if (host[s][3] == 0.0) continue;  // pinned: inverse mass 0, velocity stays zero
    for (std::size_t c = 0; c < 3; ++c) host[static_cast<std::size_t>(m.n) + s][c] = velocities[k][c];
  }
  m.backend->upload(*m.state, host);
  m.stepper->invalidate_cache();
  // A kept grid was checked against the old speeds' reach: build it afresh.
  if (m.contacts && m.layout.grid_margin > 0.0) m.run_broad_phase();
}

void Simulation::set_states(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& positions,
                            const std::vector<Vec3>& velocities) {
  Impl& m = *impl_;
  m.settle_queued_check();
  m.sync_slots();
  const auto slots = slots_of("set_states", m.slots.slot_id(), ids, positions);
  slots_of("set_states", m.slots.slot_id(), ids, velocities);  // checked before anything changes
  auto host = m.download_state();
  for (std::size_t k = 0; k < slots.size(); ++k) {
    const auto s = static_cast<std::size_t>(slots[k]);
    for (std::size_t c = 0; c < 3; ++c) host[s][c] = positions[k][c];
    if (host[s][3] == 0.0) continue;  // pinned: velocity stays zero
    for (std::size_t c = 0; c < 3; ++c) host[static_cast<std::size_t>(m.n) + s][c] = velocities[k][c];
  }
  m.backend->upload(*m.state, host);
  m.backend->restart_cloth_paths(*m.state);
  m.stepper->invalidate_cache();
  if (!m.contacts) return;
  // A kept grid (DEM with a skin) measures the moves since its build, whoever made them:
  // the check after a step applies as it is. Otherwise build it, as set_positions does.
  if (m.scene.contacts.model == ContactModel::Dem && m.grid && m.grid->margin() > 0.0)
    m.recheck_grid_after_moves();
  else
    m.run_broad_phase();
}

void Simulation::set_external_forces(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& forces) {
  Impl& m = *impl_;
  m.settle_queued_check();
  m.sync_slots();
  slots_of("set_external_forces", m.slots.slot_id(), ids, forces);
  if (!m.external) m.external = std::make_unique<ExternalForces>(*m.backend, m.slots);
  m.external->set(ids, forces);
}

}  // namespace drape
