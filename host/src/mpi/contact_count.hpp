// The contact count of a decomposed run: each pair once over all ranks.
#pragma once

#include <cstdint>
#include <vector>

#include "mpi/particle_record.hpp"

namespace drape::mpi {

// Pairs (i owned, j owned or ghost) with |xi − xj| < ri + rj, neither pinned (the
// backends' rule: a pinned particle's inverse mass is 0), counted when id_i < id_j: so
// the rank owning a pair's lower id counts it, and the sum over ranks counts each pair
// once. `cell` >= the largest contact diameter (a hashed grid of that cell). The ghosts
// must cover the contact diameter around the owned particles.
std::int64_t count_owned_contacts(const std::vector<ParticleRecord>& owned, const std::vector<ParticleRecord>& ghosts,
                                  double cell);

}  // namespace drape::mpi
