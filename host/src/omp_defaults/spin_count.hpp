// The GOMP_SPINCOUNT that programs linking libdrape (the CLI among them) run with when
// the user set neither it nor OMP_WAIT_POLICY (omp_defaults.cpp): idle threads spin
// briefly, enough for the back-to-back parallel regions of one step, then sleep instead
// of competing for a busy machine's cores.
#pragma once

namespace drape {

inline constexpr const char* kDefaultSpinCount = "10000";

}  // namespace drape
