// What a frame writer is given: the simulation's own ParticleSnapshot (ids, positions,
// velocities, radii, triangles) and a FrameStamp saying which frame it is, since the
// snapshot itself carries no index, step or time.
#pragma once

#include <cstdint>

#include "drape/simulation.hpp"

namespace drape {

struct FrameStamp {
  std::int64_t index = 0;  // 0-based frame index (0 = initial state)
  std::int64_t step = 0;
  double time = 0.0;
};

// Throws drape::Error(Failure) when the arrays disagree in length, ids are not strictly
// ascending, or a triangle indexes outside the arrays. The writers rely on all three; a
// violation is a bug upstream, so it is reported rather than written as a broken file.
// `frame_index` only names the frame in the message.
void check_frame_consistent(const ParticleSnapshot& particles, std::int64_t frame_index);

}  // namespace drape
