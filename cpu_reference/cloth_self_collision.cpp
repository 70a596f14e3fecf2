#include "cpu_reference/cloth_self_collision.hpp"

#include "cpu_reference/broad_phase.hpp"
#include "backends/self_collision_grid.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace drape::reference {
namespace {

constexpr std::int64_t kParallelThreshold = 2048;

bool excluded(const SelfCollisionGrid& g, std::int64_t k, std::int32_t slot) {
  if (g.exclusion_offsets.empty()) return false;
  const auto b = g.exclusions.begin() + g.exclusion_offsets[static_cast<std::size_t>(k)];
  const auto e = g.exclusions.begin() + g.exclusion_offsets[static_cast<std::size_t>(k) + 1];
  return std::binary_search(b, e, slot);
}

// Calls fn(k2) for each candidate partner k2 != k (vertex indices into g.slots), in a
// fixed order: ascending key, then the sorted order within a key.
template <typename Fn>
void for_each_candidate(const SelfCollisionGrid& g, std::int64_t k, Fn&& fn) {
  std::uint32_t keys[27];
  const int nk = neighbour_keys(g.cells[static_cast<std::size_t>(k)], g.table, keys);
  for (int t = 0; t < nk; ++t) {
    const std::int32_t b = g.start[keys[t]], e = b + g.count[keys[t]];
    for (std::int32_t p = b; p < e; ++p) {
      const std::int32_t k2 = g.order[static_cast<std::size_t>(p)];
      if (k2 != k) fn(k2);
    }
  }
}

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

// A pair (k, k2) seen from k: whether it is in contact, its normal (towards k2), the
// overlap and the approaching normal speed (> 0: approaching). Computed identically
// (up to the normal's sign) from both sides.
template <typename Real>
struct PairView {
  bool contact = false;
  V3<Real> n;
  Real overlap = 0, un = 0, wi = 0, wj = 0;
};

template <typename Real>
PairView<Real> view_pair(const SelfCollisionGrid& g, const std::vector<Vec4Of<Real>>& s, std::int64_t n,
                         const std::vector<Real>& radius, std::int64_t k, std::int32_t k2) {
  PairView<Real> pv;
  const std::int32_t i = g.slots[static_cast<std::size_t>(k)], j = g.slots[static_cast<std::size_t>(k2)];
  if (s[n + j][3] == Real(0)) return pv;  // dead
  const Real wi = s[i][3], wj = s[j][3];
  if (wi + wj == Real(0)) return pv;  // both pinned
  const V3<Real> dx(s[j][0] - s[i][0], s[j][1] - s[i][1], s[j][2] - s[i][2]);
  const Real d = (radius[static_cast<std::size_t>(i)] + radius[static_cast<std::size_t>(j)]) / Real(2);
  const Real d2 = dx.squaredNorm();
  if (!(d2 < d * d)) return pv;
  if (excluded(g, k, j)) return pv;
  pv.contact = true;
  Real dist = 0;
  if (d2 > Real(0)) {
    dist = std::sqrt(d2);
    pv.n = dx / dist;
  } else {
    pv.n = V3<Real>(i < j ? Real(1) : Real(-1), 0, 0);
  }
  pv.overlap = d - dist;
  const V3<Real> u(s[n + i][0] - s[n + j][0], s[n + i][1] - s[n + j][1], s[n + i][2] - s[n + j][2]);
  pv.un = u.dot(pv.n);
  pv.wi = wi;
  pv.wj = wj;
  return pv;
}

template <typename Real>
void build_grid(SelfCollisionGrid& g, const std::vector<Vec4Of<Real>>& s) {
  const auto m = static_cast<std::int64_t>(g.slots.size());
  const auto table = static_cast<std::size_t>(g.table.hash_table_size);
  g.cells.resize(static_cast<std::size_t>(m));
  g.keys.resize(static_cast<std::size_t>(m));
  g.order.resize(static_cast<std::size_t>(m));
  g.start.assign(table, 0);
  g.count.assign(table, 0);
#pragma omp parallel for schedule(static) if (m >= kParallelThreshold)
  for (std::int64_t k = 0; k < m; ++k) {
    const CellCoord q = cell_of<Real>(s[static_cast<std::size_t>(g.slots[static_cast<std::size_t>(k)])], g.table);
    g.cells[static_cast<std::size_t>(k)] = q;
    g.keys[static_cast<std::size_t>(k)] = cell_key(q, g.table);
  }
  for (std::int64_t k = 0; k < m; ++k) ++g.count[g.keys[static_cast<std::size_t>(k)]];
  std::int32_t sum = 0;
  for (std::size_t c = 0; c < table; ++c) {
    g.start[c] = sum;
    sum += g.count[c];
  }
  std::vector<std::int32_t> fill(g.start);  // stable: ascending k within a key
  for (std::int64_t k = 0; k < m; ++k)
    g.order[static_cast<std::size_t>(fill[g.keys[static_cast<std::size_t>(k)]]++)] = static_cast<std::int32_t>(k);
}

}  // namespace

void self_collision_setup(SelfCollisionGrid& g, const SystemDesc& desc) {
  g = SelfCollisionGrid{};
  const SelfCollisionGridParams p = self_collision_grid_params(desc);
  if (!p.enabled) return;  // no thickness: nothing ever touches
  g.slots = desc.self_slots;
  g.exclusion_offsets = desc.self_exclusion_offsets;
  g.exclusions = desc.self_exclusions;
  g.iterations = desc.self_collision_iterations;
  // A hashed grid of the broad phase's kind (same cells, hash and sorted distinct 27-key
  // neighbourhoods: cpu_reference/broad_phase.hpp), over the cloth vertices only.
  g.table = self_collision_table(p);
}

template <typename Real>
void self_collision_sweeps(SelfCollisionGrid& g, std::vector<Vec4Of<Real>>& s, std::int64_t n,
                           const std::vector<Real>& radius) {
  if (!g.enabled()) return;
  const auto m = static_cast<std::int64_t>(g.slots.size());
  std::vector<Vec4Of<Real>> x_new(static_cast<std::size_t>(m)), v_new(static_cast<std::size_t>(m));
  for (std::int32_t it = 0; it < g.iterations; ++it) {
    build_grid(g, s);
    g.approaching.assign(static_cast<std::size_t>(m), 0);
    g.contacts.assign(static_cast<std::size_t>(m), 0);
    bool any = false;
#pragma omp parallel for schedule(static) reduction(|| : any) if (m >= kParallelThreshold)
    for (std::int64_t k = 0; k < m; ++k) {
      const std::int32_t i = g.slots[static_cast<std::size_t>(k)];
      if (s[static_cast<std::size_t>(n + i)][3] == Real(0)) continue;
      std::int32_t a = 0, c = 0;
      for_each_candidate(g, k, [&](std::int32_t k2) {
        const PairView<Real> pv = view_pair(g, s, n, radius, k, k2);
        if (!pv.contact) return;
        ++c;
        if (pv.un > Real(0)) ++a;
      });
      g.approaching[static_cast<std::size_t>(k)] = a;
      g.contacts[static_cast<std::size_t>(k)] = c;
      any = any || c > 0;
    }
    if (!any) break;
#pragma omp parallel for schedule(static) if (m >= kParallelThreshold)
    for (std::int64_t k = 0; k < m; ++k) {
      const std::int32_t i = g.slots[static_cast<std::size_t>(k)];
      Vec4Of<Real> xi = s[static_cast<std::size_t>(i)], vi = s[static_cast<std::size_t>(n + i)];
      if (xi[3] != Real(0) && vi[3] != Real(0) && g.contacts[static_cast<std::size_t>(k)] > 0) {
        V3<Real> dxi = V3<Real>::Zero(), dvi = V3<Real>::Zero();
        for_each_candidate(g, k, [&](std::int32_t k2) {
          const PairView<Real> pv = view_pair(g, s, n, radius, k, k2);
          if (!pv.contact) return;
          const Real wsum = pv.wi + pv.wj;
          if (pv.un > Real(0)) {
            const Real sv = Real(1) / Real(std::max(g.approaching[static_cast<std::size_t>(k)],
                                                    g.approaching[static_cast<std::size_t>(k2)]));
            dvi -= (sv * pv.wi * pv.un / wsum) * pv.n;
          }
          const Real sp = Real(1) / Real(std::max(g.contacts[static_cast<std::size_t>(k)],
                                                  g.contacts[static_cast<std::size_t>(k2)]));
          dxi -= (sp * pv.overlap * pv.wi / wsum) * pv.n;
        });
        for (int d = 0; d < 3; ++d) {
          xi[d] += dxi[d];
          vi[d] += dvi[d];
        }
      }
      x_new[static_cast<std::size_t>(k)] = xi;
      v_new[static_cast<std::size_t>(k)] = vi;
    }
    for (std::int64_t k = 0; k < m; ++k) {
      const std::int32_t i = g.slots[static_cast<std::size_t>(k)];
      s[static_cast<std::size_t>(i)] = x_new[static_cast<std::size_t>(k)];
      s[static_cast<std::size_t>(n + i)] = v_new[static_cast<std::size_t>(k)];
    }
  }
}

template void self_collision_sweeps<float>(SelfCollisionGrid&, std::vector<Vec4Of<float>>&, std::int64_t,
                                           const std::vector<float>&);
template void self_collision_sweeps<double>(SelfCollisionGrid&, std::vector<Vec4Of<double>>&, std::int64_t,
                                            const std::vector<double>&);

}  // namespace drape::reference
