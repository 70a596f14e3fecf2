// The cpu reference broad phase: a uniform grid by sorted cell keys over the sortable
// range of slots (see ContactDesc in backends/backend.hpp for keys and cell coordinates).
// Keys are sorted by a stable counting sort (the key range is at most a few times the
// particle count), cell start/end come from one pass over the sorted keys, and the slots
// are then reordered into key order so that every cell is a contiguous range of slots.
#pragma once

#include <algorithm>
#include <array>
#include <initializer_list>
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
inline std::uint32_t cell_key(const CellCoord& q, const ContactDesc& c) {
  if (c.broad_phase == BroadPhase::Grid) {
    std::int64_t k[3];
    for (int a = 0; a < 3; ++a)
      k[a] = std::min<std::int64_t>(c.grid_dims[static_cast<std::size_t>(a)] - 1, std::max<std::int64_t>(0, q[static_cast<std::size_t>(a)]));
    return static_cast<std::uint32_t>(k[0] + c.grid_dims[0] * (k[1] + c.grid_dims[1] * k[2]));
  }
  // Blocks of 8x8x8 cells: the block coordinates hashed, the cell's place in its block
  // in the low 9 bits (x fastest), so that neighbouring cells stay near in slot order.
  const std::uint32_t h = (static_cast<std::uint32_t>(q[0] >> 3) * 73856093u) ^
                          (static_cast<std::uint32_t>(q[1] >> 3) * 19349663u) ^
                          (static_cast<std::uint32_t>(q[2] >> 3) * 83492791u);
  const std::uint32_t local = static_cast<std::uint32_t>(q[0] & 7) | (static_cast<std::uint32_t>(q[1] & 7) << 3) |
                              (static_cast<std::uint32_t>(q[2] & 7) << 6);
  return ((h << 9) | local) & static_cast<std::uint32_t>(c.hash_table_size - 1);
}

// HashedGrid: the keys of the 27 cells around q in (dz, dy, dx) order, unsorted, with
// repeats (the per-axis parts of cell_key computed once per axis offset).
inline void hashed_neighbour_keys_unsorted(const CellCoord& q, const ContactDesc& c, std::uint32_t out[27]) {
  const auto mask = static_cast<std::uint32_t>(c.hash_table_size - 1);
  std::uint32_t hx[3], hy[3], hz[3], lx[3], ly[3], lz[3];
  for (int d = 0; d < 3; ++d) {
    const std::int32_t a = q[0] + d - 1, b = q[1] + d - 1, e = q[2] + d - 1;
    hx[d] = static_cast<std::uint32_t>(a >> 3) * 73856093u;
    hy[d] = static_cast<std::uint32_t>(b >> 3) * 19349663u;
    hz[d] = static_cast<std::uint32_t>(e >> 3) * 83492791u;
    lx[d] = static_cast<std::uint32_t>(a & 7);
    ly[d] = static_cast<std::uint32_t>(b & 7) << 3;
    lz[d] = static_cast<std::uint32_t>(e & 7) << 6;
  }
  int t = 0;
  for (int dz = 0; dz < 3; ++dz)
    for (int dy = 0; dy < 3; ++dy)
      for (int dx = 0; dx < 3; ++dx)
        out[t++] = (((hx[dx] ^ hy[dy] ^ hz[dz]) << 9) | lx[dx] | ly[dy] | lz[dz]) & mask;
}

// The distinct keys of the 27 cells around q, ascending (so that the cells' slot ranges,
// which follow key order after a reorder, are visited in ascending slot order).
inline int neighbour_keys(const CellCoord& q, const ContactDesc& c, std::uint32_t out[27]) {
  // q is within ±2^30: q ± 1 cannot overflow.
  if (c.broad_phase == BroadPhase::Grid) {
    const std::int64_t d0 = c.grid_dims[0], d1 = c.grid_dims[1], d2 = c.grid_dims[2];
    if (q[0] >= 1 && q[0] + 1 < d0 && q[1] >= 1 && q[1] + 1 < d1 && q[2] >= 1 && q[2] + 1 < d2) {
      // Interior cell: no clamping, and the keys grow strictly in (dz, dy, dx) order.
      const std::int64_t k0 = q[0] - 1 + d0 * (q[1] - 1 + d1 * (q[2] - 1));
      int n = 0;
      for (std::int64_t dz = 0; dz < 3; ++dz)
        for (std::int64_t dy = 0; dy < 3; ++dy) {
          const std::int64_t row = k0 + d0 * (dy + d1 * dz);
          for (std::int64_t dx = 0; dx < 3; ++dx) out[n++] = static_cast<std::uint32_t>(row + dx);
        }
      return n;
    }
  }
  std::uint32_t k27[27];
  if (c.broad_phase == BroadPhase::Grid) {
    int t = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) k27[t++] = cell_key({q[0] + dx, q[1] + dy, q[2] + dz}, c);
  } else {
    hashed_neighbour_keys_unsorted(q, c, k27);
  }
  // Sort (insertion) and drop repeats.
  int n = 0;
  for (int t = 0; t < 27; ++t) {
    const std::uint32_t k = k27[t];
    int p = n;
    while (p > 0 && out[p - 1] > k) --p;
    if (p > 0 && out[p - 1] == k) continue;
    for (int r = n; r > p; --r) out[r] = out[r - 1];
    out[p] = k;
    ++n;
  }
  return n;
}

struct CpuGrid {
  // Per sortable position k (slot sortable_begin + k): its key and original index
  // (sorted by grid_sort), and its cell coordinates (permuted by grid_reorder).
  std::vector<std::uint32_t> keys;
  std::vector<std::int32_t> index;
  std::vector<CellCoord> cells;
  // Per key c: sorted positions [range[c][0], range[c][1]) (start, end; 0, 0 when empty).
  std::vector<std::array<std::int32_t, 2>> range;
  bool built = false;  // grid_cells has run since initialize()

  // Scratch of the counting sort and the reorder (gather into scratch, then swap).
  std::vector<std::uint32_t> sort_keys;
  std::vector<std::int32_t> sort_index;
  std::vector<std::int32_t> counts;
  std::vector<CellCoord> tmp_cells;
  std::vector<std::int64_t> tmp_ids;
  std::vector<float> tmp_f;
  std::vector<double> tmp_d;
  std::vector<Vec4Of<float>> tmp4_f;
  std::vector<Vec4Of<double>> tmp4_d;
  // The DEM force pass's result: the contact force per sortable position.
  std::vector<Vec4Of<float>> force_f;
  std::vector<Vec4Of<double>> force_d;
  template <typename T>
  std::vector<T>& scratch();
  template <typename Real>
  std::vector<Vec4Of<Real>>& dem_force();
};
template <> inline std::vector<CellCoord>& CpuGrid::scratch<CellCoord>() { return tmp_cells; }
template <> inline std::vector<std::int64_t>& CpuGrid::scratch<std::int64_t>() { return tmp_ids; }
template <> inline std::vector<float>& CpuGrid::scratch<float>() { return tmp_f; }
template <> inline std::vector<double>& CpuGrid::scratch<double>() { return tmp_d; }
template <> inline std::vector<Vec4Of<float>>& CpuGrid::scratch<Vec4Of<float>>() { return tmp4_f; }
template <> inline std::vector<Vec4Of<double>>& CpuGrid::scratch<Vec4Of<double>>() { return tmp4_d; }
template <> inline std::vector<Vec4Of<float>>& CpuGrid::dem_force<float>() { return force_f; }
template <> inline std::vector<Vec4Of<double>>& CpuGrid::dem_force<double>() { return force_d; }

template <typename Real>
void grid_compute_keys(CpuGrid& g, const ContactDesc& c, const std::vector<Vec4Of<Real>>& state, std::int64_t capacity);
void grid_counting_sort(CpuGrid& g, const ContactDesc& c);
void grid_cell_ranges(CpuGrid& g, const ContactDesc& c);

// For each offset o: a[o + k] = old a[o + index[k]] for k in [0, index.size()); the rest
// of a is kept. One gather pass into scratch, then a swap (scratch keeps the old buffer).
template <typename T>
void permute_ranges(std::vector<T>& a, std::vector<T>& scratch, std::initializer_list<std::int64_t> offsets,
                    const std::vector<std::int32_t>& index) {
  const auto m = static_cast<std::int64_t>(index.size());
  const auto size = static_cast<std::int64_t>(a.size());
  scratch.resize(a.size());
  std::int64_t prev = 0;  // copy what lies outside the permuted ranges (offsets ascending)
  for (std::int64_t o : offsets) {
    std::copy(a.begin() + prev, a.begin() + o, scratch.begin() + prev);
    prev = o + m;
  }
  std::copy(a.begin() + prev, a.begin() + size, scratch.begin() + prev);
  const std::int32_t* idx = index.data();
  const T* src = a.data();
  T* dst = scratch.data();
  for (std::int64_t o : offsets) {
#pragma omp parallel for schedule(static) if (m >= 4096)
    for (std::int64_t k = 0; k < m; ++k) dst[o + k] = src[o + idx[k]];
  }
  a.swap(scratch);
}

template <typename T>
void permute_range(std::vector<T>& a, std::int64_t offset, const std::vector<std::int32_t>& index) {
  std::vector<T> scratch;
  permute_ranges(a, scratch, {offset}, index);
}

// The candidate slot ranges of a build-time cell q: the slot ranges of the cells of
// neighbour_keys(q), in ascending key (so slot) order, empty ones dropped and abutting
// ones merged. Positions relative to sortable_begin.
struct CandidateRanges {
  int n = 0;
  std::int32_t s[27], e[27];
};

inline void candidate_ranges(const CpuGrid& g, const ContactDesc& c, const CellCoord& q, CandidateRanges& out) {
  std::uint32_t keys[27];
  const int nk = neighbour_keys(q, c, keys);
  const std::array<std::int32_t, 2>* range = g.range.data();
  int n = 0;
  for (int k = 0; k < nk; ++k) {
    const std::array<std::int32_t, 2> r = range[keys[k]];
    if (r[0] == r[1]) continue;
    if (n > 0 && out.e[n - 1] == r[0]) {
      out.e[n - 1] = r[1];
    } else {
      out.s[n] = r[0];
      out.e[n] = r[1];
      ++n;
    }
  }
  out.n = n;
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
  CandidateRanges cr;
  candidate_ranges(g, c, g.cells[static_cast<std::size_t>(i - b)], cr);
  for (int k = 0; k < cr.n; ++k)
    for (std::int64_t p = cr.s[k]; p < cr.e[k]; ++p)
      if (b + p != i) fn(b + p);
}

}  // namespace drape::reference
