#include "cpu_reference/contacts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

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

template <typename Real>
const Vec4Of<Real>* dem_forces(const ContactView<Real>& cv, DemScratch<Real>& scratch, std::vector<Vec4Of<Real>>& force) {
  const ContactDesc& c = *cv.desc;
  const std::int64_t b = c.sortable_begin, n = cv.n, m = n - b;
  force.resize(static_cast<std::size_t>(std::max<std::int64_t>(m, 0)));
  if (m <= 0) return force.data();
  Vec4Of<Real>* out = force.data();
  const Vec4Of<Real>* s = cv.s;
  if (c.broad_phase != BroadPhase::BruteForce && (!cv.list || !cv.list->built))
    throw std::logic_error("dem_forces: no neighbour list (call broad_phase first)");
  if (c.broad_phase == BroadPhase::BruteForce) {
#pragma omp parallel for schedule(dynamic, 256) if (m >= 2048)
    for (std::int64_t i = b; i < n; ++i) {
      if (s[i][3] == Real(0) || s[n + i][3] == Real(0)) continue;
      const V3<Real> f = dem_force<Real>(cv, i);
      out[i - b] = {f[0], f[1], f[2], Real(0)};
    }
    return out;
  }
  // A state the list does not cover (moved past the grid's margin since the build): the
  // cells scanned slot by slot, as the devices gather them.
  // contacts.neighbour_list false asks for that scan always.
  if (!c.neighbour_list || cv.list_holds == 0 ||
      (cv.list_holds < 0 && !neighbour_list_holds<Real>(*cv.list, c, s, n, cv.radius))) {
#pragma omp parallel for schedule(dynamic, 256) if (m >= 2048)
    for (std::int64_t i = b; i < n; ++i) {
      if (s[i][3] == Real(0) || s[n + i][3] == Real(0)) continue;
      const V3<Real> f = dem_force_gathered<Real>(cv, i);
      out[i - b] = {f[0], f[1], f[2], Real(0)};
    }
    return out;
  }
  dem_list_forces<Real>(*cv.list, c, s, n, cv.radius, scratch, out);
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

template const Vec4Of<float>* dem_forces<float>(const ContactView<float>&, DemScratch<float>&,
                                                 std::vector<Vec4Of<float>>&);
template const Vec4Of<double>* dem_forces<double>(const ContactView<double>&, DemScratch<double>&,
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
