#include "cpu_reference/broad_phase.hpp"

#include <algorithm>
#include <cmath>

namespace drape::reference {

template <typename Real>
CellCoord cell_of(const Vec4Of<Real>& x, const ContactDesc& c) {
  CellCoord q{0, 0, 0};
  const Real inv = Real(1) / Real(c.cell_size);
  const Real lim = Real(1 << 30);
  for (int a = 0; a < 3; ++a) {
    Real t = (x[static_cast<std::size_t>(a)] - Real(c.grid_origin[static_cast<std::size_t>(a)])) * inv;
    if (!std::isfinite(t)) t = 0;
    t = std::min(lim, std::max(-lim, std::floor(t)));
    q[static_cast<std::size_t>(a)] = static_cast<std::int32_t>(t);
  }
  return q;
}

std::uint32_t cell_key(const CellCoord& q, const ContactDesc& c) {
  if (c.broad_phase == BroadPhase::Grid) {
    std::int64_t k[3];
    for (int a = 0; a < 3; ++a)
      k[a] = std::min<std::int64_t>(c.grid_dims[static_cast<std::size_t>(a)] - 1, std::max<std::int64_t>(0, q[static_cast<std::size_t>(a)]));
    return static_cast<std::uint32_t>(k[0] + c.grid_dims[0] * (k[1] + c.grid_dims[1] * k[2]));
  }
  const std::uint32_t h = (static_cast<std::uint32_t>(q[0]) * 73856093u) ^ (static_cast<std::uint32_t>(q[1]) * 19349663u) ^
                          (static_cast<std::uint32_t>(q[2]) * 83492791u);
  return h & static_cast<std::uint32_t>(c.hash_table_size - 1);
}

int neighbour_keys(const CellCoord& q, const ContactDesc& c, std::uint32_t out[27]) {
  int n = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        // q is within ±2^30: q ± 1 cannot overflow.
        const std::uint32_t k = cell_key({q[0] + dx, q[1] + dy, q[2] + dz}, c);
        // Insertion into the ascending list, skipping a key already there.
        int p = n;
        while (p > 0 && out[p - 1] > k) --p;
        if (p > 0 && out[p - 1] == k) continue;
        for (int r = n; r > p; --r) out[r] = out[r - 1];
        out[p] = k;
        ++n;
      }
  return n;
}

template <typename Real>
void grid_compute_keys(CpuGrid& g, const ContactDesc& c, const std::vector<Vec4Of<Real>>& s, std::int64_t capacity) {
  const std::int64_t b = c.sortable_begin, m = capacity - b;
  const auto sentinel = static_cast<std::uint32_t>(c.key_count());
  g.keys.resize(static_cast<std::size_t>(m));
  g.index.resize(static_cast<std::size_t>(m));
  g.cells.resize(static_cast<std::size_t>(m));
#pragma omp parallel for schedule(static) if (m >= 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const Vec4Of<Real>& x = s[static_cast<std::size_t>(b + k)];
    const bool live = s[static_cast<std::size_t>(capacity + b + k)][3] != Real(0);
    g.cells[ks] = cell_of<Real>(x, c);
    g.keys[ks] = live ? cell_key(g.cells[ks], c) : sentinel;
    g.index[ks] = static_cast<std::int32_t>(k);
  }
}

void grid_counting_sort(CpuGrid& g, const ContactDesc& c) {
  const auto m = g.keys.size();
  const auto buckets = static_cast<std::size_t>(c.key_count()) + 1;  // + the sentinel
  g.counts.assign(buckets + 1, 0);
  for (std::size_t k = 0; k < m; ++k) ++g.counts[g.keys[k] + 1];
  for (std::size_t k = 0; k < buckets; ++k) g.counts[k + 1] += g.counts[k];
  g.sort_keys.resize(m);
  g.sort_index.resize(m);
  for (std::size_t k = 0; k < m; ++k) {  // in ascending k: stable
    const auto dst = static_cast<std::size_t>(g.counts[g.keys[k]]++);
    g.sort_keys[dst] = g.keys[k];
    g.sort_index[dst] = g.index[k];
  }
  g.keys.swap(g.sort_keys);
  g.index.swap(g.sort_index);
}

void grid_cell_ranges(CpuGrid& g, const ContactDesc& c) {
  const auto kc = static_cast<std::size_t>(c.key_count());
  const auto sentinel = static_cast<std::uint32_t>(kc);
  g.start.assign(kc, 0);
  g.end.assign(kc, 0);
  const auto m = static_cast<std::int64_t>(g.keys.size());
#pragma omp parallel for schedule(static) if (m >= 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    const std::uint32_t key = g.keys[static_cast<std::size_t>(k)];
    if (key == sentinel) continue;
    if (k == 0 || g.keys[static_cast<std::size_t>(k - 1)] != key) g.start[key] = static_cast<std::int32_t>(k);
    if (k + 1 == m || g.keys[static_cast<std::size_t>(k + 1)] != key) g.end[key] = static_cast<std::int32_t>(k + 1);
  }
  g.built = true;
}

template CellCoord cell_of<float>(const Vec4Of<float>&, const ContactDesc&);
template CellCoord cell_of<double>(const Vec4Of<double>&, const ContactDesc&);
template void grid_compute_keys<float>(CpuGrid&, const ContactDesc&, const std::vector<Vec4Of<float>>&, std::int64_t);
template void grid_compute_keys<double>(CpuGrid&, const ContactDesc&, const std::vector<Vec4Of<double>>&, std::int64_t);

}  // namespace drape::reference
