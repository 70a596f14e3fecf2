#include "pipeline/external_forces.hpp"

#include <algorithm>

namespace drape {

void ExternalForces::set(const std::vector<std::int64_t>& ids, const std::vector<Vec3>& forces) {
  by_id_.clear();
  for (std::size_t k = 0; k < ids.size(); ++k) by_id_.emplace_back(ids[k], forces[k]);
  std::sort(by_id_.begin(), by_id_.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  stale_ = true;
  // Set between steps: no kick of a step is pending. (An advance() that threw inside an
  // adaptive trial leaves a half kick counted; a restore then sets the saved forces.)
  kicked_ = 0.0;
}

void ExternalForces::refresh(std::int64_t entries) {
  if (!stale_) return;
  const std::int64_t n = entries / 2;
  std::vector<Real4> host(static_cast<std::size_t>(entries), Real4{0, 0, 0, 0});
  for (std::int64_t s = 0; s < n; ++s) {
    const std::int64_t id = slots_.slot_id()[static_cast<std::size_t>(s)];
    if (id < 0) continue;
    const auto it = std::lower_bound(by_id_.begin(), by_id_.end(), id,
                                     [](const auto& entry, std::int64_t key) { return entry.first < key; });
    if (it == by_id_.end() || it->first != id) continue;
    // The per-slot inverse mass (0: pinned), kept in step with the ids by the pipeline.
    const double w = slots_.inv_mass()[static_cast<std::size_t>(s)];
    Real4& a = host[static_cast<std::size_t>(n + s)];
    for (int k = 0; k < 3; ++k) a[static_cast<std::size_t>(k)] = it->second[static_cast<std::size_t>(k)] * w;
  }
  if (!acceleration_ || acceleration_->size() != entries) acceleration_ = backend_.allocate(entries);
  backend_.upload(*acceleration_, host);
  stale_ = false;
}

void ExternalForces::kick(DeviceVector& state, double h) {
  // Positions part of the acceleration vector is zero: only velocities change.
  backend_.combine(state, state, {h}, {acceleration_.get()});
}

bool ExternalForces::kick_first_half(DeviceVector& state, double h) {
  if (!active()) return false;
  refresh(state.size());
  const double missing = 0.5 * h - kicked_;
  if (missing == 0.0) return false;
  kick(state, missing);
  kicked_ = 0.5 * h;
  return true;
}

void ExternalForces::kick_second_half(DeviceVector& state, double h) {
  kicked_ = 0.0;
  if (!active()) return;
  refresh(state.size());
  kick(state, 0.5 * h);
}

}  // namespace drape
