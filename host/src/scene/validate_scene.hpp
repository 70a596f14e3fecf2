// drape::validate with the one choice Simulation needs: a run whose step count the
// caller fixes (RunOptions::steps) needs neither time.steps nor time.duration.
#pragma once

#include "drape/scene_io.hpp"

namespace drape::scene_rules {

void validate_scene(const Scene& scene, const SceneLimits& limits, bool run_length_required);

}  // namespace drape::scene_rules
