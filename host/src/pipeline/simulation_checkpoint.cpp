// Simulation::save_state / restore_state: see drape/simulation.hpp and
// host/src/output/checkpoint_file.hpp.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <utility>
#include <vector>

#include "output/checkpoint_file.hpp"
#include "pipeline/external_forces.hpp"
#include "pipeline/simulation_impl.hpp"

namespace drape {
namespace {

// Format 6 ("SIM6") appends implicit Euler's warm-start guess (the last solve's Δv and
// its step), so that a resumed run starts its next solve where the saved run would; a
// state before it restores with no guess (the next solve starts from zero, the run then
// differs in rounding from the one that saved it). Format 5 ("SIM5") appends, for adaptive steps, the step controller's state; a state
// before it restores the controller as a run starts it (the first steps after such a
// restore may differ from the run that saved it, then the controller has its history).
// Format 4 ("SIM4") appended the external forces (set_external_forces). Format 3
// ("SIM3") added, for scenes with contacts, the grid's build counters, the emitted
// particles' emitters and the grid's build positions; without contacts formats 1
// ("SIM1") and 2 (an interim "SIM2" of the same day) hold format 3's bytes. A state
// before format 4 restores with no external forces (it could not be saved with any).
constexpr std::uint32_t kStateTag = 0x53494d36;
constexpr std::uint32_t kFormat5Tag = 0x53494d35;
constexpr std::uint32_t kFormat4Tag = 0x53494d34;
constexpr std::uint32_t kFormat3Tag = 0x53494d33;
constexpr std::uint32_t kBeforeContactsTags[] = {0x53494d31, 0x53494d32};

}  // namespace

std::string Simulation::save_state() const {
  impl_->settle_queued_check();  // never save a state the check has not passed
  impl_->sync_slots();           // contacts: the slots' ids and radii in the broad phase's order
  const Impl& m = *impl_;
  ByteWriter w;
  w.put(kStateTag);
  w.put_string(m.backend->name());
  w.put<std::int32_t>(static_cast<std::int32_t>(m.backend->precision()));
  w.put<std::int64_t>(m.n);
  w.put_vector(m.download_state());
  m.slots.save(w);
  w.put<std::int64_t>(m.last_contacts);
  m.time.save(w);
  w.put<std::int64_t>(m.counters.force_evaluations);
  w.put<std::int64_t>(m.counters.cg_iterations);
  w.put<double>(m.counters.cg_residual);
  w.put<std::int64_t>(m.counters.cg_failures);
  w.put<std::int64_t>(m.cg_iterations_reported);
  w.put<std::int64_t>(m.cg_failures_reported);
  w.put<double>(m.cg_residual_since_frame);
  w.put<std::uint8_t>(m.stepper->cache_valid());
  if (m.stepper->cache_valid()) {
    std::vector<Real4> k;
    m.backend->download(m.stepper->cached_derivative(), k);
    w.put_vector(k);
  }
  w.put<std::uint8_t>(m.emission != nullptr);
  if (m.emission) m.emission->save(w);
  if (m.grid) {
    const GridSchedule::Counters builds = m.grid->counters();
    w.put<std::int64_t>(builds.builds);
    w.put<std::int64_t>(builds.reported);
    m.slots.save_emitted(w);
    if (m.grid->reference()) {  // the grid is that of the last build's positions
      std::vector<Real4> reference;
      m.backend->download(*m.grid->reference(), reference);
      w.put_vector(reference);
    }
  }
  // External forces by id (slots move with the broad phase and with emission).
  std::vector<std::int64_t> force_ids;
  std::vector<double> forces;
  if (m.external)
    for (const auto& [id, f] : m.external->by_id()) {
      force_ids.push_back(id);
      forces.insert(forces.end(), f.begin(), f.end());
    }
  w.put_vector(force_ids);
  w.put_vector(forces);
  m.time.save_controller(w);
  w.put<std::uint8_t>(m.stepper->has_guess());
  if (m.stepper->has_guess()) {
    std::vector<Real4> dv;
    m.backend->download(m.stepper->guess(), dv);
    w.put<double>(m.stepper->guess_step());
    w.put_vector(dv);
  }
  return w.bytes();
}

void Simulation::restore_state(const std::string& bytes) {
  Impl& m = *impl_;
  m.discard_queued_check();  // it was about the state being replaced
  ByteReader r(bytes, "state");
  const auto tag = r.get<std::uint32_t>();
  const bool before_contacts = std::find(std::begin(kBeforeContactsTags), std::end(kBeforeContactsTags), tag) !=
                               std::end(kBeforeContactsTags);
  if (before_contacts && m.contacts)
    r.fail("saved by an older drape (a state format before the contacts' grid and emitters were captured); start "
           "the run again from its scene");
  if (tag != kStateTag && tag != kFormat5Tag && tag != kFormat4Tag && tag != kFormat3Tag && !before_contacts)
    r.fail("not a simulation state");
  const std::string backend = r.get_string();
  const auto precision = static_cast<Precision>(r.get<std::int32_t>());
  if (backend != m.backend->name() || precision != m.backend->precision())
    r.fail(fmt::format("saved on backend {} ({}), resumed on {} ({})", backend, to_string(precision),
                       m.backend->name(), to_string(m.backend->precision())));
  if (r.get<std::int64_t>() != m.n) r.fail("the slot count does not match the scene");
  const auto n = static_cast<std::size_t>(m.n);
  auto host = r.get_vector<Real4>();
  SlotMap::Saved saved = m.slots.read(r);
  if (host.size() != 2 * n) r.fail("the per-slot arrays do not match the scene");
  const std::vector<std::int64_t>& slot_id = saved.slot_id;
  const std::vector<double>& radius = saved.radius;

  // The device keeps a per-slot radius and id for emitted particles: replay a spawn into
  // every emitter slot that was ever used (its radius changed or it is live), then kill
  // the dead ones; the state upload below overwrites what spawn wrote. (With contacts the
  // emitted particles sit anywhere in the sortable range: the backend takes the saved ids
  // and radii of every slot below instead.)
  if (m.emission && !m.contacts) {
    std::vector<SpawnRecord> records;
    std::vector<std::int32_t> dead;
    std::int64_t base = m.layout.declared;
    for (std::size_t e = 0; e < m.scene.emitters.size(); ++e) {
      const std::int64_t count = m.scene.emitters[e].max_particles;
      for (std::int64_t s = base; s < base + count && s < m.n; ++s) {
        const auto k = static_cast<std::size_t>(s);
        if (slot_id[k] < 0 && radius[k] == m.slots.radius()[k]) continue;
        SpawnRecord rec;
        rec.slot = static_cast<std::int32_t>(s);
        rec.emitter = static_cast<std::int32_t>(e);
        rec.id = slot_id[k];
        records.push_back(rec);
        if (slot_id[k] < 0) dead.push_back(rec.slot);
      }
      base += count;
    }
    if (!records.empty()) m.backend->spawn(*m.state, records);
    if (!dead.empty()) m.backend->kill(*m.state, dead);
  }
  if (m.contacts) {
    // The broad phase had reordered the free particles: the device takes the saved order
    // of ids and radii (the grid is rebuilt below, from the restored positions).
    SystemDesc desc = m.layout.desc;
    desc.slot_id = slot_id;
    desc.radius = radius;
    m.backend->initialize(desc);
  }
  m.backend->upload(*m.state, host);
  m.slots.adopt(std::move(saved));
  m.last_contacts = r.get<std::int64_t>();
  m.time.restore(r);
  m.counters.force_evaluations = r.get<std::int64_t>();
  m.counters.cg_iterations = r.get<std::int64_t>();
  m.counters.cg_residual = r.get<double>();
  m.counters.cg_failures = r.get<std::int64_t>();
  m.cg_iterations_reported = r.get<std::int64_t>();
  m.cg_failures_reported = r.get<std::int64_t>();
  m.cg_residual_since_frame = r.get<double>();
  std::optional<std::vector<Real4>> cache;
  if (r.get<std::uint8_t>()) {
    cache = r.get_vector<Real4>();
    if (cache->size() != 2 * n) r.fail("the cached derivative does not match the scene");
  }
  const bool has_emission = r.get<std::uint8_t>() != 0;
  if (has_emission != (m.emission != nullptr)) r.fail("the emitters do not match the scene");
  if (m.emission) m.emission->restore(r);
  // The grid is built again from the positions it was built from (the saved reference
  // where one is kept: a skin, or stages that move particles after the build; otherwise
  // the state itself, built at the end of every step). Those are in the order the broad
  // phase sorted them into, so the stable sort keeps every slot where it is and the run
  // goes on as it would have.
  if (m.grid) {
    GridSchedule::Counters builds;
    builds.builds = r.get<std::int64_t>();
    builds.reported = r.get<std::int64_t>();
    m.slots.restore_emitted(r);
    if (m.grid->reference()) {
      const auto reference = r.get_vector<Real4>();
      if (reference.size() != 2 * n) r.fail("the grid's reference positions do not match the scene");
      m.backend->upload(*m.state, reference);
      m.run_broad_phase();  // also copies the reference into the grid's
      m.backend->upload(*m.state, host);
    } else {
      m.run_broad_phase();
    }
    m.grid->set_counters(builds);  // the rebuild above is not one of the run's
  }
  std::vector<std::int64_t> force_ids;
  std::vector<Vec3> forces;
  if (tag == kStateTag || tag == kFormat5Tag || tag == kFormat4Tag) {
    force_ids = r.get_vector<std::int64_t>();
    const auto flat = r.get_vector<double>();
    if (flat.size() != 3 * force_ids.size()) r.fail("the external forces do not match their ids");
    for (std::size_t k = 0; k < force_ids.size(); ++k) {
      // Saved by ascending id (ExternalForces keeps them so), finite as set_external_forces
      // checked them. An id may name a particle that has died since it was set (forces on
      // dead particles are kept and skipped), so liveness is not asked for.
      if (k > 0 && force_ids[k] <= force_ids[k - 1]) r.fail("the external forces' ids are not ascending");
      if (!std::isfinite(flat[3 * k]) || !std::isfinite(flat[3 * k + 1]) || !std::isfinite(flat[3 * k + 2]))
        r.fail("an external force is not finite");
      forces.push_back({flat[3 * k], flat[3 * k + 1], flat[3 * k + 2]});
    }
  }
  if (tag == kStateTag || tag == kFormat5Tag)
    m.time.restore_controller(r);
  else
    m.time.restart_controller();
  std::optional<std::pair<double, std::vector<Real4>>> guess;
  if (tag == kStateTag && r.get<std::uint8_t>()) {
    const double h = r.get<double>();
    auto dv = r.get_vector<Real4>();
    if (dv.size() != n) r.fail("the implicit solve's saved guess does not match the scene");
    if (!(h > 0.0) || !std::isfinite(h)) r.fail("the implicit solve's saved guess has no valid step");
    if (m.scene.time.integrator != Integrator::ImplicitEuler) r.fail("saved by an implicit Euler run, resumed on another");
    guess.emplace(h, std::move(dv));
  }
  if (!r.at_end()) r.fail("unexpected bytes after the simulation state");
  // What was saved replaces the forces set before (none, from an older format).
  if (!m.external && !force_ids.empty())
    m.external = std::make_unique<ExternalForces>(*m.backend, m.slots);
  if (m.external) m.external->set(force_ids, forces);
  m.backend->restart_cloth_paths(*m.state);  // saved between steps: the next one sweeps from here
  m.stepper->invalidate_cache();
  if (cache) m.stepper->restore_cache(*cache);
  // Last: the grid's rebuild above forgets the guess, as a rebuild in the run would.
  m.stepper->forget_guess();
  if (guess) m.stepper->restore_guess(guess->second, guess->first);
}

}  // namespace drape
