#include "cpu_reference/cloth_contacts.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "cpu_reference/contacts.hpp"

namespace drape::reference {
namespace {

template <typename Real>
using V3 = Eigen::Matrix<Real, 3, 1>;

// Calls fn(j, ra, rj) for every contact of own position k of `side` with the other side,
// in the fixed candidate order (backend.hpp): the partner j live and |xa − xj| < ra + rj
// (contact radius of a cloth vertex: half its radius).
template <typename Real, typename Fn>
void for_each_cross_contact(const CrossView<Real>& v, CrossSide side, std::int64_t k, Fn&& fn) {
  const ContactDesc& c = *v.desc;
  const bool cloth_own = side == CrossSide::Cloth;
  const std::int64_t a = (cloth_own ? c.cloth_begin : c.sortable_begin) + k;
  const std::int64_t ob = cloth_own ? c.sortable_begin : c.cloth_begin;
  const Real ra = cloth_own ? Real(0.5) * v.radius[a] : v.radius[a];
  const Vec4Of<Real>& xa = v.s[a];
  auto visit = [&](std::int64_t j) {
    if (v.s[v.n + j][3] == Real(0)) return;
    const Real rj = cloth_own ? v.radius[j] : Real(0.5) * v.radius[j];
    const Vec4Of<Real>& xj = v.s[j];
    const Real dx = xj[0] - xa[0], dy = xj[1] - xa[1], dz = xj[2] - xa[2];
    const Real rr = ra + rj;
    if (dx * dx + dy * dy + dz * dz < rr * rr) fn(j, ra, rj);
  };
  if (c.broad_phase == BroadPhase::BruteForce) {
    const std::int64_t om = cloth_own ? v.n - c.sortable_begin : c.cloth_count();
    for (std::int64_t p = 0; p < om; ++p) visit(ob + p);
    return;
  }
  const CpuGrid& own = cloth_own ? *v.cloth : *v.particles;
  const CpuGrid& other = cloth_own ? *v.particles : *v.cloth;
  std::uint32_t keys[27];
  const int nk = neighbour_keys(own.cells[static_cast<std::size_t>(k)], c, keys);
  for (int kk = 0; kk < nk; ++kk) {
    const std::array<std::int32_t, 2> r = other.range[keys[kk]];
    for (std::int32_t p = r[0]; p < r[1]; ++p)
      visit(ob + (cloth_own ? p : other.index[static_cast<std::size_t>(p)]));
  }
}

template <typename Real>
std::int64_t side_count(const CrossView<Real>& v, CrossSide side) {
  return side == CrossSide::Cloth ? v.desc->cloth_count() : v.n - v.desc->sortable_begin;
}
template <typename Real>
std::int64_t side_begin(const CrossView<Real>& v, CrossSide side) {
  return side == CrossSide::Cloth ? v.desc->cloth_begin : v.desc->sortable_begin;
}

}  // namespace

template <typename Real>
void cloth_grid_keys(CpuGrid& cloth, const ContactDesc& c, const std::vector<Vec4Of<Real>>& s, std::int64_t n) {
  if (c.broad_phase == BroadPhase::BruteForce) return;
  const std::int64_t b = c.cloth_begin, m = c.cloth_count();
  const auto sentinel = static_cast<std::uint32_t>(c.key_count());
  cloth.keys.resize(static_cast<std::size_t>(m));
  cloth.index.resize(static_cast<std::size_t>(m));
  cloth.cells.resize(static_cast<std::size_t>(m));
  for (std::int64_t k = 0; k < m; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    cloth.cells[ks] = cell_of<Real>(s[static_cast<std::size_t>(b + k)], c);
    const bool live = s[static_cast<std::size_t>(n + b + k)][3] != Real(0);
    cloth.keys[ks] = live ? cell_key(cloth.cells[ks], c) : sentinel;
    cloth.index[ks] = static_cast<std::int32_t>(k);
  }
}

void cloth_grid_sort(CpuGrid& cloth, const ContactDesc& c) {
  if (c.broad_phase != BroadPhase::BruteForce) grid_counting_sort(cloth, c);
}

void cloth_grid_cells(CpuGrid& cloth, const ContactDesc& c) {
  if (c.broad_phase != BroadPhase::BruteForce) grid_cell_ranges(cloth, c);
}

template <typename Real>
void cross_dem_add(const CrossView<Real>& v, std::vector<Vec4Of<Real>>& out, std::int64_t off, bool times_w, Real h) {
  const ContactDesc& c = *v.desc;
  const Real kst = Real(c.stiffness), damp = Real(c.damping), mu = Real(c.friction);
  for (CrossSide side : {CrossSide::Cloth, CrossSide::Particles}) {
    const std::int64_t b = side_begin(v, side), m = side_count(v, side);
#pragma omp parallel for schedule(dynamic, 256) if (m >= 4096)
    for (std::int64_t k = 0; k < m; ++k) {
      const std::int64_t a = b + k;
      const Vec4Of<Real>& xa = v.s[a];
      const Vec4Of<Real>& va = v.s[v.n + a];
      if (xa[3] == Real(0) || va[3] == Real(0)) continue;
      V3<Real> f = V3<Real>::Zero();
      for_each_cross_contact(v, side, k, [&](std::int64_t j, Real ra, Real rj) {
        const Vec4Of<Real>& xj = v.s[j];
        const V3<Real> dx(xj[0] - xa[0], xj[1] - xa[1], xj[2] - xa[2]);
        const Real d2 = dx.squaredNorm();
        if (d2 == Real(0)) return;
        dem_pair_force<Real>(f, dx, ra + rj, d2, va, v.s[v.n + j], kst, damp, mu);
      });
      const Real sc = times_w ? xa[3] : h;
      Vec4Of<Real>& o = out[static_cast<std::size_t>(off + a)];
      for (int q = 0; q < 3; ++q) o[static_cast<std::size_t>(q)] += sc * f[q];
    }
  }
}

template <typename Real>
std::int64_t cross_count(const CrossView<Real>& v, const std::vector<std::int64_t>& ids,
                         std::vector<std::array<std::int64_t, 2>>* id_pairs) {
  // Each pair once: from its cloth vertex's side.
  std::int64_t total = 0;
  const std::int64_t b = side_begin(v, CrossSide::Cloth), m = side_count(v, CrossSide::Cloth);
  for (std::int64_t k = 0; k < m; ++k) {
    const std::int64_t a = b + k;
    if (v.s[v.n + a][3] == Real(0)) continue;
    for_each_cross_contact(v, CrossSide::Cloth, k, [&](std::int64_t j, Real, Real) {
      ++total;
      if (id_pairs) {
        const std::int64_t p = ids[static_cast<std::size_t>(a)], q = ids[static_cast<std::size_t>(j)];
        id_pairs->push_back({std::min(p, q), std::max(p, q)});
      }
    });
  }
  return total;
}

template <typename Real>
bool cross_impulse_counts(const CrossView<Real>& v, std::vector<std::int32_t>& cloth_count,
                          std::vector<std::int32_t>& cloth_approach, std::vector<std::int32_t>& particle_count,
                          std::vector<std::int32_t>& particle_approach) {
  bool any = false;
  cloth_count.assign(static_cast<std::size_t>(v.desc->cloth_count()), 0);
  cloth_approach.assign(cloth_count.size(), 0);
  for (CrossSide side : {CrossSide::Cloth, CrossSide::Particles}) {
    const std::int64_t b = side_begin(v, side), m = side_count(v, side);
    std::vector<std::int32_t>& count = side == CrossSide::Cloth ? cloth_count : particle_count;
    std::vector<std::int32_t>& approach = side == CrossSide::Cloth ? cloth_approach : particle_approach;
#pragma omp parallel for schedule(dynamic, 1024) if (m >= 4096) reduction(|| : any)
    for (std::int64_t k = 0; k < m; ++k) {
      const std::int64_t a = b + k;
      if (v.s[v.n + a][3] == Real(0)) continue;
      std::int32_t c = 0, ap = 0;
      for_each_cross_contact(v, side, k, [&](std::int64_t j, Real, Real) {
        ++c;
        ap += contact_approaches<Real>(v.s[a], v.s[v.n + a], v.s[j], v.s[v.n + j], j > a) ? 1 : 0;
      });
      count[static_cast<std::size_t>(k)] += c;
      approach[static_cast<std::size_t>(k)] += ap;
      any = any || c > 0;
    }
  }
  return any;
}

template <typename Real>
void cross_impulse_sweep(const CrossView<Real>& v, std::vector<Vec4Of<Real>>& state,
                         const std::vector<std::int32_t>& cloth_count, const std::vector<std::int32_t>& cloth_approach,
                         const std::vector<std::int32_t>& particle_count,
                         const std::vector<std::int32_t>& particle_approach) {
  const ContactDesc& c = *v.desc;
  const Real e = Real(c.restitution), mu = Real(c.friction);
  for (CrossSide side : {CrossSide::Cloth, CrossSide::Particles}) {
    const bool cloth_own = side == CrossSide::Cloth;
    const std::int64_t b = side_begin(v, side), m = side_count(v, side);
    const std::int64_t ob = cloth_own ? c.sortable_begin : c.cloth_begin;
    const std::vector<std::int32_t>& count = cloth_own ? cloth_count : particle_count;
    const std::vector<std::int32_t>& approach = cloth_own ? cloth_approach : particle_approach;
    const std::vector<std::int32_t>& ocount = cloth_own ? particle_count : cloth_count;
    const std::vector<std::int32_t>& oapproach = cloth_own ? particle_approach : cloth_approach;
#pragma omp parallel for schedule(dynamic, 1024) if (m >= 4096)
    for (std::int64_t k = 0; k < m; ++k) {
      const std::int64_t a = b + k;
      const Vec4Of<Real>& xa = v.s[a];
      const Vec4Of<Real>& va = v.s[v.n + a];
      const std::int32_t ca = count[static_cast<std::size_t>(k)], aa = approach[static_cast<std::size_t>(k)];
      if (va[3] == Real(0) || xa[3] == Real(0) || ca == 0) continue;
      V3<Real> dv = V3<Real>::Zero(), dx = V3<Real>::Zero();
      for_each_cross_contact(v, side, k, [&](std::int64_t j, Real ra, Real rj) {
        const auto oj = static_cast<std::size_t>(j - ob);
        impulse_pair<Real>(xa, va, aa, ca, v.s[j], v.s[v.n + j], oapproach[oj], ocount[oj], j > a, ra + rj, e, mu, dv,
                           dx);
      });
      Vec4Of<Real>& xo = state[static_cast<std::size_t>(a)];
      Vec4Of<Real>& vo = state[static_cast<std::size_t>(v.n + a)];
      for (int q = 0; q < 3; ++q) {
        xo[static_cast<std::size_t>(q)] += dx[q];
        vo[static_cast<std::size_t>(q)] += dv[q];
      }
    }
  }
}

#define DRAPE_CROSS_INSTANTIATE(Real)                                                                                \
  template void cloth_grid_keys<Real>(CpuGrid&, const ContactDesc&, const std::vector<Vec4Of<Real>>&, std::int64_t); \
  template void cross_dem_add<Real>(const CrossView<Real>&, std::vector<Vec4Of<Real>>&, std::int64_t, bool, Real);  \
  template std::int64_t cross_count<Real>(const CrossView<Real>&, const std::vector<std::int64_t>&,                 \
                                          std::vector<std::array<std::int64_t, 2>>*);                                \
  template bool cross_impulse_counts<Real>(const CrossView<Real>&, std::vector<std::int32_t>&,                       \
                                           std::vector<std::int32_t>&, std::vector<std::int32_t>&,                   \
                                           std::vector<std::int32_t>&);                                              \
  template void cross_impulse_sweep<Real>(const CrossView<Real>&, std::vector<Vec4Of<Real>>&,                        \
                                          const std::vector<std::int32_t>&, const std::vector<std::int32_t>&,        \
                                          const std::vector<std::int32_t>&, const std::vector<std::int32_t>&);
DRAPE_CROSS_INSTANTIATE(float)
DRAPE_CROSS_INSTANTIATE(double)
#undef DRAPE_CROSS_INSTANTIATE

}  // namespace drape::reference
