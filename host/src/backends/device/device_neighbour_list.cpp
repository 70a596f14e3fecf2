// DeviceBackend: the DEM neighbour list (dr_neighbour_list_entry in kernels/common/
// dr_contacts.h). Built at each broad phase once the pipeline has shown that it keeps a
// skin (it asks max_motion every step), and passed to a force evaluation only for a state
// the list is known to hold for: the state it was built from, or one that max_motion
// measured against a copy of that state and found within half the cell of it. Every other
// state (a stage of a multi-stage integrator, an upload, a state after an emission) gets
// the 27-cell scan, which gives the same contacts in the same order.
#include <algorithm>
#include <cmath>

#include "backends/device/device_backend.hpp"

namespace drape::device {

using K = KernelId;

void DeviceBackend::init_neighbour_list(const SystemDesc& desc) {
  nbr_ = Buffer();
  nbr_cap_ = 0;
  nbr_built_ = false;
  skin_seen_ = false;
  listed_passes_ = 0;
  list_state_stamp_ = list_ref_stamp_ = list_holds_stamp_ = 0;
  if (!c_.enabled || !c_.dem || !c_.neighbour_list || c_.mode == DR_BROAD_BRUTE || c_.m == 0) return;
  double r_min = 0.0, r_max = 0.0;
  const auto take = [&](double r) {
    if (!(r > 0.0)) return;
    r_min = r_min > 0.0 ? std::min(r_min, r) : r;
    r_max = std::max(r_max, r);
  };
  for (std::size_t s = static_cast<std::size_t>(c_.b); s < desc.radius.size(); ++s) take(desc.radius[s]);
  for (const Emitter& e : desc.emitters) take(e.radius);
  if (!(r_min > 0.0)) return;
  list_r_max_ = r_max;
  // Spheres of radius r_min that do not overlap fill at most 74% of the ball of radius
  // cell + r_min around one of them: the row length that holds every partner of a packed
  // system. Overlapping spheres can exceed it; their rows overflow and scan the cells.
  const double ratio = (c_.cell_size + r_min) / r_min;
  const double bound = std::ceil(0.74 * ratio * ratio * ratio);
  nbr_cap_ = static_cast<std::int64_t>(std::clamp(bound, 8.0, 48.0));
  nbr_ = buffer(static_cast<std::size_t>((1 + nbr_cap_) * c_.m) * sizeof(std::int32_t), "neighbour list");
}

void DeviceBackend::invalidate_neighbour_list() {
  nbr_built_ = false;
  list_state_stamp_ = list_ref_stamp_ = list_holds_stamp_ = 0;
}

void DeviceBackend::build_neighbour_list(const DeviceVector& state) {
  invalidate_neighbour_list();
  if (nbr_cap_ == 0 || !skin_seen_) return;
  const DeviceArray& s = state_of(state);
  // A little above the cell: rounding in the build's distances never drops a pair the
  // holding test (max_motion) counts on.
  const double cut = c_.cell_size * (1.0 + 1e-3);
  launch(K::dr_neighbour_list, c_.m, n_, s.buf, or_dummy(cells_), or_dummy(start_), or_dummy(end_), grid_args(),
         RealArg{cut}, nbr_cap_, nbr_);
  nbr_built_ = true;
  list_state_stamp_ = state.stamp();
}

void DeviceBackend::note_copy(const DeviceVector& dst, const DeviceVector& src) {
  if (nbr_built_ && src.stamp() == list_state_stamp_) list_ref_stamp_ = dst.stamp();
}

void DeviceBackend::note_motion(const DeviceVector& state, const DeviceVector& reference, double moved) {
  skin_seen_ = true;
  // Two spheres each within (cell − r_max) / 2 of their build positions were farther
  // apart than the cell at the build unless listed, so they cannot touch now.
  if (nbr_built_ && reference.stamp() == list_ref_stamp_ && moved + list_r_max_ <= 0.5 * c_.cell_size)
    list_holds_stamp_ = state.stamp();
}

ListArgs DeviceBackend::list_for(const DeviceVector& state) const {
  const bool holds = nbr_built_ && (state.stamp() == list_state_stamp_ || state.stamp() == list_holds_stamp_);
  if (!holds) return ListArgs{dummy_.get(), 0};
  ++listed_passes_;
  return ListArgs{nbr_.get(), nbr_cap_};
}

}  // namespace drape::device
