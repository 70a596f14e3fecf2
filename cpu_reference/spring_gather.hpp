// The spring-force gather of 4 consecutive slots at once, one SIMD lane per slot (GCC /
// Clang vector extensions: SSE on x86-64, whatever the target has elsewhere); float32
// only: float64 keeps the scalar spring_force() per slot (see below).
//
// A cloth vertex sums 12 springs, each a square root and three divisions: the scalar
// gather was bound by those, not by memory. Each lane does exactly what spring_force()
// (spring_terms.hpp) does for its slot, in the same order, with the same correctly
// rounded IEEE operations (no fused multiply-add: the project builds with ISO C++, where
// GCC does not contract), so the sums are bit for bit the scalar ones:
//   d = xi − xj, l = sqrt(d.x² + (d.y² + d.z²))   (Eigen's squaredNorm order)
//   n = d / l, f += (k (L0 − l) − c ((vi − vj)·n)) n, the dot in the same order,
// and a spring with !(l > 0) adds nothing (the scalar code adds +0, which changes no sum
// that starts at +0). Lanes past a slot's own link count add nothing either.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include <Eigen/Core>

#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/packed_links.hpp"
#include "cpu_reference/spring_terms.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drape::reference {

template <typename Real>
struct Lanes4 {
  typedef Real type __attribute__((vector_size(4 * sizeof(Real))));
};

// In place: a 32-byte vector passed or returned by value changes the ABI without AVX.
inline void lane_sqrt(float __attribute__((vector_size(16))) & v) {
#if defined(__SSE2__)
  v = _mm_sqrt_ps(v);
#else
  for (int l = 0; l < 4; ++l) v[l] = std::sqrt(v[l]);
#endif
}

inline void lane_sqrt(double __attribute__((vector_size(32))) & v) {
  for (int l = 0; l < 4; ++l) v[l] = std::sqrt(v[l]);  // correctly rounded, lane by lane
}

// Lanes' operands from four 16-byte records (x, y, z, w): the vectors of their x, y and
// z components. On SSE each record is one load and a 4×4 transpose (as _MM_TRANSPOSE4_PS)
// makes the vectors: 4 loads and 6 shuffles, where building them from scalars took 12
// loads and about as many inserts, which bound the gather (measured 2026-12-17).
template <typename V, typename Real>
inline void load_transposed3(const Real* r0, const Real* r1, const Real* r2, const Real* r3, V& x, V& y, V& z) {
#if defined(__SSE2__)
  if constexpr (sizeof(Real) == 4) {
    const __m128 a = _mm_loadu_ps(r0), b = _mm_loadu_ps(r1), c = _mm_loadu_ps(r2), d = _mm_loadu_ps(r3);
    const __m128 ab01 = _mm_unpacklo_ps(a, b), cd01 = _mm_unpacklo_ps(c, d);  // a0 b0 a1 b1, c0 d0 c1 d1
    const __m128 ab23 = _mm_unpackhi_ps(a, b), cd23 = _mm_unpackhi_ps(c, d);  // a2 b2 a3 b3, c2 d2 c3 d3
    x = _mm_movelh_ps(ab01, cd01);                                           // a0 b0 c0 d0
    y = _mm_movehl_ps(cd01, ab01);                                           // a1 b1 c1 d1
    z = _mm_movelh_ps(ab23, cd23);                                           // a2 b2 c2 d2
    return;
  }
#endif
  x = V{r0[0], r1[0], r2[0], r3[0]};
  y = V{r0[1], r1[1], r2[1], r3[1]};
  z = V{r0[2], r1[2], r2[2], r3[2]};
}

// a + b + c in the order Eigen sums a 3-vector's squaredNorm() and dot(): its unrolled
// reduction is a + (b + c) unless it vectorizes the first two terms as one packet (double
// on SSE2: packets of 2), which gives (a + b) + c.
// (An out parameter, as lane_sqrt works in place.)
template <typename V>
inline void sum3(V& out, const V& a, const V& b, const V& c) {
  using Scalar = std::remove_reference_t<decltype(a[0])>;
  if constexpr (Eigen::internal::packet_traits<Scalar>::Vectorizable && Eigen::internal::packet_traits<Scalar>::size == 2)
    out = (a + b) + c;
  else
    out = a + (b + c);
}

// Sum of the spring forces on slots i0 .. i0 + lanes − 1 (lanes <= 4) over their CSR
// links: force[c][l] = component c of slot i0 + l's sum. s = state (positions [0, n),
// velocities [n, 2n)).
template <typename Real>
void spring_forces4(const Vec4Of<Real>* s, std::int64_t n, const std::int64_t* offsets, const PackedLink* links,
                    const LinkParams<Real>* params, std::int64_t i0, int lanes, Real force[3][4]) {
  using V = typename Lanes4<Real>::type;
  std::int64_t first[4], slot[4];
  int count[4];
  int most = 0;
  for (int l = 0; l < 4; ++l) {
    const std::int64_t i = slot[l] = i0 + std::min(l, lanes - 1);
    first[l] = offsets[i];
    count[l] = l < lanes ? static_cast<int>(offsets[i + 1] - offsets[i]) : 0;
    most = std::max(most, count[l]);
  }
  if constexpr (sizeof(Real) == 8) {
    // float64: 4 lanes of double are two SSE2 registers, and GCC's split of the 32-byte
    // vectors measured 2x slower than the scalar gather: each lane runs spring_force().
    for (int l = 0; l < 4; ++l) {
      const std::int64_t i = slot[l];
      const Vec3R<Real> xi(s[i][0], s[i][1], s[i][2]), vi(s[n + i][0], s[n + i][1], s[n + i][2]);
      Vec3R<Real> f = Vec3R<Real>::Zero();
      for (int k = 0; k < count[l]; ++k) {
        const PackedLink& p = links[first[l] + k];
        const Vec4Of<Real>& xj = s[p.other];
        const Vec4Of<Real>& vj = s[n + p.other];
        f += spring_force<Real>(xi, vi, Vec3R<Real>(xj[0], xj[1], xj[2]), Vec3R<Real>(vj[0], vj[1], vj[2]),
                                unpack_link(p, params[p.param]));
      }
      for (int c = 0; c < 3; ++c) force[c][l] = f[c];
    }
    return;
  }
  V fx = {0, 0, 0, 0}, fy = fx, fz = fx;
  if (most > 0) {
    const Vec4Of<Real>& x0 = s[slot[0]], &x1 = s[slot[1]], &x2 = s[slot[2]], &x3 = s[slot[3]];
    const Vec4Of<Real>& v0 = s[n + slot[0]], &v1 = s[n + slot[1]], &v2 = s[n + slot[2]], &v3 = s[n + slot[3]];
    const V xix = {x0[0], x1[0], x2[0], x3[0]}, xiy = {x0[1], x1[1], x2[1], x3[1]}, xiz = {x0[2], x1[2], x2[2], x3[2]};
    const V vix = {v0[0], v1[0], v2[0], v3[0]}, viy = {v0[1], v1[1], v2[1], v3[1]}, viz = {v0[2], v1[2], v2[2], v3[2]};
    const V zero = {0, 0, 0, 0};
    for (int k = 0; k < most; ++k) {
      // The lanes' operands, as whole vectors (element by element stores to a vector
      // would reload it through memory: a store-forwarding stall).
      const Real* xj[4];
      const Real* vj[4];
      const Real* q[4];
      for (int l = 0; l < 4; ++l) {
        // A lane past its slot's links reads its own slot (and adds nothing).
        const PackedLink p = k < count[l] ? links[first[l] + k] : PackedLink{static_cast<std::int32_t>(slot[l]), 0};
        xj[l] = s[p.other].data();
        vj[l] = s[n + p.other].data();
        q[l] = &params[p.param].rest_length;
      }
      V xjx, xjy, xjz, vjx, vjy, vjz, rest, stiff, damp;
      load_transposed3(xj[0], xj[1], xj[2], xj[3], xjx, xjy, xjz);
      load_transposed3(vj[0], vj[1], vj[2], vj[3], vjx, vjy, vjz);
      load_transposed3(q[0], q[1], q[2], q[3], rest, stiff, damp);
      const V live = {Real(k < count[0]), Real(k < count[1]), Real(k < count[2]), Real(k < count[3])};
      const V dx = xix - xjx, dy = xiy - xjy, dz = xiz - xjz;
      V len;
      sum3(len, dx * dx, dy * dy, dz * dz);
      lane_sqrt(len);
      const V nx = dx / len, ny = dy / len, nz = dz / len;
      const V elastic = stiff * (rest - len);
      const V ux = vix - vjx, uy = viy - vjy, uz = viz - vjz;
      V along;
      sum3(along, ux * nx, uy * ny, uz * nz);
      const V damping = damp * along;
      const V coef = elastic - damping;
      const auto take = (len > zero) & (live > zero);  // all-ones lanes: this spring counts
      fx += take ? coef * nx : zero;
      fy += take ? coef * ny : zero;
      fz += take ? coef * nz : zero;
    }
  }
  for (int l = 0; l < 4; ++l) {
    force[0][l] = fx[l];
    force[1][l] = fy[l];
    force[2][l] = fz[l];
  }
}

}  // namespace drape::reference
