// Forces a host program applies to particles (Simulation::set_external_forces), kept on
// the device as accelerations per slot and applied as velocity kicks around each step.
//
// Why kicks and not a new Backend force term: every backend, integrator and the
// adaptive controller stay untouched, and the cost is one vector op per kick (no
// download). Half a kick before the step and half after (Strang splitting) is second
// order for every scheme, and exact for velocity Verlet when the scene's own forces do
// not depend on velocity: a constant force then integrates exactly like gravity.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "backends/backend.hpp"
#include "drape/scene.hpp"
#include "pipeline/slot_map.hpp"

namespace drape {

class ExternalForces {
 public:
  // Reads the slot map (ids, inverse masses: 0 for pinned) of the simulation that owns
  // it, which outlives it.
  ExternalForces(Backend& backend, const SlotMap& slots) : backend_(backend), slots_(slots) {}

  // Replaces all forces (N, by particle id), between steps. Empty: none. Ids must be
  // distinct; set_external_forces has checked that they are live (a restored checkpoint
  // may name particles that died after their force was set: they are skipped).
  void set(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& forces);
  bool active() const { return !by_id_.empty(); }
  // The forces set, by ascending id (what a checkpoint saves).
  const std::vector<std::pair<std::int64_t, Vec3>>& by_id() const { return by_id_; }

  // Emission reused slots: the per-slot accelerations are rebuilt before the next kick.
  void mark_slots_changed() { stale_ = true; }

  // Kicks velocities so that, within the current step of length h, the total kick so far
  // is h/2 (the first half of the Strang split); a rejected adaptive trial that shrinks h
  // calls it again and only the difference is applied. Returns whether it changed the
  // state (the stepper's cached derivative is then invalid).
  bool kick_first_half(DeviceVector& state, double h);
  // The second half kick of the accepted step h; ends the step.
  void kick_second_half(DeviceVector& state, double h);

 private:
  void refresh(std::int64_t entries);
  void kick(DeviceVector& state, double h);

  Backend& backend_;
  const SlotMap& slots_;
  std::vector<std::pair<std::int64_t, Vec3>> by_id_;  // ascending id
  std::unique_ptr<DeviceVector> acceleration_;       // state-sized: 0 for positions, F/m for velocities
  bool stale_ = true;
  double kicked_ = 0.0;  // kick time applied so far in the current step
};

}  // namespace drape
