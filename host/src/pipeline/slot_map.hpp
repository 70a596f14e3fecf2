// Which particle sits in which slot of the state vector, with the per-slot host copies of
// mass, inverse mass and radius that the stats, the snapshots and the external forces
// read. Without contacts a slot is a particle's for life (a declared id's is fixed,
// emission fills its emitter's free slots). With contacts the broad phase reorders the
// sortable range every step: the map is read back from the device's per-slot ids only
// when someone needs it (sync), and emitted particles take the first free slots after
// the live ones, [live_end, capacity).
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "backends/backend.hpp"
#include "drape/scene.hpp"
#include "output/checkpoint_file.hpp"
#include "pipeline/emission_schedule.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {

class SlotMap {
 public:
  // `reordered`: the scene has contacts (the broad phase moves particles between slots).
  // Reads the emitters' masses and radii from `emitters`, which outlives the map.
  SlotMap(const SystemLayout& layout, const std::vector<Emitter>& emitters, bool reordered);

  std::int64_t size() const { return static_cast<std::int64_t>(slot_id_.size()); }
  // Per slot: the particle id (-1: unused), its mass, inverse mass (0: pinned or unused)
  // and radius. With contacts valid after sync().
  const std::vector<std::int64_t>& slot_id() const { return slot_id_; }
  const std::vector<double>& mass() const { return mass_; }
  const std::vector<double>& inv_mass() const { return inv_mass_; }
  const std::vector<double>& radius() const { return radius_; }

  // ---- contacts: slots reordered on the device ------------------------------------
  // The device has reordered the slots (a sort, a kill or a spawn): the next sync reads
  // them back.
  void mark_stale() { stale_ = true; }
  // Re-reads the slot ids from the device and rebuilds the per-slot copies, if stale.
  void sync(Backend& backend);
  // After a sort: the live particles fill [0, live_end), the dead ones follow.
  void after_sort() { live_end_ = declared_ + static_cast<std::int64_t>(emitted_of_.size()); }
  std::int64_t free_slots() const { return size() - live_end_; }
  // Emission's deaths (by id) and births: each birth takes the next free slot.
  void forget_emitted(const std::vector<std::int64_t>& killed_ids);
  void place_births(std::vector<SpawnRecord>& records);

  // ---- without contacts: fixed slots -----------------------------------------------
  // Emission's deaths and births at the slots the schedule chose.
  void apply_fixed(const EmissionSchedule::Update& update);

  // ---- checkpoints --------------------------------------------------------------------
  // The per-slot arrays and live_end; with contacts also the live emitted particles'
  // emitters, by id (save_emitted).
  void save(ByteWriter& out) const;
  struct Saved {
    std::vector<std::int64_t> slot_id;
    std::vector<double> mass, inv_mass, radius;
    std::int64_t live_end = 0;
  };
  // Reads what save() wrote and checks it against this map's sizes (ByteReader::fail).
  Saved read(ByteReader& in) const;
  void adopt(Saved saved);
  void save_emitted(ByteWriter& out) const;
  void restore_emitted(ByteReader& in);

 private:
  std::int64_t declared_ = 0;
  const std::vector<Emitter>& emitters_;
  bool reordered_ = false;
  bool stale_ = false;
  std::vector<std::int64_t> slot_id_;
  std::vector<double> mass_, inv_mass_, radius_;
  std::int64_t live_end_ = 0;
  std::vector<double> id_mass_, id_inv_mass_, id_radius_;      // declared ids
  std::unordered_map<std::int64_t, std::int32_t> emitted_of_;  // live emitted id -> emitter
};

}  // namespace drape
