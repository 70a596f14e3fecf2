// What the device backends (cuda, opencl) tell the user when device memory runs out.
#pragma once

namespace drape {

// Appended to every out-of-device-memory error, after the cause (what was allocated,
// how much, the device's free and total memory).
inline constexpr const char* kOutOfDeviceMemoryRemedy =
    "Remedy: fewer particles or cloth vertices, --precision float32 (half the memory of float64), or --backend "
    "cpu (host memory).";

}  // namespace drape
