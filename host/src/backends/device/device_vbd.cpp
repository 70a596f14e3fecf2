// DeviceBackend: VBD (kernels/common/dr_vbd.h). The slots are coloured once, greedily in
// slot order over the spring graph (each slot takes the smallest colour none of its
// lower-numbered neighbours has), so no two ends of a spring share a colour; a sweep is
// then one launch a colour, in colour order, which is the Gauss–Seidel order of the cpu
// reference (cpu_reference/vbd_solve.hpp colours the same way).
#include <algorithm>
#include <cstdint>
#include <vector>

#include "backends/device/device_backend.hpp"

namespace drape::device {

using K = KernelId;

void DeviceBackend::init_vbd(const SystemDesc& desc) {
  const std::int64_t n = desc.capacity;
  std::vector<std::int32_t> colour(static_cast<std::size_t>(n), 0);
  std::vector<std::int64_t> taken;  // taken[c] == i: a neighbour of slot i has colour c
  std::int32_t colours = n > 0 ? 1 : 0;
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t k = desc.link_offsets[i]; k < desc.link_offsets[i + 1]; ++k) {
      const std::int64_t j = desc.links[static_cast<std::size_t>(k)].other;
      if (j >= i) continue;
      const auto c = static_cast<std::size_t>(colour[static_cast<std::size_t>(j)]);
      if (taken.size() <= c) taken.resize(c + 1, -1);
      taken[c] = i;
    }
    std::int32_t c = 0;
    while (static_cast<std::size_t>(c) < taken.size() && taken[static_cast<std::size_t>(c)] == i) ++c;
    colour[static_cast<std::size_t>(i)] = c;
    colours = std::max(colours, c + 1);
  }
  vbd_starts_.assign(static_cast<std::size_t>(colours) + 1, 0);
  for (std::int32_t c : colour) ++vbd_starts_[static_cast<std::size_t>(c) + 1];
  for (std::size_t c = 1; c < vbd_starts_.size(); ++c) vbd_starts_[c] += vbd_starts_[c - 1];
  std::vector<std::int32_t> slots(static_cast<std::size_t>(n));
  std::vector<std::int64_t> next(vbd_starts_.begin(), vbd_starts_.end() - 1);
  for (std::int64_t i = 0; i < n; ++i)
    slots[static_cast<std::size_t>(next[static_cast<std::size_t>(colour[static_cast<std::size_t>(i)])]++)] =
        static_cast<std::int32_t>(i);
  vbd_slots_ = buffer_of(slots.data(), slots.size() * sizeof(std::int32_t), "vbd colour slots");
}

std::int64_t DeviceBackend::vbd_colours() const {
  return vbd_starts_.empty() ? 0 : static_cast<std::int64_t>(vbd_starts_.size()) - 1;
}

void DeviceBackend::vbd_sweep(const DeviceVector& start, const DeviceVector& target, DeviceVector& state,
                              double h) {
  const DeviceArray& s0 = state_of(start);
  const DeviceArray& y = state_of(target);
  DeviceArray& s = state_of(state);
  if (n_ == 0) return;
  for (std::size_t c = 0; c + 1 < vbd_starts_.size(); ++c) {
    const std::int64_t first = vbd_starts_[c], count = vbd_starts_[c + 1] - first;
    if (count > 0)
      launch(K::dr_vbd_sweep, count, count, vbd_slots_, first, n_, s0.buf, y.buf, s.buf, RealArg{h}, offsets_,
             other_, params_);
  }
}

}  // namespace drape::device
