// The implicit Euler system's assembly and product (implicit_blocks.hpp), scalar, and for
// float32 8 slots at a time (AVX2, where the CPU has it).
//
// The assembly: implicit_link_share is one link end's share (its record, its terms of
// D_i, its spring force with h K̃ (v − vj)), written out operation by operation so that
// implicit_assemble8_avx2 can do exactly the same 8 lanes wide.
//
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
#include <cmath>
#include <cstdint>

#include "cpu_reference/implicit_blocks.hpp"
#include "cpu_reference/lane_links.hpp"
#include "cpu_reference/packed_links.hpp"

namespace drape::reference {

// Three-term sums in the order the kernels (kernels/common/dr_vec.h DR_SUM3, after
// Eigen's) and the oracle before them use: (a + b) + c in double, a + (b + c) in float;
// a matrix's third row a + (b + c) in both (DR_SUM3_ROW2).
template <typename Real>
inline Real sum3(Real a, Real b, Real c) {
  if constexpr (sizeof(Real) == 4)
    return a + (b + c);
  else
    return (a + b) + c;
}
template <typename Real>
inline Real sum3_row2(Real a, Real b, Real c) {
  return a + (b + c);
}

// One link end of a free slot i towards j (x, v: 4-wide records; rest, stiffness, damping;
// h and h² in the backend's precision). The spring force and h K̃ (vi − vj) are added to f
// operation for operation as spring_force and spring_stiffness_block (and the kernels'
// dr_implicit_rhs_slot) compute them, so that the right-hand side keeps the oracle's
// rounding (a float32 net force is a sum of large opposing spring forces: another order
// moves it by 3e-4 relative); D[0..6) += α n nᵀ + β I (D_i, for D⁻¹) and, if j is free,
// rec = (√α n, β) (left as it is otherwise: the caller zeroes it), else D[6..12) += the
// same (M_i, the product's diagonal part). Coincident ends: nothing.
template <typename Real>
inline void implicit_link_share(const Real* xi, const Real* vi, const Real* xj, const Real* vj, Real rest, Real stiff,
                                Real damp, Real h, Real h2, bool j_free, Real D[12], Real f[3], Real* rec) {
  const Real d0 = xi[0] - xj[0], d1 = xi[1] - xj[1], d2 = xi[2] - xj[2];
  const Real l = std::sqrt(sum3(d0 * d0, d1 * d1, d2 * d2));
  if (!(l > Real(0))) return;
  const Real n0 = d0 / l, n1 = d1 / l, n2 = d2 / l;
  const Real dv0 = vi[0] - vj[0], dv1 = vi[1] - vj[1], dv2 = vi[2] - vj[2];
  const Real fs = stiff * (rest - l) - damp * sum3(dv0 * n0, dv1 * n1, dv2 * n2);
  f[0] = f[0] + fs * n0;
  f[1] = f[1] + fs * n1;
  f[2] = f[2] + fs * n2;
  Real lat = Real(1) - rest / l;  // λ, 0 for a compressed spring (the filter)
  if (lat < Real(0)) lat = Real(0);
  const Real nn00 = n0 * n0, nn11 = n1 * n1, nn22 = n2 * n2, nn01 = n0 * n1, nn02 = n0 * n2, nn12 = n1 * n2;
  const Real k00 = stiff * (nn00 + lat * (Real(1) - nn00)), k11 = stiff * (nn11 + lat * (Real(1) - nn11)),
             k22 = stiff * (nn22 + lat * (Real(1) - nn22)), k01 = stiff * (nn01 + lat * (Real(0) - nn01)),
             k02 = stiff * (nn02 + lat * (Real(0) - nn02)), k12 = stiff * (nn12 + lat * (Real(0) - nn12));
  f[0] = f[0] - sum3((h * k00) * dv0, (h * k01) * dv1, (h * k02) * dv2);
  f[1] = f[1] - sum3((h * k01) * dv0, (h * k11) * dv1, (h * k12) * dv2);
  f[2] = f[2] - sum3_row2((h * k02) * dv0, (h * k12) * dv1, (h * k22) * dv2);
  const Real hk = h2 * stiff;
  const Real alpha = h * damp + hk * (Real(1) - lat);
  const Real beta = hk * lat;
  const Real an0 = alpha * n0, an1 = alpha * n1, an2 = alpha * n2;
  D[0] = D[0] + (an0 * n0 + beta);
  D[1] = D[1] + (an1 * n1 + beta);
  D[2] = D[2] + (an2 * n2 + beta);
  D[3] = D[3] + an0 * n1;
  D[4] = D[4] + an0 * n2;
  D[5] = D[5] + an1 * n2;
  if (j_free) {
    const Real root = std::sqrt(alpha > Real(0) ? alpha : Real(0));
    rec[0] = root * n0;
    rec[1] = root * n1;
    rec[2] = root * n2;
    rec[3] = beta;
  } else {  // the block of a fixed neighbour's dropped column stays on the diagonal (M)
    D[6] = D[6] + (an0 * n0 + beta);
    D[7] = D[7] + (an1 * n1 + beta);
    D[8] = D[8] + (an2 * n2 + beta);
    D[9] = D[9] + an0 * n1;
    D[10] = D[10] + an0 * n2;
    D[11] = D[11] + an1 * n2;
  }
}

// The assembly of slots 8b .. 8b + 7 over the lanes' layout: D and f (in: their starts,
// out: with the links' shares) per lane, and the block's records written into rec
// (the whole groups, padding zero). A lane past the last slot stands in for slot n − 1
// (its sums are not used). Only where cpu_has_avx2(); bit for bit implicit_link_share.
// One CG update of rows 8b .. 8b + 7 (all < n): x += a p, r += minus_a ap, z = D⁻¹ r
// (w kept in x and r, 0 in z), and each row's r·r and r·z terms in double (summed by the
// caller in row order), as the scalar update does.
void implicit_advance8_avx2(Vec4Of<float>* x, Vec4Of<float>* r, Vec4Of<float>* z, const Vec4Of<float>* p,
                            const Vec4Of<float>* ap, const ImplicitBlocks<float>::Sym3* inverse, float a, float minus_a,
                            std::int64_t b, double rr[8], double rz[8]);

void implicit_assemble8_avx2(const Vec4Of<float>* s, std::int64_t n, const LaneLinks& L,
                             const LinkParams<float>* params, float h, float h2, std::int64_t b, float D[12][8],
                             float f[3][8], std::array<float, 4>* rec);

// y = S x for a symmetric 3×3 stored xx, yy, zz, xy, xz, yz.
template <typename Real>
inline void sym_mul(const Real* S, Real x0, Real x1, Real x2, Real& y0, Real& y1, Real& y2) {
  y0 = S[0] * x0 + S[3] * x1 + S[4] * x2;
  y1 = S[3] * x0 + S[1] * x1 + S[5] * x2;
  y2 = S[4] * x0 + S[5] * x1 + S[2] * x2;
}

// Row i of A p, M_i p_i + Σ_k (β_k d + u_k (u_k · d)) with d = p_i − p_j, over the lanes'
// layout.
inline void implicit_row_lanes(const Vec4Of<float>* p, const LaneLinks& L, const std::int32_t* other,
                               const ImplicitBlocks<float>::Sym3* diag, const std::array<float, 4>* rec,
                               std::int64_t i, float& r0, float& r1, float& r2) {
  constexpr int W = LaneLinks::kLanes;
  const std::int64_t b = i / W;
  const int l = static_cast<int>(i % W);
  sym_mul(diag[i].data(), p[i][0], p[i][1], p[i][2], r0, r1, r2);
  const std::int64_t first = L.first[static_cast<std::size_t>(b)];
  for (std::int32_t k = 0; k < L.most[static_cast<std::size_t>(b)]; ++k) {
    const std::int64_t e = first + static_cast<std::int64_t>(k) * W;
    const Vec4Of<float>& q = p[other[e + l]];
    const float* g = rec[e].data();
    const float ux = g[l], uy = g[W + l], uz = g[2 * W + l], be = g[3 * W + l];
    const float d0 = p[i][0] - q[0], d1 = p[i][1] - q[1], d2 = p[i][2] - q[2];
    const float s = ux * d0 + uy * d1 + uz * d2;
    r0 = r0 + (be * d0 + ux * s);
    r1 = r1 + (be * d1 + uy * s);
    r2 = r2 + (be * d2 + uz * s);
  }
}

// (`other`: L.links' other slots alone, 4 bytes a link end instead of 8.)
// The rows of slots 8b .. 8b + 7 (a lane past the last slot stands in for slot n − 1):
// out[c][l] is component c of slot 8b + l. Only where cpu_has_avx2().
void implicit_rows8_avx2(const Vec4Of<float>* p, std::int64_t n, const LaneLinks& L, const std::int32_t* other,
                         const ImplicitBlocks<float>::Sym3* diag, const std::array<float, 4>* rec, std::int64_t b,
                         float out[3][8]);

}  // namespace drape::reference
