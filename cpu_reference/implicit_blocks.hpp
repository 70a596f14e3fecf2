// The cpu backend's implicit Euler system for one (state, h), assembled once per step
// into a block CSR over the vertices (the spring CSR's own order) and kept while the
// state vector's stamp (DeviceVector::stamp, renewed by as_cpu in cpu_vector.hpp) and h
// are unchanged. implicit_rhs() builds it in the same pass as the right-hand side (one
// square root per link end a step, for both); implicit_matvec / implicit_precondition
// build it on their own when asked first.
//
// A spring's block of A (spring_system_block: h c n nᵀ + h² K̃, K̃ the filtered stiffness
// k (n nᵀ + λ (I − n nᵀ)), λ = max(0, 1 − L0/l)) is written α n nᵀ + β I with
//   α = h c + h² k (1 − λ) ≥ 0,   β = h² k λ ≥ 0,
// and stored as the 4 reals (u = √α n, β): B d = β d + u (u · d), 16 bytes a link end in
// float32 where the full 3×3 block took 36, and 15 flops a product instead of 21.
//   link[k]:     (u, β) of link end k of slot i towards j; all zero unless both i and j
//                are free (a fixed neighbour's column is dropped, as CG's filter wants);
//   diagonal[i]: M_i = m_i (1 + h drag) I + the blocks of i's links to fixed neighbours
//                (the identity for a fixed or dead slot), so that A's row i is
//                  M_i p_i + Σ_k (β_k d + u_k (u_k · d)),  d = p_i − p_j:
//                the differences first, as the oracle always formed B (p_i − p_j). The
//                other grouping, D_i p_i − Σ_k B_k p_j, subtracts sums ~200× larger than
//                the row on this cloth (h² k / m = 55, Σ n nᵀ ≈ 4 I in plane) and raised float32's
//                residual floor: 0.35 mm RMS off the reference at cg_tolerance 1e-4
//                where the difference form stays at 0.07 mm;
//   inverse[i]:  D_i⁻¹, D_i = m_i (1 + h drag) I + Σ_k (α_k n_k n_kᵀ + β_k I) over all of
//                i's links (the block-Jacobi preconditioner; zero for a fixed or dead slot);
//                both symmetric, xx, yy, zz, xy, xz, yz, in arrays of their own (the
//                product reads only M, the CG update only D⁻¹), one entry longer than the
//                slots so that a 16-byte load at an entry's 5th real stays inside;
//   free[i]:     0 for a fixed or dead slot, whose row of A p copies p_i (w included).
// A fixed neighbour's entry of p is multiplied by a zero record, not skipped: it must be
// finite (CG's vectors hold zeros there; the old per-link product never read it).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace drape::reference {

template <typename Real>
struct ImplicitBlocks {
  std::uint64_t stamp = 0;  // of the state they belong to; 0: none yet
  double h = 0.0;
  std::vector<std::array<Real, 4>> link;
  using Sym3 = std::array<Real, 6>;
  std::vector<Sym3> diagonal, inverse;
  std::vector<std::uint8_t> free;  // per slot: 1 for an unknown of the system, 0 for a fixed or dead slot

  bool holds(std::uint64_t state_stamp, double step) const { return stamp != 0 && stamp == state_stamp && h == step; }
};

}  // namespace drape::reference
