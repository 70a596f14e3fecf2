// The constants of the cloth self-collision grid (feature "cloth_self_collision"), from
// the system description: one function for every backend, so that all build the same
// grid; the same cells and keys give the same order of summation, hence results equal to
// the cpu reference's.
//   cell size = 1.001 × the largest pair distance (the largest thickness among the
//   self-colliding vertices), so two vertices that touch have cell coordinates that differ
//   by at most 1 per axis and the 27 cells around a vertex hold every partner; cells from
//   origin 0 (q = floor(x · (1 / cell size)), the broad phase's cell_of);
//   keys: ContactDesc's HashedGrid hash into a table of next_pow2(2 m) entries, m the
//   number of self-colliding vertices.
// Disabled (nothing ever touches) when there are no such vertices, no iterations or no
// thickness.
#pragma once

#include <algorithm>
#include <cstdint>

#include "backends/backend.hpp"

namespace drape {

struct SelfCollisionGridParams {
  bool enabled = false;
  double cell_size = 1.0;
  std::uint32_t mask = 0;  // hash table size − 1
};

inline SelfCollisionGridParams self_collision_grid_params(const SystemDesc& desc) {
  SelfCollisionGridParams p;
  if (desc.self_slots.empty() || desc.self_collision_iterations <= 0) return p;
  double r_max = 0.0;
  for (auto s : desc.self_slots) r_max = std::max(r_max, desc.radius.at(static_cast<std::size_t>(s)));
  if (!(r_max > 0.0)) return p;
  p.enabled = true;
  p.cell_size = 1.001 * r_max;
  std::uint64_t table = 1;
  while (table < 2 * desc.self_slots.size()) table <<= 1;
  p.mask = static_cast<std::uint32_t>(table - 1);
  return p;
}

// The hashed grid of these params as a ContactDesc (for the broad phase's cell and key
// helpers).
inline ContactDesc self_collision_table(const SelfCollisionGridParams& p) {
  ContactDesc c;
  c.broad_phase = BroadPhase::HashedGrid;
  c.hash_table_size = static_cast<std::int64_t>(p.mask) + 1;
  c.cell_size = p.cell_size;
  c.grid_origin = {0, 0, 0};
  return c;
}

}  // namespace drape
