// The DEM contact forces of the cpu backend over the neighbour list (neighbour_list.hpp):
// each listed pair is evaluated once, in a flat loop over pairs that the compiler
// vectorises, into a per-pair force; every free sphere then sums its pairs' forces in
// ascending slot order (negated where it is the higher slot, which is exact: dem_pair.hpp).
// On one thread the pairs are instead added to both spheres in pair order, which is the
// same order per sphere. No atomics and no per-thread buffers: the same bits for any number of threads, and the
// bits of dem_force (contacts.hpp), the brute-force oracle, for every sphere.
#pragma once

#include <cstdint>
#include <vector>

#include "cpu_reference/cpu_vector.hpp"
#include "cpu_reference/neighbour_list.hpp"

namespace drape::reference {

// Scratch of dem_list_forces: the spheres' x, y, z, radius (NaN: dead, so that no pair
// with it is a contact), vx, vy, vz by position, one array after the other, and per
// listed pair the force on its lower slot.
template <typename Real>
struct DemScratch {
  std::vector<Real> spheres;
  std::vector<Real> fx, fy, fz;
};

// force[k] (sortable position k) of every free (live, unpinned) sphere; other entries
// are unspecified (one thread writes sums there too, many leave them). s: the state (positions [0, n), velocities [n, 2n)).
template <typename Real>
void dem_list_forces(const NeighbourList& nl, const ContactDesc& c, const Vec4Of<Real>* s, std::int64_t n,
                     const Real* radius, DemScratch<Real>& scratch, Vec4Of<Real>* force);

}  // namespace drape::reference
