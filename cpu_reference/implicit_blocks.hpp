// The cpu backend's cache of implicit Euler's 3×3 blocks for one (state, h): within a
// CG solve every matrix–vector product and preconditioner application used to recompute
// each spring's block (a square root, four divisions, n nᵀ) from the same state. They
// are built once, when a solve first asks for them, and kept while the state vector's
// stamp (DeviceVector::stamp, renewed by as_cpu in cpu_vector.hpp) and h are unchanged.
//   link[k]: spring_system_block of link end k, all 9 entries (it is symmetric only up
//            to rounding: Eigen folds the scalar factors into one side of n nᵀ, so
//            h c (n_a) n_b and h c (n_b) n_a differ in the last bit), 36 bytes a link
//            end in float32 (a 10^6-vertex cloth: 430 MB while implicit Euler runs);
//   diagonal_inverse[i]: the inverse of slot i's diagonal block of A (free slots).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "cpu_reference/spring_terms.hpp"

namespace drape::reference {

template <typename Real>
struct ImplicitBlocks {
  std::uint64_t stamp = 0;  // of the state they belong to; 0: none yet
  double h = 0.0;
  std::vector<Mat3R<Real>> link;
  std::vector<Mat3R<Real>> diagonal_inverse;

  bool holds(std::uint64_t state_stamp, double step) const { return stamp != 0 && stamp == state_stamp && h == step; }
};

}  // namespace drape::reference
