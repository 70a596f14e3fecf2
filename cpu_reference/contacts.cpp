#include "cpu_reference/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cpu_reference/cloth_contacts.hpp"

namespace drape::reference {
namespace {

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

template <typename Real>
bool in_contact(const ContactView<Real>& cv, std::int64_t i, std::int64_t j) {
  if (cv.s[cv.n + j][3] == Real(0)) return false;
  const Vec4Of<Real>& a = cv.s[i];
  const Vec4Of<Real>& b = cv.s[j];
  const Real dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
  const Real rr = cv.radius[i] + cv.radius[j];
  return dx * dx + dy * dy + dz * dz < rr * rr;
}

template <typename Real>
bool approaching_pair(const ContactView<Real>& cv, std::int64_t i, std::int64_t j) {
  return contact_approaches<Real>(cv.s[i], cv.s[cv.n + i], cv.s[j], cv.s[cv.n + j], j > i);
}

}  // namespace

// The DEM gather costs ~150 ns a sphere on one core, so a parallel region (a few µs to
// start) pays from a few hundred spheres on.
constexpr std::int64_t kDemParallelThreshold = 512;

template <typename Real>
const Vec4Of<Real>* dem_forces(const ContactView<Real>& cv, std::vector<Vec4Of<Real>>& pack,
                               std::vector<Vec4Of<Real>>& force) {
  const ContactDesc& c = *cv.desc;
  const std::int64_t b = c.sortable_begin, n = cv.n, m = n - b;
  force.resize(static_cast<std::size_t>(std::max<std::int64_t>(m, 0)));
  if (m <= 0) return force.data();
  Vec4Of<Real>* out = force.data();
  const Vec4Of<Real>* s = cv.s;
  if (c.broad_phase == BroadPhase::BruteForce) {
#pragma omp parallel for schedule(dynamic, 256) if (m >= 2048)
    for (std::int64_t i = b; i < n; ++i) {
      if (s[i][3] == Real(0) || s[n + i][3] == Real(0)) continue;
      const V3<Real> f = dem_force<Real>(cv, i);
      out[i - b] = {f[0], f[1], f[2], Real(0)};
    }
    return out;
  }
  // Packed candidates: a dead slot gets radius NaN, so that d2 < (ri + rj)² fails for it
  // exactly where dem_force skips it.
  pack.resize(static_cast<std::size_t>(m));
  Vec4Of<Real>* pk = pack.data();
  const Real* radius = cv.radius;
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
#pragma omp parallel for schedule(static) if (m >= 4096)
  for (std::int64_t k = 0; k < m; ++k) {
    const Vec4Of<Real>& x = s[b + k];
    pk[k] = {x[0], x[1], x[2], s[n + b + k][3] != Real(0) ? radius[b + k] : nan};
  }
  const Real kst = Real(c.stiffness), damp = Real(c.damping), mu = Real(c.friction);
  const CpuGrid& g = *cv.grid;
  const CellCoord* cells = g.cells.data();
  const std::array<std::int32_t, 2>* range = g.range.data();
  // Per slot: the candidates of the 27 cells are tested in the order their keys come
  // (not sorted), the contacts found are then sorted by slot (a slot in a cell whose
  // key repeats is found twice: the repeat is dropped) and their forces summed in that
  // order, which is dem_force's order. More contacts than fit: dem_force's own loop.
  constexpr int kMaxHits = 64;
#pragma omp parallel if (m >= kDemParallelThreshold)
  {
    std::int32_t hits[kMaxHits + 1];
    std::uint32_t keys[27];
#pragma omp for schedule(static)
    for (std::int64_t ki = 0; ki < m; ++ki) {
      const std::int64_t i = b + ki;
      if (s[i][3] == Real(0) || s[n + i][3] == Real(0)) continue;
      const CellCoord q = cells[ki];
      int nk;
      if (c.broad_phase == BroadPhase::Grid) {
        nk = neighbour_keys(q, c, keys);  // interior cells: no sort
      } else {
        hashed_neighbour_keys_unsorted(q, c, keys);
        nk = 27;
      }
      const Vec4Of<Real> xi = pk[ki];
      const Real ri = xi[3];
      std::array<std::int32_t, 2> rs[27];
      for (int t = 0; t < nk; ++t) rs[t] = range[keys[t]];  // independent loads first
      int nh = 0;
      for (int t = 0; t < nk; ++t) {
        const std::array<std::int32_t, 2> r = rs[t];
        for (std::int32_t p = r[0]; p < r[1]; ++p) {
          const Vec4Of<Real>& xj = pk[p];
          const Real dx = xj[0] - xi[0], dy = xj[1] - xi[1], dz = xj[2] - xi[2];
          const Real rr = ri + xj[3];
          const Real d2 = dx * dx + (dy * dy + dz * dz);  // = squaredNorm() of (dx, dy, dz), bit for bit
          hits[nh] = p;
          nh += (d2 < rr * rr) & (d2 != Real(0)) & (p != ki);
          if (nh == kMaxHits) goto overflow;
        }
      }
      {
        // Insertion sort of the contacts by slot, repeats dropped.
        int u = 0;
        for (int h = 0; h < nh; ++h) {
          const std::int32_t p = hits[h];
          int at = u;
          while (at > 0 && hits[at - 1] > p) --at;
          if (at > 0 && hits[at - 1] == p) continue;
          for (int r = u; r > at; --r) hits[r] = hits[r - 1];
          hits[at] = p;
          ++u;
        }
        const Vec4Of<Real>& vi = s[n + i];
        V3<Real> f = V3<Real>::Zero();
        for (int h = 0; h < u; ++h) {
          const Vec4Of<Real>& xj = pk[hits[h]];
          const V3<Real> dx(xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]);
          const Real rr = ri + xj[3];
          dem_pair_force<Real>(f, dx, rr, dx.squaredNorm(), vi, s[n + b + hits[h]], kst, damp, mu);
        }
        out[ki] = {f[0], f[1], f[2], Real(0)};
        continue;
      }
    overflow : {
      const V3<Real> f = dem_force<Real>(cv, i);
      out[ki] = {f[0], f[1], f[2], Real(0)};
    }
    }
  }
  return out;
}

template <typename Real>
std::int64_t count_contacts(const ContactView<Real>& cv, const std::vector<std::int64_t>& ids,
                            std::vector<std::array<std::int64_t, 2>>* id_pairs) {
  const std::int64_t b = cv.desc->sortable_begin, n = cv.n;
  std::vector<std::int64_t> per(static_cast<std::size_t>(n - b), 0);
#pragma omp parallel for schedule(dynamic, 1024) if (n - b >= 4096)
  for (std::int64_t i = b; i < n; ++i) {
    if (cv.s[n + i][3] == Real(0)) continue;
    std::int64_t c = 0;
    for_each_candidate(*cv.grid, *cv.desc, n, i, [&](std::int64_t j) {
      if (j > i && in_contact(cv, i, j)) ++c;
    });
    per[static_cast<std::size_t>(i - b)] = c;
  }
  std::int64_t total = 0;
  for (auto c : per) total += c;
  if (id_pairs) {
    id_pairs->clear();
    for (std::int64_t i = b; i < n; ++i) {
      if (cv.s[n + i][3] == Real(0)) continue;
      for_each_candidate(*cv.grid, *cv.desc, n, i, [&](std::int64_t j) {
        if (j > i && in_contact(cv, i, j)) {
          const std::int64_t a = ids[static_cast<std::size_t>(i)], c = ids[static_cast<std::size_t>(j)];
          id_pairs->push_back({std::min(a, c), std::max(a, c)});
        }
      });
    }
    std::sort(id_pairs->begin(), id_pairs->end());
  }
  return total;
}

template <typename Real>
void impulse_sweeps(const CpuGrid& grid, const ContactDesc& desc, std::vector<Vec4Of<Real>>& state, std::int64_t n,
                    const std::vector<Real>& radius, const CpuGrid* cloth) {
  const std::int64_t b = desc.sortable_begin, m = n - b;
  if (m <= 0) return;
  const Real e = Real(desc.restitution), mu = Real(desc.friction);
  // Per slot: contacts that approach (they take a velocity impulse) and all contacts
  // (they take a position push), at the sweep start.
  std::vector<std::int32_t> approaching(static_cast<std::size_t>(m)), count(static_cast<std::size_t>(m));
  std::vector<Vec4Of<Real>> old;
  std::vector<std::int32_t> cloth_count, cloth_approach;  // cloth vertices against particles
  for (int it = 0; it < desc.iterations; ++it) {
    old = state;  // the sweep reads the state as it was at its start (Jacobi)
    const ContactView<Real> cv{old.data(), n, radius.data(), &grid, &desc};
    bool any = false;
#pragma omp parallel for schedule(dynamic, 1024) if (m >= 4096) reduction(|| : any)
    for (std::int64_t i = b; i < n; ++i) {
      std::int32_t c = 0, a = 0;
      if (old[static_cast<std::size_t>(n + i)][3] != Real(0))
        for_each_candidate(grid, desc, n, i, [&](std::int64_t j) {
          if (!in_contact(cv, i, j)) return;
          ++c;
          a += approaching_pair(cv, i, j) ? 1 : 0;
        });
      count[static_cast<std::size_t>(i - b)] = c;
      approaching[static_cast<std::size_t>(i - b)] = a;
      any = any || c > 0;
    }
    const CrossView<Real> xv{old.data(), n, radius.data(), &grid, cloth, &desc};
    if (cloth) any = cross_impulse_counts<Real>(xv, cloth_count, cloth_approach, count, approaching) || any;
    if (!any) return;
#pragma omp parallel for schedule(dynamic, 1024) if (m >= 4096)
    for (std::int64_t i = b; i < n; ++i) {
      const Vec4Of<Real>& xi = old[static_cast<std::size_t>(i)];
      const Vec4Of<Real>& vi = old[static_cast<std::size_t>(n + i)];
      const Real wi = xi[3];
      if (vi[3] == Real(0) || wi == Real(0) || count[static_cast<std::size_t>(i - b)] == 0) continue;
      V3<Real> dv = V3<Real>::Zero(), dx = V3<Real>::Zero();
      const std::int32_t ai = approaching[static_cast<std::size_t>(i - b)], ci = count[static_cast<std::size_t>(i - b)];
      for_each_candidate(grid, desc, n, i, [&](std::int64_t j) {
        if (!in_contact(cv, i, j)) return;
        const auto kj = static_cast<std::size_t>(j - b);
        impulse_pair<Real>(xi, vi, ai, ci, old[static_cast<std::size_t>(j)], old[static_cast<std::size_t>(n + j)],
                           approaching[kj], count[kj], j > i,
                           radius[static_cast<std::size_t>(i)] + radius[static_cast<std::size_t>(j)], e, mu, dv, dx);
      });
      Vec4Of<Real>& xo = state[static_cast<std::size_t>(i)];
      Vec4Of<Real>& vo = state[static_cast<std::size_t>(n + i)];
      for (int k = 0; k < 3; ++k) {
        xo[static_cast<std::size_t>(k)] += dx[k];
        vo[static_cast<std::size_t>(k)] += dv[k];
      }
    }
    if (cloth) cross_impulse_sweep<Real>(xv, state, cloth_count, cloth_approach, count, approaching);
  }
}

template const Vec4Of<float>* dem_forces<float>(const ContactView<float>&, std::vector<Vec4Of<float>>&,
                                                 std::vector<Vec4Of<float>>&);
template const Vec4Of<double>* dem_forces<double>(const ContactView<double>&, std::vector<Vec4Of<double>>&,
                                                  std::vector<Vec4Of<double>>&);
template std::int64_t count_contacts<float>(const ContactView<float>&, const std::vector<std::int64_t>&,
                                            std::vector<std::array<std::int64_t, 2>>*);
template std::int64_t count_contacts<double>(const ContactView<double>&, const std::vector<std::int64_t>&,
                                             std::vector<std::array<std::int64_t, 2>>*);
template void impulse_sweeps<float>(const CpuGrid&, const ContactDesc&, std::vector<Vec4Of<float>>&, std::int64_t,
                                    const std::vector<float>&, const CpuGrid*);
template void impulse_sweeps<double>(const CpuGrid&, const ContactDesc&, std::vector<Vec4Of<double>>&, std::int64_t,
                                     const std::vector<double>&, const CpuGrid*);

}  // namespace drape::reference
