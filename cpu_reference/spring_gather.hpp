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
      // The lanes' operands, built from whole-vector initialisers (element by element
      // stores to a vector would reload it through memory: a store-forwarding stall).
      const Vec4Of<Real>* xj[4];
      const Vec4Of<Real>* vj[4];
      const LinkParams<Real>* q[4];
      for (int l = 0; l < 4; ++l) {
        // A lane past its slot's links reads its own slot (and adds nothing).
        const PackedLink p = k < count[l] ? links[first[l] + k] : PackedLink{static_cast<std::int32_t>(slot[l]), 0};
        xj[l] = &s[p.other];
        vj[l] = &s[n + p.other];
        q[l] = &params[p.param];
      }
      const V xjx = {(*xj[0])[0], (*xj[1])[0], (*xj[2])[0], (*xj[3])[0]};
      const V xjy = {(*xj[0])[1], (*xj[1])[1], (*xj[2])[1], (*xj[3])[1]};
      const V xjz = {(*xj[0])[2], (*xj[1])[2], (*xj[2])[2], (*xj[3])[2]};
      const V vjx = {(*vj[0])[0], (*vj[1])[0], (*vj[2])[0], (*vj[3])[0]};
      const V vjy = {(*vj[0])[1], (*vj[1])[1], (*vj[2])[1], (*vj[3])[1]};
      const V vjz = {(*vj[0])[2], (*vj[1])[2], (*vj[2])[2], (*vj[3])[2]};
      const V rest = {q[0]->rest_length, q[1]->rest_length, q[2]->rest_length, q[3]->rest_length};
      const V stiff = {q[0]->stiffness, q[1]->stiffness, q[2]->stiffness, q[3]->stiffness};
      const V damp = {q[0]->damping, q[1]->damping, q[2]->damping, q[3]->damping};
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
