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
  std::int32_t* counts = g.counts.data();
  const std::uint32_t* keys = g.keys.data();
  for (std::size_t k = 0; k < m; ++k) ++counts[keys[k] + 1];
  for (std::size_t k = 0; k < buckets; ++k) counts[k + 1] += counts[k];
  g.sort_keys.resize(m);
  g.sort_index.resize(m);
  std::uint32_t* sk = g.sort_keys.data();
  std::int32_t* si = g.sort_index.data();
  const std::int32_t* index = g.index.data();
  for (std::size_t k = 0; k < m; ++k) {  // in ascending k: stable
    const auto dst = static_cast<std::size_t>(counts[keys[k]]++);
    sk[dst] = keys[k];
    si[dst] = index[k];
  }
  g.keys.swap(g.sort_keys);
  g.index.swap(g.sort_index);
}

void grid_cell_ranges(CpuGrid& g, const ContactDesc& c) {
  const auto kc = static_cast<std::size_t>(c.key_count());
  const auto sentinel = static_cast<std::uint32_t>(kc);
  g.range.assign(kc, {0, 0});
  const auto m = static_cast<std::int64_t>(g.keys.size());
  const std::uint32_t* keys = g.keys.data();
  std::array<std::int32_t, 2>* range = g.range.data();
#pragma omp parallel for schedule(static) if (m >= 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    const std::uint32_t key = keys[k];
    if (key == sentinel) continue;
    if (k == 0 || keys[k - 1] != key) range[key][0] = static_cast<std::int32_t>(k);
    if (k + 1 == m || keys[k + 1] != key) range[key][1] = static_cast<std::int32_t>(k + 1);
  }
  g.built = true;
}

template CellCoord cell_of<float>(const Vec4Of<float>&, const ContactDesc&);
template CellCoord cell_of<double>(const Vec4Of<double>&, const ContactDesc&);
template void grid_compute_keys<float>(CpuGrid&, const ContactDesc&, const std::vector<Vec4Of<float>>&, std::int64_t);
template void grid_compute_keys<double>(CpuGrid&, const ContactDesc&, const std::vector<Vec4Of<double>>&, std::int64_t);

}  // namespace drape::reference
