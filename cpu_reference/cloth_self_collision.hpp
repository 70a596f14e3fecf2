// Cloth self-collision on the cpu reference (feature "cloth_self_collision", formulas in
// backends/backend.hpp at resolve_self_collisions): vertex–vertex repulsion within the
// thickness. Cloth vertices never change slots (their CSR spring lists hold slots), so
// this does not use the sphere–sphere broad phase (which reorders the sortable range):
// it keeps its own uniform hashed grid over the cloth vertices only, rebuilt at every
// Jacobi sweep from the positions at the sweep start, with the constants of
// backends/self_collision_grid.hpp (cell, hash table) and the broad phase's cell_of /
// cell_key / neighbour_keys; keys are counting-sorted stably.
// Each sweep is two per-vertex gathers (counts, then corrections), each reading only the
// sweep's start state: the result does not depend on thread order or count. The device
// backends run the same gathers (kernels/common/dr_self_collision.h) in the same order of
// summation.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "backends/backend.hpp"
#include "cpu_reference/cpu_vector.hpp"

namespace drape::reference {

// Static data of self-collision (from SystemDesc) and the grid's scratch.
struct SelfCollisionGrid {
  std::vector<std::int32_t> slots;            // desc.self_slots
  std::vector<std::int64_t> exclusion_offsets;  // desc.self_exclusion_offsets
  std::vector<std::int32_t> exclusions;       // desc.self_exclusions
  std::int32_t iterations = 0;
  ContactDesc table;  // the hashed grid: cell size, hash table (backends/self_collision_grid.hpp)
  // Per sweep: per vertex k its cell and key; sorted vertex order; per key its range.
  std::vector<std::array<std::int32_t, 3>> cells;
  std::vector<std::uint32_t> keys;
  std::vector<std::int32_t> order;
  std::vector<std::int32_t> start, count;
  std::vector<std::int32_t> approaching, contacts;
  bool enabled() const { return !slots.empty() && iterations > 0; }
};

// Fills `g` from the system description (radius: per slot).
void self_collision_setup(SelfCollisionGrid& g, const SystemDesc& desc);

// desc.self_collision_iterations Jacobi sweeps on the state (positions [0, n), velocities
// [n, 2n)), radius per slot.
template <typename Real>
void self_collision_sweeps(SelfCollisionGrid& g, std::vector<Vec4Of<Real>>& state, std::int64_t n,
                           const std::vector<Real>& radius);

}  // namespace drape::reference
