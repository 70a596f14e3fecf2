#include "cpu_reference/neighbour_list.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace drape::reference {
namespace {

// Calls fn(p) for every listed partner p > k of live position k, ascending.
template <typename Real, typename Fn>
void partners_above(const CpuGrid& g, const ContactDesc& c, const Vec4Of<Real>* x, std::int64_t k, Real cut2,
                    Fn&& fn) {
  CandidateRanges cr;
  candidate_ranges(g, c, g.cells[static_cast<std::size_t>(k)], cr);
  const Vec4Of<Real>& xi = x[k];
  for (int t = 0; t < cr.n; ++t)
    for (std::int64_t p = std::max<std::int64_t>(cr.s[t], k + 1); p < cr.e[t]; ++p) {
      const Real dx = x[p][0] - xi[0], dy = x[p][1] - xi[1], dz = x[p][2] - xi[2];
      if (dx * dx + (dy * dy + dz * dz) < cut2) fn(p);
    }
}

}  // namespace

template <typename Real>
void build_neighbour_list(NeighbourList& nl, const CpuGrid& g, const ContactDesc& c, const Vec4Of<Real>* s,
                          std::int64_t n, std::int64_t max_pairs) {
  const std::int64_t b = c.sortable_begin, m = std::max<std::int64_t>(0, n - b);
  if (m >= std::numeric_limits<std::int32_t>::max()) throw std::length_error("neighbour list: too many slots");
  const Vec4Of<Real>* x = s + b;
  const auto sentinel = static_cast<std::uint32_t>(c.key_count());
  const std::uint32_t* keys = g.keys.data();  // sorted: position k's key; dead slots have the sentinel
  // cell_size with room for the rounding of the distance (the cells' own 0.1% lies in
  // cell_size already): a pair at exactly the limit is kept rather than lost.
  const Real cut = Real(c.cell_size) * (Real(1) + Real(64) * std::numeric_limits<Real>::epsilon());
  const Real cut2 = cut * cut;
  nl.row.assign(static_cast<std::size_t>(m + 1), 0);
  std::int32_t* row = nl.row.data();
  // One pass over the candidates: contiguous parts of the positions, each into its own
  // buffer, joined in order after. The parts do not depend on the number of threads that
  // runs them, so neither does the list.
  const int parts = m >= 4096 ? std::max(1, omp_get_max_threads()) : 1;
  nl.parts.resize(static_cast<std::size_t>(parts));
  if (max_pairs < 0) max_pairs = std::max(kListedPairsFloor, kMaxListedPartners * m);
  int over = 0;
#pragma omp parallel num_threads(parts) if (parts > 1) reduction(| : over)
  for (int u = omp_get_thread_num(); u < parts; u += omp_get_num_threads()) {
    std::vector<std::int32_t>& out = nl.parts[static_cast<std::size_t>(u)];
    out.clear();
    const std::int64_t k0 = m * u / parts, k1 = m * (u + 1) / parts;
    // Each part's share of the budget, so that no part grows past it before the others see.
    const auto budget = static_cast<std::size_t>(max_pairs * (k1 - k0) / std::max<std::int64_t>(m, 1) + 1);
    for (std::int64_t k = k0; k < k1 && !over; ++k) {
      if (keys[k] == sentinel) continue;
      const std::size_t before = out.size();
      partners_above<Real>(g, c, x, k, cut2, [&](std::int64_t p) { out.push_back(static_cast<std::int32_t>(p)); });
      row[k + 1] = static_cast<std::int32_t>(out.size() - before);
      over |= out.size() > budget;
    }
  }
  nl.overflowed = over != 0;
  if (nl.overflowed) {  // no pairs: the cells are scanned until the next build
    for (auto& part : nl.parts) std::vector<std::int32_t>().swap(part);
    std::fill(nl.row.begin(), nl.row.end(), 0);
  }
  for (std::int64_t k = 0; k < m; ++k) {
    if (std::int64_t{row[k]} + row[k + 1] > std::numeric_limits<std::int32_t>::max())
      throw std::length_error("neighbour list: too many pairs");
    row[k + 1] += row[k];
  }
  const auto pairs = static_cast<std::size_t>(row[m]);
  nl.first.resize(pairs);
  nl.second.resize(pairs);
  std::int32_t* first = nl.first.data();
  std::int32_t* second = nl.second.data();
  std::size_t at_part = 0;
  for (const std::vector<std::int32_t>& part : nl.parts) {
    std::copy(part.begin(), part.end(), second + at_part);
    at_part += part.size();
  }
  for (std::int64_t k = 0; k < m; ++k)
    for (std::int32_t p = row[k]; p < row[k + 1]; ++p) first[p] = static_cast<std::int32_t>(k);
  // The transpose: a stable counting sort of the pairs by their higher position.
  nl.below_row.assign(static_cast<std::size_t>(m + 1), 0);
  std::int32_t* below_row = nl.below_row.data();
  for (std::size_t p = 0; p < pairs; ++p) ++below_row[second[p] + 1];
  for (std::int64_t k = 0; k < m; ++k) below_row[k + 1] += below_row[k];
  nl.below.resize(pairs);
  std::vector<std::int32_t> at(nl.below_row.begin(), nl.below_row.end() - 1);
  for (std::size_t p = 0; p < pairs; ++p) nl.below[static_cast<std::size_t>(at[static_cast<std::size_t>(second[p])]++)] = static_cast<std::int32_t>(p);
  nl.built_at.resize(static_cast<std::size_t>(3 * m));
  double* at0 = nl.built_at.data();
  for (std::int64_t k = 0; k < m; ++k)
    for (int a = 0; a < 3; ++a)
      at0[3 * k + a] = keys[k] == sentinel ? std::numeric_limits<double>::quiet_NaN() : double(x[k][static_cast<std::size_t>(a)]);
  nl.built = true;
}

template <typename Real>
bool neighbour_list_holds(const NeighbourList& nl, const ContactDesc& c, const Vec4Of<Real>* s, std::int64_t n,
                          const Real* radius) {
  const std::int64_t b = c.sortable_begin, m = std::max<std::int64_t>(0, n - b);
  if (nl.overflowed || static_cast<std::int64_t>(nl.built_at.size()) != 3 * m) return false;
  const double* at0 = nl.built_at.data();
  double reach = 0.0;
  int unlisted = 0;
#pragma omp parallel for schedule(static) reduction(max : reach) reduction(| : unlisted) if (m >= 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    if (s[n + b + k][3] == Real(0)) continue;  // dead now: in no contact
    const double* a = at0 + 3 * k;
    const double dx = double(s[b + k][0]) - a[0], dy = double(s[b + k][1]) - a[1], dz = double(s[b + k][2]) - a[2];
    const double e = std::sqrt(dx * dx + dy * dy + dz * dz) + double(radius[b + k]);
    // NaN: dead at the build (or a non-finite position): the cell scan decides.
    if (!(e <= reach)) {
      if (std::isnan(e)) unlisted |= 1;
      else reach = e;
    }
  }
  // The list's cut exceeds cell_size by 64 ulps, which covers the rounding of the
  // distances on both sides of this bound.
  return unlisted == 0 && 2.0 * reach <= c.cell_size;
}

template void build_neighbour_list<float>(NeighbourList&, const CpuGrid&, const ContactDesc&, const Vec4Of<float>*,
                                          std::int64_t, std::int64_t);
template void build_neighbour_list<double>(NeighbourList&, const CpuGrid&, const ContactDesc&, const Vec4Of<double>*,
                                           std::int64_t, std::int64_t);
template bool neighbour_list_holds<float>(const NeighbourList&, const ContactDesc&, const Vec4Of<float>*, std::int64_t,
                                          const float*);
template bool neighbour_list_holds<double>(const NeighbourList&, const ContactDesc&, const Vec4Of<double>*,
                                           std::int64_t, const double*);

}  // namespace drape::reference
