#include "pipeline/grid_schedule.hpp"

namespace drape {

GridSchedule::GridSchedule(Backend& backend, double margin, std::int64_t state_size, bool keep_reference)
    : backend_(backend), margin_(margin) {
  if (margin > 0.0 || keep_reference) reference_ = backend.allocate(state_size);
}

void GridSchedule::build(DeviceVector& state) {
  backend_.broad_phase(state);
  if (reference_) backend_.copy(*reference_, state);
  stale_ = false;
  ++builds_;
}

bool GridSchedule::still_exact(const DeviceVector& state, double dt_nominal) {
  if (margin_ <= 0.0 || stale_) return false;
  const auto [moved, speed] = backend_.max_motion(state, *reference_);
  return moved + 2.0 * dt_nominal * speed <= 0.5 * margin_;
}

std::int64_t GridSchedule::take_builds_since_report() {
  const std::int64_t since = builds_ - reported_;
  reported_ = builds_;
  return since;
}

}  // namespace drape
