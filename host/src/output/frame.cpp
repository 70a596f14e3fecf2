#include "output/frame.hpp"

#include <fmt/format.h>

#include "drape/error.hpp"

namespace drape {

void check_frame_consistent(const ParticleSnapshot& particles, std::int64_t frame_index) {
  const std::size_t n = particles.ids.size();
  if (particles.positions.size() != n || particles.velocities.size() != n || particles.radii.size() != n) {
    throw Error(ExitCode::Failure,
                fmt::format("internal: frame {} has {} ids but {} positions, {} velocities, {} radii",
                            frame_index, n, particles.positions.size(), particles.velocities.size(),
                            particles.radii.size()));
  }
  for (std::size_t i = 1; i < n; ++i) {
    if (particles.ids[i] <= particles.ids[i - 1]) {
      throw Error(ExitCode::Failure,
                  fmt::format("internal: frame {}: ids not strictly ascending ({} after {})",
                              frame_index, particles.ids[i], particles.ids[i - 1]));
    }
  }
  const auto count = static_cast<std::int64_t>(n);
  for (const auto& tri : particles.triangles) {
    for (const std::int64_t v : tri) {
      if (v < 0 || v >= count) {
        throw Error(ExitCode::Failure,
                    fmt::format("internal: frame {}: triangle vertex {} outside [0, {})",
                                frame_index, v, count));
      }
    }
  }
}

}  // namespace drape
