// Host-side bookkeeping of emitters: when each emission happens, which slot it takes,
// which id it gets, and when it dies. Everything here is known on the host without
// reading the device back (deaths are emission time + lifetime), so emission costs one
// small upload per step. Emission k of an emitter of rate r happens at t = (k + 1) / r.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "backends/backend.hpp"
#include "drape/scene.hpp"
#include "output/checkpoint_file.hpp"

namespace drape {

class EmissionSchedule {
 public:
  // Emitter e owns slots [first_slot + Σ_{f<e} max_f, ... + max_e). With assign_slots
  // false (contacts on: the broad phase reorders slots) no slot is chosen here: spawn
  // records come with slot −1 for the pipeline to fill, and deaths are known by id only.
  EmissionSchedule(const std::vector<Emitter>& emitters, std::int64_t first_slot, std::int64_t first_id,
                   bool assign_slots = true);

  struct Update {
    std::vector<std::int32_t> killed;      // slots (assign_slots only)
    std::vector<std::int64_t> killed_ids;  // ascending
    std::vector<SpawnRecord> spawned;
    std::vector<std::int64_t> spawned_ids;  // parallel to spawned
    bool empty() const { return killed_ids.empty() && spawned.empty(); }
  };

  // Deaths and births in (t0, t1], births in emission order (time, then emitter).
  Update advance(double t0, double t1);

  std::int64_t slot_count() const { return slot_count_; }
  std::int64_t live_count() const;

  // Checkpoints: next emission index per emitter, live queues, free slots, next id.
  void save(ByteWriter& out) const;
  void restore(ByteReader& in);  // on a schedule built from the same emitters

 private:
  struct Live {
    std::int32_t slot;
    std::int64_t id;
    double death;
  };
  struct State {
    Emitter emitter;
    std::uint64_t next_index = 0;
    std::deque<Live> live;  // in emission (= death) order
    std::vector<std::int32_t> free_slots;  // lowest slot at the back
  };
  std::vector<State> states_;
  std::int64_t next_id_;
  bool assign_slots_ = true;
  std::int64_t slot_count_ = 0;
};

}  // namespace drape
