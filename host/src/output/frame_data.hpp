// What the simulation hands to the output sinks: one frame's particle state
// (FrameData) and one frame's diagnostics (FrameStats). Plain host-side values,
// independent of backend and precision.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "drape/scene.hpp"

namespace drape {

struct FrameData {
  std::int64_t index = 0;  // 0-based frame index (0 = initial state)
  std::int64_t step = 0;
  double time = 0.0;
  std::vector<std::int64_t> ids;  // strictly ascending
  // Same length and order as ids.
  std::vector<Vec3> positions, velocities;
  std::vector<double> radii;
  // Surfaces (cloth): triangles as triples of indices into the arrays above.
  std::vector<std::array<std::int64_t, 3>> triangles;
};

struct FrameStats {
  std::int64_t step = 0;
  double time = 0.0, dt = 0.0, kinetic_energy = 0.0, potential_energy = 0.0;
  Vec3 momentum{0, 0, 0};
  double max_speed = 0.0;
  std::int64_t particles = 0;
  std::int64_t force_evaluations = 0;
  // Wall-clock seconds per pipeline stage, in the order they should be listed.
  std::vector<std::pair<std::string, double>> stage_seconds;
  // Further keys (e.g. "contacts", "cg_iterations"): an object (or null), merged into
  // the frame's record. Must not reuse a key of the fields above.
  nlohmann::json extra;
};

// Throws drape::Error(Failure) when the arrays disagree in length, ids are not strictly
// ascending, or a triangle indexes outside the arrays. The writers rely on all three; a
// violation is a bug upstream, so it is reported rather than written as a broken file.
void check_frame_consistent(const FrameData& frame);

}  // namespace drape
