#include "output/frame_data.hpp"

#include <fmt/format.h>

#include "drape/error.hpp"

namespace drape {

void check_frame_consistent(const FrameData& frame) {
  const std::size_t n = frame.ids.size();
  if (frame.positions.size() != n || frame.velocities.size() != n || frame.radii.size() != n) {
    throw Error(ExitCode::Failure,
                fmt::format("internal: frame {} has {} ids but {} positions, {} velocities, {} radii",
                            frame.index, n, frame.positions.size(), frame.velocities.size(),
                            frame.radii.size()));
  }
  for (std::size_t i = 1; i < n; ++i) {
    if (frame.ids[i] <= frame.ids[i - 1]) {
      throw Error(ExitCode::Failure,
                  fmt::format("internal: frame {}: ids not strictly ascending ({} after {})",
                              frame.index, frame.ids[i], frame.ids[i - 1]));
    }
  }
  const auto count = static_cast<std::int64_t>(n);
  for (const auto& tri : frame.triangles) {
    for (const std::int64_t v : tri) {
      if (v < 0 || v >= count) {
        throw Error(ExitCode::Failure,
                    fmt::format("internal: frame {}: triangle vertex {} outside [0, {})",
                                frame.index, v, count));
      }
    }
  }
}

}  // namespace drape
