// The cpu reference broad phase: a uniform grid by sorted cell keys over the sortable
// range of slots (see ContactDesc in backends/backend.hpp for keys and cell coordinates).
// Keys are sorted by a stable counting sort (the key range is at most a few times the
// particle count), cell start/end come from one pass over the sorted keys, and the slots
// are then reordered into key order so that every cell is a contiguous range of slots.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/cpu_vector.hpp"

namespace drape::reference {

using CellCoord = std::array<std::int32_t, 3>;

// Cell coordinates of a position (clamped to ±2^30; non-finite: 0), in the backend's
// precision so that every backend names the same cell.
template <typename Real>
CellCoord cell_of(const Vec4Of<Real>& x, const ContactDesc& c);

// Key of a cell (Grid: clamped into the dims; HashedGrid: hashed into the table).
std::uint32_t cell_key(const CellCoord& q, const ContactDesc& c);

// The distinct keys of the 27 cells around q, ascending (so that the cells' slot ranges,
// which follow key order after a reorder, are visited in ascending slot order).
int neighbour_keys(const CellCoord& q, const ContactDesc& c, std::uint32_t out[27]);

struct CpuGrid {
  // Per sortable position k (slot sortable_begin + k): its key and original index
  // (sorted by grid_sort), and its cell coordinates (permuted by grid_reorder).
  std::vector<std::uint32_t> keys;
  std::vector<std::int32_t> index;
  std::vector<CellCoord> cells;
  // Per key c: sorted positions [start[c], end[c]).
  std::vector<std::int32_t> start, end;
  bool built = false;  // grid_cells has run since initialize()

  // Scratch of the counting sort and the reorder.
  std::vector<std::uint32_t> sort_keys;
  std::vector<std::int32_t> sort_index;
  std::vector<std::int64_t> counts;
};

template <typename Real>
void grid_compute_keys(CpuGrid& g, const ContactDesc& c, const std::vector<Vec4Of<Real>>& state, std::int64_t capacity);
void grid_counting_sort(CpuGrid& g, const ContactDesc& c);
void grid_cell_ranges(CpuGrid& g, const ContactDesc& c);

// a[offset + k] = old a[offset + index[k]] for k in [0, index.size()).
template <typename T>
void permute_range(std::vector<T>& a, std::int64_t offset, const std::vector<std::int32_t>& index) {
  const auto m = static_cast<std::int64_t>(index.size());
  std::vector<T> tmp(a.begin() + offset, a.begin() + offset + m);
#pragma omp parallel for schedule(static) if (m >= 4096)
  for (std::int64_t k = 0; k < m; ++k) a[static_cast<std::size_t>(offset + k)] = tmp[static_cast<std::size_t>(index[static_cast<std::size_t>(k)])];
}

// Calls fn(j) for every candidate partner slot j != i of sortable slot i, in ascending
// slot order: the slots of the cells around i's build-time cell (grids), or every
// sortable slot (brute force). Liveness of j is the caller's test.
template <typename Fn>
void for_each_candidate(const CpuGrid& g, const ContactDesc& c, std::int64_t capacity, std::int64_t i, Fn&& fn) {
  const std::int64_t b = c.sortable_begin;
  if (c.broad_phase == BroadPhase::BruteForce) {
    for (std::int64_t j = b; j < capacity; ++j)
      if (j != i) fn(j);
    return;
  }
  std::uint32_t keys[27];
  const int nk = neighbour_keys(g.cells[static_cast<std::size_t>(i - b)], c, keys);
  for (int k = 0; k < nk; ++k) {
    const std::int64_t s = g.start[keys[k]], e = g.end[keys[k]];
    for (std::int64_t p = s; p < e; ++p)
      if (b + p != i) fn(b + p);
  }
}

}  // namespace drape::reference
