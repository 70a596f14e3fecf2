// The spring links of the float32 gather regrouped for SIMD: slots in blocks of kLanes,
// and per block, link k of every lane side by side (an ELLPACK layout padded per block to
// the block's longest list). A padding entry links a slot to itself, which adds nothing
// (zero length: the gather's `len > 0` test drops it), so the gather needs no per-lane
// count test and loads a lane's link from a fixed place.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "cpu_reference/packed_links.hpp"

namespace drape::reference {

struct LaneLinks {
  static constexpr int kLanes = 8;
  std::vector<std::int64_t> first;  // per block: its links start at links[first[b]]
  std::vector<std::int32_t> most;   // per block: the longest list (links per lane)
  std::vector<PackedLink> links;    // per block, most × kLanes entries, lane-minor

  bool empty() const { return first.empty(); }

  // From the CSR lists (offsets, packed) of slots [0, n).
  static LaneLinks build(std::int64_t n, const std::int64_t* offsets, const std::vector<PackedLink>& packed) {
    LaneLinks L;
    if (n == 0 || packed.empty()) return L;
    const std::int64_t blocks = (n + kLanes - 1) / kLanes;
    L.first.resize(static_cast<std::size_t>(blocks));
    L.most.resize(static_cast<std::size_t>(blocks));
    for (std::int64_t b = 0; b < blocks; ++b) {
      std::int32_t most = 0;
      for (int l = 0; l < kLanes; ++l) {
        const std::int64_t i = kLanes * b + l;
        if (i < n) most = std::max(most, static_cast<std::int32_t>(offsets[i + 1] - offsets[i]));
      }
      L.first[static_cast<std::size_t>(b)] = static_cast<std::int64_t>(L.links.size());
      L.most[static_cast<std::size_t>(b)] = most;
      for (std::int32_t k = 0; k < most; ++k)
        for (int l = 0; l < kLanes; ++l) {
          // A lane past the last slot stands in for the last slot, as spring_forces4 does.
          const std::int64_t i = std::min<std::int64_t>(kLanes * b + l, n - 1);
          const bool real = kLanes * b + l < n && k < offsets[i + 1] - offsets[i];
          L.links.push_back(real ? packed[static_cast<std::size_t>(offsets[i] + k)]
                                 : PackedLink{static_cast<std::int32_t>(i), 0});
        }
    }
    return L;
  }
};

// Whether this CPU runs spring_forces8_avx2 (checked once).
bool cpu_has_avx2();

// The float32 spring sums of slots 8b .. 8b + 7 over their links, lane by lane exactly
// as spring_forces4 / spring_force() (same IEEE operations in the same order, no fused
// multiply-add), with 8-wide AVX vectors. force[c][l]: component c of slot 8b + l.
void spring_forces8_avx2(const Vec4Of<float>* s, std::int64_t n, const LaneLinks& L, const LinkParams<float>* params,
                         std::int64_t b, float force[3][8]);

}  // namespace drape::reference
