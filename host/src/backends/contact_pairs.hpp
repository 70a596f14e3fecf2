// Device backends list contacts as slot pairs; the interface speaks in ids. One place
// turns the slot pairs into sorted (smaller id, larger id) pairs for both GPU backends.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace drape {

template <typename SlotInt>
void slot_pairs_to_sorted_id_pairs(const std::vector<SlotInt>& pairs, const std::vector<std::int64_t>& ids,
                                   std::vector<std::array<std::int64_t, 2>>& id_pairs) {
  id_pairs.reserve(id_pairs.size() + pairs.size() / 2);
  for (std::size_t k = 0; k + 1 < pairs.size(); k += 2) {
    const std::int64_t a = ids[static_cast<std::size_t>(pairs[k])], b = ids[static_cast<std::size_t>(pairs[k + 1])];
    id_pairs.push_back({std::min(a, b), std::max(a, b)});
  }
  std::sort(id_pairs.begin(), id_pairs.end());
}

}  // namespace drape
