// What the device backends (cuda, opencl) tell the user when device memory runs out.
#pragma once

namespace drape {

// Appended to every out-of-device-memory error, after the cause (what was allocated,
// how much, the device's free and total memory).
inline constexpr const char* kOutOfDeviceMemoryRemedy =
    "Remedy: fewer particles or cloth vertices, float32 instead of float64 (half the memory; --precision "
    "float32), or the cpu backend, which uses host memory (--backend cpu).";
// The same for host memory (pinned or driver-side buffers of a device backend).
inline constexpr const char* kOutOfHostMemoryRemedy =
    "Remedy: fewer particles or cloth vertices, float32 instead of float64 (--precision float32), or close other "
    "programs.";

}  // namespace drape
