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

// The pairs of [p0, p1) in contact (0 < d2 < rr², both live: a dead sphere's radius is
// NaN), written to hits; returns their count. Most listed pairs are not in contact (the
// list holds the skin too), and the force costs four divisions and two roots, so only the
// contacts go on to contact_loop. The other pairs' force is exactly +0 (dem_pair), whose
// sum leaves every partial sum as it is (a sum that starts at +0 is never −0).
template <typename Real>
__attribute__((always_inline)) inline std::int32_t contact_filter(const std::int32_t* __restrict first,
                                                                  const std::int32_t* __restrict second,
                                                                  std::int64_t p0, std::int64_t p1, Packed<Real> s,
                                                                  std::int32_t* __restrict hits) {
  std::int32_t count = 0;
  for (std::int64_t p = p0; p < p1; ++p) {
    const std::int32_t i = first[p], j = second[p];
    const Real dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i], dz = s.z[j] - s.z[i];
    const Real rr = s.r[i] + s.r[j];
    const Real d2 = dx * dx + (dy * dy + dz * dz);
    hits[count] = static_cast<std::int32_t>(p);
    count += (d2 < rr * rr) & (d2 != Real(0));
  }
  return count;
}

// The force on the lower sphere of each pair hits[0 .. count): both spheres' data
// gathered, then dem_pair. No branch and no call, so that it vectorises. Always inlined,
// so that the AVX2 version below compiles it for AVX2.
template <typename Real>
__attribute__((always_inline)) inline void contact_loop(const std::int32_t* __restrict first,
                                                        const std::int32_t* __restrict second,
                                                        const std::int32_t* __restrict hits, std::int32_t count,
                                                        Packed<Real> s, Real k, Real damp, Real mu,
                                                        Real* __restrict fx, Real* __restrict fy, Real* __restrict fz) {
  for (std::int32_t t = 0; t < count; ++t) {
    const std::int32_t p = hits[t];
    const std::int32_t i = first[p], j = second[p];
    const Real dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i], dz = s.z[j] - s.z[i];
    const Real rr = s.r[i] + s.r[j];
    const Real d2 = dx * dx + (dy * dy + dz * dz);
    dem_pair<Real>(dx, dy, dz, rr, d2, s.vx[j] - s.vx[i], s.vy[j] - s.vy[i], s.vz[j] - s.vz[i], k, damp, mu, fx[t],
                   fy[t], fz[t]);
  }
}

// Per block of pairs: the contacts (hits) and their forces (fx, fy, fz by hit); returns
// the number of contacts.
template <typename Real>
__attribute__((always_inline)) inline std::int32_t block_loop(const std::int32_t* first, const std::int32_t* second,
                                                              std::int64_t p0, std::int64_t p1, Packed<Real> s, Real k,
                                                              Real damp, Real mu, std::int32_t* hits, Real* fx,
                                                              Real* fy, Real* fz) {
  const std::int32_t count = contact_filter<Real>(first, second, p0, p1, s, hits);
  contact_loop<Real>(first, second, hits, count, s, k, damp, mu, fx, fy, fz);
  return count;
}

// The same compiled for AVX2 (gathers, 4 doubles or 8 floats a vector) for CPUs that
// have it; the library itself targets every x86-64. "avx2" has no FMA, so no multiply-add
// is contracted and both versions give the same bits.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define DRAPE_DEM_AVX2 1
template <typename Real>
__attribute__((target("avx2"))) std::int32_t block_loop_avx2(const std::int32_t* first, const std::int32_t* second,
                                                             std::int64_t p0, std::int64_t p1, Packed<Real> s, Real k,
                                                             Real damp, Real mu, std::int32_t* hits, Real* fx, Real* fy,
                                                             Real* fz) {
  return block_loop<Real>(first, second, p0, p1, s, k, damp, mu, hits, fx, fy, fz);
}
#endif

// Pairs per block: the hits and their forces stay in L1 between the loops.
constexpr std::int64_t kBlock = 256;

// The contacts of the pairs [p0, p1) with p1 − p0 ≤ kBlock, as block_loop.
template <typename Real>
struct Block {
  alignas(32) std::int32_t hits[kBlock];
  alignas(32) Real fx[kBlock];
  alignas(32) Real fy[kBlock];
  alignas(32) Real fz[kBlock];
  std::int32_t count = 0;
  void compute(const NeighbourList& nl, std::int64_t p0, std::int64_t p1, Packed<Real> s, Real k, Real damp, Real mu) {
#if DRAPE_DEM_AVX2
    if (cpu_has_avx2()) {
      count = block_loop_avx2<Real>(nl.first.data(), nl.second.data(), p0, p1, s, k, damp, mu, hits, fx, fy, fz);
      return;
    }
#endif
    count = block_loop<Real>(nl.first.data(), nl.second.data(), p0, p1, s, k, damp, mu, hits, fx, fy, fz);
  }
};

// Many threads: the force of every pair of [p0, p1) into out (+0 where not in contact).
template <typename Real>
void pair_forces(const NeighbourList& nl, std::int64_t p0, std::int64_t p1, Packed<Real> s, Real k, Real damp,
                 Real mu, DemScratch<Real>& out) {
  Block<Real> blk;
  for (std::int64_t q0 = p0; q0 < p1; q0 += kBlock) {
    const std::int64_t q1 = std::min(p1, q0 + kBlock);
    for (std::int64_t p = q0; p < q1; ++p) out.fx[p] = out.fy[p] = out.fz[p] = Real(0);
    blk.compute(nl, q0, q1, s, k, damp, mu);
    for (std::int32_t t = 0; t < blk.count; ++t) {
      const std::int32_t p = blk.hits[t];
      out.fx[p] = blk.fx[t];
      out.fy[p] = blk.fy[t];
      out.fz[p] = blk.fz[t];
    }
  }
}

// A parallel region costs a few µs to start: worth it from a few hundred spheres on.
constexpr std::int64_t kParallelFrom = 512;
constexpr std::int64_t kPairChunk = 2048;  // pairs per work item of the pair pass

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

// One thread: the contacts of each block of pairs, added to both spheres in pair order
// (lower slot +, higher slot −). Pairs are sorted by lower slot, then higher, so each
// sphere receives its partners below (ascending), then those above (ascending): the very
// sums, in the very order, of the gather below, hence the same bits, without the per-pair
// arrays, the transpose's indirection or a second pass. A run of pairs of one lower
// sphere sums in registers (its higher partners are all later slots).
template <typename Real>
void scatter_forces(const NeighbourList& nl, std::int64_t m, Packed<Real> ps, Real k, Real damp, Real mu,
                    Vec4Of<Real>* force) {
  const std::int64_t np = nl.pairs();
  for (std::int64_t q = 0; q < m; ++q) force[q] = {Real(0), Real(0), Real(0), Real(0)};
  const std::int32_t* first = nl.first.data();
  const std::int32_t* second = nl.second.data();
  Block<Real> blk;
  std::int32_t cur = -1;
  Real ax = 0, ay = 0, az = 0;
  for (std::int64_t p0 = 0; p0 < np; p0 += kBlock) {
    blk.compute(nl, p0, std::min(np, p0 + kBlock), ps, k, damp, mu);
    for (std::int32_t t = 0; t < blk.count; ++t) {
      const std::int32_t p = blk.hits[t], i = first[p];
      if (i != cur) {
        if (cur >= 0) force[cur] = {ax, ay, az, Real(0)};
        cur = i;
        ax = force[i][0];
        ay = force[i][1];
        az = force[i][2];
      }
      ax += blk.fx[t];
      ay += blk.fy[t];
      az += blk.fz[t];
      Vec4Of<Real>& fj = force[second[p]];
      fj[0] -= blk.fx[t];
      fj[1] -= blk.fy[t];
      fj[2] -= blk.fz[t];
    }
  }
  if (cur >= 0) force[cur] = {ax, ay, az, Real(0)};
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
  const Vec4Of<Real>* v = s + n + b;
  const Real k = Real(c.stiffness), damp = Real(c.damping), mu = Real(c.friction);
  const std::int32_t* row = nl.row.data();
  const std::int32_t* below_row = nl.below_row.data();
  const std::int32_t* below = nl.below.data();
  const std::int64_t chunks = (np + kPairChunk - 1) / kPairChunk;
  if (m < kParallelFrom || omp_get_max_threads() == 1) {
    pack<Real>(s, b, m, radius, pk);
    scatter_forces<Real>(nl, m, ps, k, damp, mu, force);
    return;
  }
  scratch.fx.resize(static_cast<std::size_t>(np));
  scratch.fy.resize(static_cast<std::size_t>(np));
  scratch.fz.resize(static_cast<std::size_t>(np));
  const Real* px = scratch.fx.data();
  const Real* py = scratch.fy.data();
  const Real* pz = scratch.fz.data();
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
