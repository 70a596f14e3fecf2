#include "pipeline/emission_schedule.hpp"

#include <algorithm>
#include <tuple>

namespace drape {
namespace {

// Emission times are (k + 1) / rate; compare with a relative tolerance so that an
// emission landing exactly on a step boundary belongs to the step that ends there.
bool at_or_before(double t, double limit) { return t <= limit + 1e-12 * std::max(1.0, std::abs(limit)); }

}  // namespace

EmissionSchedule::EmissionSchedule(const std::vector<Emitter>& emitters, std::int64_t first_slot,
                                   std::int64_t first_id, bool assign_slots)
    : next_id_(first_id), assign_slots_(assign_slots) {
  std::int64_t base = first_slot;
  for (const Emitter& e : emitters) {
    State s;
    s.emitter = e;
    for (std::int64_t k = e.max_particles - 1; k >= 0; --k) s.free_slots.push_back(static_cast<std::int32_t>(base + k));
    base += e.max_particles;
    slot_count_ += e.max_particles;
    states_.push_back(std::move(s));
  }
}

std::int64_t EmissionSchedule::live_count() const {
  std::int64_t n = 0;
  for (const auto& s : states_) n += static_cast<std::int64_t>(s.live.size());
  return n;
}

void EmissionSchedule::save(ByteWriter& out) const {
  out.put<std::uint64_t>(states_.size());
  for (const auto& s : states_) {
    out.put<std::uint64_t>(s.next_index);
    out.put<std::uint64_t>(s.live.size());
    for (const Live& l : s.live) {
      out.put<std::int32_t>(l.slot);
      out.put<std::int64_t>(l.id);
      out.put<double>(l.death);
    }
    out.put_vector(s.free_slots);
  }
  out.put<std::int64_t>(next_id_);
}

void EmissionSchedule::restore(ByteReader& in) {
  if (in.get<std::uint64_t>() != states_.size()) in.fail("the emitters do not match the scene");
  for (auto& s : states_) {
    s.next_index = in.get<std::uint64_t>();
    const auto live = in.get<std::uint64_t>();
    s.live.clear();
    for (std::uint64_t k = 0; k < live; ++k) {
      Live l{};
      l.slot = in.get<std::int32_t>();
      l.id = in.get<std::int64_t>();
      l.death = in.get<double>();
      s.live.push_back(l);
    }
    s.free_slots = in.get_vector<std::int32_t>();
  }
  next_id_ = in.get<std::int64_t>();
}

EmissionSchedule::Update EmissionSchedule::advance(double /*t0*/, double t1) {
  Update up;
  for (auto& s : states_)
    while (!s.live.empty() && at_or_before(s.live.front().death, t1)) {
      if (assign_slots_) {
        up.killed.push_back(s.live.front().slot);
        s.free_slots.push_back(s.live.front().slot);
      }
      up.killed_ids.push_back(s.live.front().id);
      s.live.pop_front();
    }
  std::sort(up.killed_ids.begin(), up.killed_ids.end());
  // Keep the free lists lowest-slot-last so reuse is deterministic and compact.
  for (auto& s : states_) std::sort(s.free_slots.begin(), s.free_slots.end(), std::greater<>());

  struct Birth {
    double time;
    std::int32_t emitter;
    std::uint64_t index;
  };
  std::vector<Birth> births;
  for (std::size_t e = 0; e < states_.size(); ++e) {
    State& s = states_[e];
    for (;;) {
      const double t = static_cast<double>(s.next_index + 1) / s.emitter.rate;
      if (!at_or_before(t, t1)) break;
      births.push_back({t, static_cast<std::int32_t>(e), s.next_index});
      ++s.next_index;
    }
  }
  std::stable_sort(births.begin(), births.end(), [](const Birth& a, const Birth& b) {
    return std::tie(a.time, a.emitter) < std::tie(b.time, b.emitter);
  });
  for (const Birth& b : births) {
    State& s = states_[static_cast<std::size_t>(b.emitter)];
    const double death = b.time + s.emitter.lifetime;
    if (at_or_before(death, t1)) continue;  // born and dead within this step
    // max_particles alive: this emission is skipped
    if (assign_slots_ ? s.free_slots.empty() : static_cast<std::int64_t>(s.live.size()) >= s.emitter.max_particles)
      continue;
    std::int32_t slot = -1;
    if (assign_slots_) {
      slot = s.free_slots.back();
      s.free_slots.pop_back();
    }
    const std::int64_t id = next_id_++;
    s.live.push_back({slot, id, death});
    up.spawned.push_back({slot, b.emitter, b.index, id});
    up.spawned_ids.push_back(id);
  }
  return up;
}

}  // namespace drape
