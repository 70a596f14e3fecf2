#include "pipeline/slot_map.hpp"

#include <algorithm>
#include <stdexcept>

namespace drape {

SlotMap::SlotMap(const SystemLayout& layout, const std::vector<Emitter>& emitters, bool reordered)
    : declared_(layout.declared),
      emitters_(emitters),
      reordered_(reordered),
      slot_id_(layout.desc.slot_id),
      mass_(layout.slot_mass),
      inv_mass_(layout.slot_inv_mass),
      radius_(layout.desc.radius),
      live_end_(layout.declared) {
  for (std::int64_t id = 0; id < layout.declared; ++id) {
    const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(id)]);
    id_mass_.push_back(layout.slot_mass[slot]);
    id_inv_mass_.push_back(layout.slot_inv_mass[slot]);
    id_radius_.push_back(layout.desc.radius[slot]);
  }
}

void SlotMap::sync(Backend& backend) {
  if (!reordered_ || !stale_) return;
  backend.download_ids(slot_id_);
  for (std::size_t k = 0; k < slot_id_.size(); ++k) {
    const std::int64_t id = slot_id_[k];
    double mass = 0.0, inv = 0.0, radius = 0.0;
    if (id >= 0 && id < declared_) {
      mass = id_mass_[static_cast<std::size_t>(id)];
      inv = id_inv_mass_[static_cast<std::size_t>(id)];
      radius = id_radius_[static_cast<std::size_t>(id)];
    } else if (id >= 0) {
      const Emitter& em = emitters_[static_cast<std::size_t>(emitted_of_.at(id))];
      mass = em.mass;
      inv = 1.0 / em.mass;
      radius = em.radius;
    }
    mass_[k] = mass;
    inv_mass_[k] = inv;
    radius_[k] = radius;
  }
  stale_ = false;
}

void SlotMap::forget_emitted(const std::vector<std::int64_t>& killed_ids) {
  for (auto id : killed_ids) emitted_of_.erase(id);
}

void SlotMap::place_births(std::vector<SpawnRecord>& records) {
  if (static_cast<std::int64_t>(records.size()) > free_slots())
    throw std::logic_error("emission: no free slot after compaction");
  for (auto& r : records) {
    r.slot = static_cast<std::int32_t>(live_end_++);
    emitted_of_[r.id] = r.emitter;
  }
}

void SlotMap::apply_fixed(const EmissionSchedule::Update& update) {
  for (auto s : update.killed) slot_id_[static_cast<std::size_t>(s)] = -1;
  for (std::size_t k = 0; k < update.spawned.size(); ++k) {
    const auto slot = static_cast<std::size_t>(update.spawned[k].slot);
    const Emitter& em = emitters_[static_cast<std::size_t>(update.spawned[k].emitter)];
    slot_id_[slot] = update.spawned_ids[k];
    mass_[slot] = em.mass;
    inv_mass_[slot] = 1.0 / em.mass;
    radius_[slot] = em.radius;
  }
}

void SlotMap::save(ByteWriter& out) const {
  out.put_vector(slot_id_);
  out.put_vector(mass_);
  out.put_vector(inv_mass_);
  out.put_vector(radius_);
  out.put<std::int64_t>(live_end_);
}

SlotMap::Saved SlotMap::read(ByteReader& in) const {
  Saved s;
  s.slot_id = in.get_vector<std::int64_t>();
  s.mass = in.get_vector<double>();
  s.inv_mass = in.get_vector<double>();
  s.radius = in.get_vector<double>();
  if (s.slot_id.size() != slot_id_.size() || s.mass.size() != mass_.size() || s.inv_mass.size() != inv_mass_.size() ||
      s.radius.size() != radius_.size())
    in.fail("the per-slot arrays do not match the scene");
  s.live_end = in.get<std::int64_t>();
  return s;
}

void SlotMap::adopt(Saved saved) {
  slot_id_ = std::move(saved.slot_id);
  mass_ = std::move(saved.mass);
  inv_mass_ = std::move(saved.inv_mass);
  radius_ = std::move(saved.radius);
  live_end_ = saved.live_end;
}

void SlotMap::save_emitted(ByteWriter& out) const {
  // By id: their slots move with the broad phase.
  std::vector<std::int64_t> emitted;
  for (const auto& [id, emitter] : emitted_of_) emitted.push_back(id);
  std::sort(emitted.begin(), emitted.end());
  std::vector<std::int64_t> emitters;
  for (const auto id : emitted) emitters.push_back(emitted_of_.at(id));
  out.put_vector(emitted);
  out.put_vector(emitters);
}

void SlotMap::restore_emitted(ByteReader& in) {
  const auto emitted = in.get_vector<std::int64_t>();
  const auto emitters = in.get_vector<std::int64_t>();
  if (emitted.size() != emitters.size() || live_end_ != declared_ + static_cast<std::int64_t>(emitted.size()))
    in.fail("the emitted particles do not match their emitters");
  emitted_of_.clear();
  for (std::size_t k = 0; k < emitted.size(); ++k) {
    if (emitters[k] < 0 || emitters[k] >= static_cast<std::int64_t>(emitters_.size()))
      in.fail("an emitted particle names an emitter the scene does not have");
    emitted_of_[emitted[k]] = static_cast<std::int32_t>(emitters[k]);
  }
}

}  // namespace drape
