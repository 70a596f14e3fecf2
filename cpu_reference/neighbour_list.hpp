// Verlet neighbour list of the cpu backend's DEM contacts: at each broad-phase build, every
// pair of live sortable slots closer than cell_size, found through the 27 cells around
// each sphere and stored once (lower position first) in sorted-slot order. Between builds
// the pipeline keeps every sphere within (cell_size − ri − rj)/2 of where it was built
// (Backend's contract for the grid), so every contact of any later state is in the list
// and a step tests only listed pairs instead of the 27 cells. A state beyond that (a stage
// state past the pipeline's estimate, or any caller's state: Backend still defines its
// contacts as the touching pairs of the 27 build-time cells) can touch pairs the list
// never held: neighbour_list_holds tells, and dem_forces then scans the cells.
#pragma once

#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/broad_phase.hpp"
#include "cpu_reference/cpu_vector.hpp"

namespace drape::reference {

// Pairs a build may keep, per live sphere on average, before it gives the list up (above
// the floor, so that small systems always keep theirs). Equal spheres that do not overlap
// have at most ~40 partners within a contact diameter plus the skin, and each stored pair
// takes ~20 bytes: a crushed pile of 10^6 spheres would otherwise need tens of GiB.
inline constexpr std::int64_t kMaxListedPartners = 64;
inline constexpr std::int64_t kListedPairsFloor = std::int64_t{1} << 20;

// Positions are relative to sortable_begin (position k is slot sortable_begin + k).
struct NeighbourList {
  // Pair p = (first[p], second[p]), first < second, sorted by first then second; the pairs
  // of position k as the lower one are [row[k], row[k + 1]) (CSR, m + 1 entries).
  std::vector<std::int32_t> first, second, row;
  // The pairs where k is the higher one, by ascending first: below[below_row[k] ..
  // below_row[k + 1]) are pair indices. With row, k's partners in ascending slot order.
  std::vector<std::int32_t> below, below_row;
  // x, y, z of each position at the build (NaN: dead then, in no cell and no pair).
  std::vector<double> built_at;
  bool built = false;  // since the last broad phase
  // The build found more pairs than kMaxListedPartners a sphere allow (spheres crushed into
  // each other, as a diverging run does): no pairs are kept, the cells are scanned instead
  // (the same contacts), and built_at still measures the motion since the build.
  bool overflowed = false;
  std::vector<std::vector<std::int32_t>> parts;  // the build's per-part partner buffers, kept for reuse
  std::int64_t pairs() const { return static_cast<std::int64_t>(first.size()); }
};

// Builds the list from the grid after grid_reorder (cells are slot ranges, g.cells the
// build-time cells) and the state s (positions [0, n), velocities [n, 2n)) it was built
// from. Deterministic: the same list for any number of threads.
// max_pairs: the budget (default: kMaxListedPartners a sphere, at least kListedPairsFloor);
// past it the list is marked overflowed and holds no pairs.
template <typename Real>
void build_neighbour_list(NeighbourList& nl, const CpuGrid& g, const ContactDesc& c, const Vec4Of<Real>* s,
                          std::int64_t n, std::int64_t max_pairs = -1);

// Whether the list holds every contact of the state s (positions [0, n), velocities
// [n, 2n)): each live sphere's radius plus how far it has moved since the build is at most
// cell_size / 2, so that a pair farther than cell_size apart at the build (not listed)
// cannot touch now; and no sphere that was dead at the build lives now. An overflowed list
// holds nothing.
template <typename Real>
bool neighbour_list_holds(const NeighbourList& nl, const ContactDesc& c, const Vec4Of<Real>* s, std::int64_t n,
                          const Real* radius);

}  // namespace drape::reference
