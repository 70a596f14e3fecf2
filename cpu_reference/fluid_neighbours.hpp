// The fluid particles' neighbour lists: for each particle every other one closer than the
// support radius h, ascending. Found through a uniform grid of cell size h (the particles
// sorted by cell key, the 27 cells around each particle's looked up by binary search), so
// any extent works without a dense cell array. Written for the cpu reference only.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace drape::reference {

// Fluid loops run on OpenMP threads only from this many particles: below it a parallel
// region costs more than the loop (a 384-particle column took 4× longer on 2 threads of a
// loaded 2-core machine than on one). Every loop writes only its own particle's entries, so
// the results are the same either way.
inline constexpr std::int64_t kFluidParallelFrom = 4096;

struct NeighbourLists {
  std::vector<std::int64_t> offsets;  // size count + 1: particle i's neighbours are [offsets[i], offsets[i+1])
  std::vector<std::int32_t> index;    // indices into the positions, ascending per particle, self excluded
  std::int64_t count_of(std::int64_t i) const { return offsets[static_cast<std::size_t>(i) + 1] - offsets[static_cast<std::size_t>(i)]; }
};

// Pairs (i, j), i != j, with |x_i − x_j| < h (strict, squared distances in Real).
template <typename Real>
NeighbourLists find_neighbours(const std::vector<Eigen::Matrix<Real, 3, 1>>& x, Real h);

}  // namespace drape::reference
