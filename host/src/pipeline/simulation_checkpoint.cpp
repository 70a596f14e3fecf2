// Simulation::save_state / restore_state: see drape/simulation.hpp and
// host/src/output/checkpoint_file.hpp.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>

#include "output/checkpoint_file.hpp"
#include "pipeline/external_forces.hpp"
#include "pipeline/simulation_impl.hpp"

namespace drape {
namespace {

// Format 5 ("SIM5") appends, for adaptive steps, the step controller's state; a state
// before it restores the controller as a run starts it (the first steps after such a
// restore may differ from the run that saved it, then the controller has its history).
// Format 4 ("SIM4") appended the external forces (set_external_forces). Format 3
// ("SIM3") added, for scenes with contacts, the grid's build counters, the emitted
// particles' emitters and the grid's build positions; without contacts formats 1
// ("SIM1") and 2 (an interim "SIM2" of the same day) hold format 3's bytes. A state
// before format 4 restores with no external forces (it could not be saved with any).
constexpr std::uint32_t kStateTag = 0x53494d35;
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
  w.put_vector(m.slot_id);
  w.put_vector(m.layout.slot_mass);
  w.put_vector(m.layout.slot_inv_mass);
  w.put_vector(m.layout.desc.radius);
  w.put<std::int64_t>(m.live_end);
  w.put<std::int64_t>(m.last_contacts);
  w.put<double>(m.dt_nominal);
  w.put<double>(m.last_dt);
  w.put<std::int64_t>(m.step);
  w.put<double>(m.t);
  w.put<std::int64_t>(m.frames_written);
  w.put<std::int64_t>(m.steps_since_frame);
  w.put<std::uint8_t>(m.frame_is_due);
  w.put<std::uint8_t>(m.finished);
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
  if (m.contacts) {
    w.put<std::int64_t>(m.broad_phase_builds);
    w.put<std::int64_t>(m.broad_phase_builds_reported);
    // The live emitted particles' emitters (their slots move with the broad phase), by id.
    std::vector<std::int64_t> emitted;
    for (const auto& [id, emitter] : m.emitted_of) emitted.push_back(id);
    std::sort(emitted.begin(), emitted.end());
    std::vector<std::int64_t> emitters;
    for (const auto id : emitted) emitters.push_back(m.emitted_of.at(id));
    w.put_vector(emitted);
    w.put_vector(emitters);
  }
  if (m.grid_reference) {  // the grid is that of the last build's positions
    std::vector<Real4> reference;
    m.backend->download(*m.grid_reference, reference);
    w.put_vector(reference);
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
  if (m.controller) m.controller->save(w);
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
  if (tag != kStateTag && tag != kFormat4Tag && tag != kFormat3Tag && !before_contacts)
    r.fail("not a simulation state");
  const std::string backend = r.get_string();
  const auto precision = static_cast<Precision>(r.get<std::int32_t>());
  if (backend != m.backend->name() || precision != m.backend->precision())
    r.fail(fmt::format("saved on backend {} ({}), resumed on {} ({})", backend, to_string(precision),
                       m.backend->name(), to_string(m.backend->precision())));
  if (r.get<std::int64_t>() != m.n) r.fail("the slot count does not match the scene");
  const auto n = static_cast<std::size_t>(m.n);
  auto host = r.get_vector<Real4>();
  auto slot_id = r.get_vector<std::int64_t>();
  auto mass = r.get_vector<double>();
  auto inv_mass = r.get_vector<double>();
  auto radius = r.get_vector<double>();
  if (host.size() != 2 * n || slot_id.size() != n || mass.size() != m.layout.slot_mass.size() ||
      inv_mass.size() != m.layout.slot_inv_mass.size() || radius.size() != m.layout.desc.radius.size())
    r.fail("the per-slot arrays do not match the scene");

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
        if (slot_id[k] < 0 && radius[k] == m.layout.desc.radius[k]) continue;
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
  m.slot_id = std::move(slot_id);
  m.layout.slot_mass = std::move(mass);
  m.layout.slot_inv_mass = std::move(inv_mass);
  m.layout.desc.radius = std::move(radius);
  m.live_end = r.get<std::int64_t>();
  m.last_contacts = r.get<std::int64_t>();
  m.dt_nominal = r.get<double>();
  m.last_dt = r.get<double>();
  m.step = r.get<std::int64_t>();
  m.t = r.get<double>();
  m.frames_written = r.get<std::int64_t>();
  m.steps_since_frame = r.get<std::int64_t>();
  m.frame_is_due = r.get<std::uint8_t>() != 0;
  m.finished = r.get<std::uint8_t>() != 0;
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
  if (m.contacts) {
    const auto builds = r.get<std::int64_t>();
    const auto reported = r.get<std::int64_t>();
    const auto emitted = r.get_vector<std::int64_t>();
    const auto emitters = r.get_vector<std::int64_t>();
    if (emitted.size() != emitters.size() ||
        m.live_end != m.layout.declared + static_cast<std::int64_t>(emitted.size()))
      r.fail("the emitted particles do not match their emitters");
    m.emitted_of.clear();
    for (std::size_t k = 0; k < emitted.size(); ++k) {
      if (emitters[k] < 0 || emitters[k] >= static_cast<std::int64_t>(m.scene.emitters.size()))
        r.fail("an emitted particle names an emitter the scene does not have");
      m.emitted_of[emitted[k]] = static_cast<std::int32_t>(emitters[k]);
    }
    if (m.grid_reference) {
      const auto reference = r.get_vector<Real4>();
      if (reference.size() != 2 * n) r.fail("the grid's reference positions do not match the scene");
      m.backend->upload(*m.state, reference);
      m.run_broad_phase();  // also copies the reference into grid_reference
      m.backend->upload(*m.state, host);
    } else {
      m.run_broad_phase();
    }
    m.broad_phase_builds = builds;  // the rebuild above is not one of the run's
    m.broad_phase_builds_reported = reported;
  }
  std::vector<std::int64_t> force_ids;
  std::vector<Vec3> forces;
  if (tag == kStateTag || tag == kFormat4Tag) {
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
  if (m.controller) {
    if (tag == kStateTag)
      m.controller->restore(r);
    else
      m.controller = std::make_unique<StepController>(m.stepper->error_order());
  }
  if (!r.at_end()) r.fail("unexpected bytes after the simulation state");
  // What was saved replaces the forces set before (none, from an older format).
  if (!m.external && !force_ids.empty())
    m.external = std::make_unique<ExternalForces>(*m.backend, m.layout, m.slot_id);
  if (m.external) m.external->set(force_ids, forces);
  m.stepper->invalidate_cache();
  if (cache) m.stepper->restore_cache(*cache);
}

}  // namespace drape
