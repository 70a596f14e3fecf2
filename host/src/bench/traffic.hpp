// The bytes one whole step moves per particle, counted from the kernels
// (kernels/common/dr_step.h, dr_springs.h, dr_colliders.h; kernels/common/dr_kernels.h)
// for what a symplectic Euler step runs on a device backend: the fused pass (springs,
// kick, drift, colliders) and the instability check. It is the compulsory traffic: each
// array entry read or written once per kernel; a neighbour's position and velocity,
// read again through a spring, is counted as a cache hit; no write-allocate traffic.
// Compared with a measured device-to-device copy it says how close a step comes to the
// memory bandwidth it is bound by.
#pragma once

#include "drape/scene.hpp"

namespace drape::bench {

struct StepTraffic {
  double links_per_particle = 0.0;  // spring ends per particle (2 × springs / particles)
  bool colliders = false;
  bool check = true;  // the instability scan (stop_when_unstable)
};

// Bytes per particle per symplectic Euler step at the given precision.
double symplectic_step_bytes_per_particle(const StepTraffic& t, Precision precision);

// Device-to-device copy bandwidth through Backend::copy (bytes read + written per
// second) of a vector of `entries` Real4, the best of a few repeats.
double copy_bandwidth(BackendKind backend, Precision precision, std::int64_t entries);

}  // namespace drape::bench
