#include "cpu_reference/dem_list.hpp"

#include <omp.h>

#include <algorithm>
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
// Pairs per block of the one-thread pass: their forces stay in L1 between the vectorised
// loop that computes them and the scatter that adds them.
constexpr std::int64_t kScatterBlock = 256;

// Position q's sphere into the packed arrays (n = m + b slots; dead: NaN radius).
template <typename Real>
inline void pack_one(const Vec4Of<Real>* s, std::int64_t b, std::int64_t m, const Real* radius, Real* pk,
                     std::int64_t q) {
  const std::int64_t n = m + b;
  const Vec4Of<Real>& x = s[b + q];
  const Vec4Of<Real>& v = s[n + b + q];
  for (int a = 0; a < 3; ++a) {
    pk[a * m + q] = x[static_cast<std::size_t>(a)];
    pk[(4 + a) * m + q] = v[static_cast<std::size_t>(a)];
  }
  pk[3 * m + q] = v[3] != Real(0) ? radius[b + q] : std::numeric_limits<Real>::quiet_NaN();
}

template <typename Real>
void pack(const Vec4Of<Real>* s, std::int64_t b, std::int64_t m, const Real* radius, Real* pk) {
  for (std::int64_t q = 0; q < m; ++q) pack_one<Real>(s, b, m, radius, pk, q);
}

// One thread: blocks of pairs computed by the vectorised loop, then added to both spheres
// in pair order (lower slot +, higher slot −). Pairs are sorted by lower slot, then higher,
// so each sphere receives its partners below (ascending), then those above (ascending):
// the very sums, in the very order, of the gather below, hence the same bits, without
// the transpose's indirection or a second pass over all pairs.
template <typename Real>
void scatter_forces(const NeighbourList& nl, std::int64_t m, Packed<Real> ps, Real k, Real damp, Real mu,
                    DemScratch<Real>& scratch, Vec4Of<Real>* force) {
  const std::int64_t np = nl.pairs();
  for (std::int64_t q = 0; q < m; ++q) force[q] = {Real(0), Real(0), Real(0), Real(0)};
  const std::int32_t* first = nl.first.data();
  const std::int32_t* second = nl.second.data();
  const Real* px = scratch.fx.data();
  const Real* py = scratch.fy.data();
  const Real* pz = scratch.fz.data();
  for (std::int64_t p0 = 0; p0 < np; p0 += kScatterBlock) {
    const std::int64_t p1 = std::min(np, p0 + kScatterBlock);
    pair_forces<Real>(nl, p0, p1, ps, k, damp, mu, scratch);
    for (std::int64_t p = p0; p < p1; ++p) {
      Vec4Of<Real>& fi = force[first[p]];
      Vec4Of<Real>& fj = force[second[p]];
      fi[0] += px[p];
      fi[1] += py[p];
      fi[2] += pz[p];
      fj[0] -= px[p];
      fj[1] -= py[p];
      fj[2] -= pz[p];
    }
  }
}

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
  const Real k = Real(c.stiffness), damp = Real(c.damping), mu = Real(c.friction);
  const std::int32_t* row = nl.row.data();
  const std::int32_t* below_row = nl.below_row.data();
  const std::int32_t* below = nl.below.data();
  const Real* px = scratch.fx.data();
  const Real* py = scratch.fy.data();
  const Real* pz = scratch.fz.data();
  const std::int64_t chunks = (np + kPairChunk - 1) / kPairChunk;
  if (m < kParallelFrom || omp_get_max_threads() == 1) {
    pack<Real>(s, b, m, radius, pk);
    scatter_forces<Real>(nl, m, ps, k, damp, mu, scratch, force);
    return;
  }
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (std::int64_t q = 0; q < m; ++q) pack_one<Real>(s, b, m, radius, pk, q);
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
