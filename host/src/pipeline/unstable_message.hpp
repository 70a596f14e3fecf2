// The instability check's message, one text for the single-process run and the
// decomposed one (mpi/decomposed_simulation.cpp), so that both name a bad particle alike.
#pragma once

#include <fmt/format.h>

#include <cstdint>
#include <string>

namespace drape {

inline std::string unstable_message_text(std::int64_t step, double time, std::int64_t particle, bool non_finite,
                                         const std::string& what, double dt) {
  return fmt::format(
      "the run became unstable at step {} (t = {:.9g} s): particle {} {}. Remedy: a smaller time.dt "
      "(now {:g} s), stiffer-safe time.integrator \"implicit_euler\", or an adaptive step (time.adaptive).",
      step, time, particle, non_finite ? "has a non-finite position or velocity" : what, dt);
}

}  // namespace drape
