// The float32 implicit Euler product 8 rows at a time (AVX2, where the CPU has it): the
// blocks (implicit_blocks.hpp) of slots 8b .. 8b + 7 are kept in the lanes' order of
// LaneLinks (lane_links.hpp): the records of link k of the block's 8 slots side by side,
// one group of 8 records at L.first[b] + 8 k stored component-major (u_x of the 8 lanes,
// then u_y, u_z, β), so that a group loads as four 8-wide vectors. A padding entry (a
// slot with fewer links than the block's longest) links the slot to itself with a zero
// record: it subtracts 0 from the row.
//
// implicit_rows8_avx2 is bit for bit implicit_row_lanes (the scalar twin, the same IEEE
// operations in the same order; "avx2" does not include FMA, so nothing is contracted):
// tests/test_cpu_fast_paths.cpp.
#pragma once

#include <array>
#include <cstdint>

#include "cpu_reference/implicit_blocks.hpp"
#include "cpu_reference/lane_links.hpp"

namespace drape::reference {

// y = S x for a symmetric 3×3 stored xx, yy, zz, xy, xz, yz.
template <typename Real>
inline void sym_mul(const Real* S, Real x0, Real x1, Real x2, Real& y0, Real& y1, Real& y2) {
  y0 = S[0] * x0 + S[3] * x1 + S[4] * x2;
  y1 = S[3] * x0 + S[1] * x1 + S[5] * x2;
  y2 = S[4] * x0 + S[5] * x1 + S[2] * x2;
}

// Row i of A p, D_i p_i − Σ_k (β_k p_j + u_k (u_k · p_j)), over the lanes' layout.
inline void implicit_row_lanes(const Vec4Of<float>* p, const LaneLinks& L,
                               const ImplicitBlocks<float>::Diagonal* diag, const std::array<float, 4>* rec,
                               std::int64_t i, float& r0, float& r1, float& r2) {
  constexpr int W = LaneLinks::kLanes;
  const std::int64_t b = i / W;
  const int l = static_cast<int>(i % W);
  sym_mul(diag[i].d, p[i][0], p[i][1], p[i][2], r0, r1, r2);
  const std::int64_t first = L.first[static_cast<std::size_t>(b)];
  for (std::int32_t k = 0; k < L.most[static_cast<std::size_t>(b)]; ++k) {
    const std::int64_t e = first + static_cast<std::int64_t>(k) * W;
    const Vec4Of<float>& q = p[L.links[static_cast<std::size_t>(e + l)].other];
    const float* g = rec[e].data();
    const float ux = g[l], uy = g[W + l], uz = g[2 * W + l], be = g[3 * W + l];
    const float s = ux * q[0] + uy * q[1] + uz * q[2];
    r0 = r0 - (be * q[0] + ux * s);
    r1 = r1 - (be * q[1] + uy * s);
    r2 = r2 - (be * q[2] + uz * s);
  }
}

// The rows of slots 8b .. 8b + 7 (a lane past the last slot stands in for slot n − 1):
// out[c][l] is component c of slot 8b + l. Only where cpu_has_avx2().
void implicit_rows8_avx2(const Vec4Of<float>* p, std::int64_t n, const LaneLinks& L,
                         const ImplicitBlocks<float>::Diagonal* diag, const std::array<float, 4>* rec, std::int64_t b,
                         float out[3][8]);

}  // namespace drape::reference
