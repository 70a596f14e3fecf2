// One particle as it travels between ranks: what a rank needs to own it (migration) or
// to see it as a ghost (halo). Plain bytes, sent as MPI_BYTE.
#pragma once

#include <cstdint>
#include <type_traits>

#include "drape/scene.hpp"

namespace drape::mpi {

struct ParticleRecord {
  std::int64_t id = 0;  // the single-process run's id
  Vec3 x{0, 0, 0};
  Vec3 v{0, 0, 0};
  double mass = 0.0;
  double radius = 0.0;
  std::int64_t pinned = 0;  // 0 or 1 (a full word: no padding bytes go over the wire)
};
static_assert(std::is_trivially_copyable_v<ParticleRecord>);
static_assert(sizeof(ParticleRecord) == 10 * 8, "no padding: records are sent as raw bytes");

// A ghost refresh carries the moving part only.
struct GhostState {
  Vec3 x{0, 0, 0};
  Vec3 v{0, 0, 0};
};
static_assert(sizeof(GhostState) == 6 * 8);

}  // namespace drape::mpi
