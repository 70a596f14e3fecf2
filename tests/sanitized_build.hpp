#pragma once
// True in the ASan/UBSan build (.ci/sanitizers.sh). A few brute-force oracles shrink
// there: the instrumented code is ~10x slower, and the smaller sizes still run every
// branch the large ones do.
namespace drape::testing {
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif
}  // namespace drape::testing
