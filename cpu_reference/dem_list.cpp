#include "cpu_reference/dem_list.hpp"

#include <limits>

#include "cpu_reference/dem_pair.hpp"
#include "cpu_reference/lane_links.hpp"

namespace drape::reference {
namespace {

// The spheres' positions, radii and velocities by sortable position, one array each, so
// that the pair loop's loads are plain gathers.
template <typename Real>
struct Packed {
  const Real *x, *y, *z, *r, *vx, *vy, *vz;
};

// The pairs [p0, p1): both spheres' data gathered, then dem_pair. No branch and no call,
// so that it vectorises. Always inlined, so that the AVX2 version below compiles it for AVX2.
template <typename Real>
__attribute__((always_inline)) inline void pair_loop(const std::int32_t* __restrict first, const std::int32_t* __restrict second, std::int64_t p0,
                      std::int64_t p1, Packed<Real> s, Real k, Real damp, Real mu, Real* __restrict fx,
                      Real* __restrict fy, Real* __restrict fz) {
  for (std::int64_t p = p0; p < p1; ++p) {
    const std::int32_t i = first[p], j = second[p];
    const Real dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i], dz = s.z[j] - s.z[i];
    const Real rr = s.r[i] + s.r[j];
    const Real d2 = dx * dx + (dy * dy + dz * dz);
    dem_pair<Real>(dx, dy, dz, rr, d2, s.vx[j] - s.vx[i], s.vy[j] - s.vy[i], s.vz[j] - s.vz[i], k, damp, mu, fx[p],
                   fy[p], fz[p]);
  }
}

// The same loop compiled for AVX2 (gathers, 4 doubles or 8 floats a vector) for CPUs that
// have it; the library itself targets every x86-64. "avx2" has no FMA, so no multiply-add
// is contracted and both versions give the same bits.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define DRAPE_DEM_AVX2 1
template <typename Real>
__attribute__((target("avx2"))) void pair_loop_avx2(const std::int32_t* first, const std::int32_t* second,
                                                    std::int64_t p0, std::int64_t p1, Packed<Real> s, Real k,
                                                    Real damp, Real mu, Real* fx, Real* fy, Real* fz) {
  pair_loop<Real>(first, second, p0, p1, s, k, damp, mu, fx, fy, fz);
}
#endif

template <typename Real>
void pair_forces(const NeighbourList& nl, std::int64_t p0, std::int64_t p1, Packed<Real> s, Real k, Real damp,
                 Real mu, DemScratch<Real>& out) {
#if DRAPE_DEM_AVX2
  if (cpu_has_avx2())
    return pair_loop_avx2<Real>(nl.first.data(), nl.second.data(), p0, p1, s, k, damp, mu, out.fx.data(),
                                out.fy.data(), out.fz.data());
#endif
  pair_loop<Real>(nl.first.data(), nl.second.data(), p0, p1, s, k, damp, mu, out.fx.data(), out.fy.data(),
                  out.fz.data());
}

// A parallel region costs a few µs to start: worth it from a few hundred spheres on.
constexpr std::int64_t kParallelFrom = 512;
constexpr std::int64_t kPairChunk = 2048;  // pairs per work item of the pair pass

}  // namespace

template <typename Real>
void dem_list_forces(const NeighbourList& nl, const ContactDesc& c, const Vec4Of<Real>* s, std::int64_t n,
                     const Real* radius, DemScratch<Real>& scratch, Vec4Of<Real>* force) {
  const std::int64_t b = c.sortable_begin, m = n - b, np = nl.pairs();
  if (m <= 0) return;
  scratch.spheres.resize(static_cast<std::size_t>(7 * m));
  Real* pk = scratch.spheres.data();
  const Packed<Real> ps{pk, pk + m, pk + 2 * m, pk + 3 * m, pk + 4 * m, pk + 5 * m, pk + 6 * m};
  scratch.fx.resize(static_cast<std::size_t>(np));
  scratch.fy.resize(static_cast<std::size_t>(np));
  scratch.fz.resize(static_cast<std::size_t>(np));
  const Vec4Of<Real>* v = s + n + b;
  const Real nan = std::numeric_limits<Real>::quiet_NaN();
  const Real k = Real(c.stiffness), damp = Real(c.damping), mu = Real(c.friction);
  const std::int32_t* row = nl.row.data();
  const std::int32_t* below_row = nl.below_row.data();
  const std::int32_t* below = nl.below.data();
  const Real* px = scratch.fx.data();
  const Real* py = scratch.fy.data();
  const Real* pz = scratch.fz.data();
  const std::int64_t chunks = (np + kPairChunk - 1) / kPairChunk;
#pragma omp parallel if (m >= kParallelFrom)
  {
#pragma omp for schedule(static)
    for (std::int64_t q = 0; q < m; ++q) {
      const Vec4Of<Real>& x = s[b + q];
      for (int a = 0; a < 3; ++a) {
        pk[a * m + q] = x[static_cast<std::size_t>(a)];
        pk[(4 + a) * m + q] = v[q][static_cast<std::size_t>(a)];
      }
      pk[3 * m + q] = v[q][3] != Real(0) ? radius[b + q] : nan;
    }
#pragma omp for schedule(static)
    for (std::int64_t t = 0; t < chunks; ++t)
      pair_forces<Real>(nl, t * kPairChunk, std::min(np, (t + 1) * kPairChunk), ps, k, damp, mu, scratch);
    // Ascending slot order: the partners below (their pairs negated), then those above.
#pragma omp for schedule(static)
    for (std::int64_t q = 0; q < m; ++q) {
      if (s[b + q][3] == Real(0) || v[q][3] == Real(0)) continue;
      Real fx = 0, fy = 0, fz = 0;
      for (std::int32_t t = below_row[q]; t < below_row[q + 1]; ++t) {
        const std::int32_t p = below[t];
        fx -= px[p];
        fy -= py[p];
        fz -= pz[p];
      }
      for (std::int32_t p = row[q]; p < row[q + 1]; ++p) {
        fx += px[p];
        fy += py[p];
        fz += pz[p];
      }
      force[q] = {fx, fy, fz, Real(0)};
    }
  }
}

template void dem_list_forces<float>(const NeighbourList&, const ContactDesc&, const Vec4Of<float>*, std::int64_t,
                                     const float*, DemScratch<float>&, Vec4Of<float>*);
template void dem_list_forces<double>(const NeighbourList&, const ContactDesc&, const Vec4Of<double>*, std::int64_t,
                                      const double*, DemScratch<double>&, Vec4Of<double>*);

}  // namespace drape::reference
