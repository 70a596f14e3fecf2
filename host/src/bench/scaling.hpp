// `drape bench scaling`: whole-step time from 10^3 to 10^6 particles per backend and
// precision, for free particles over a floor and for a spring network (cloth vertices),
// with the per-stage breakdown (Simulation::stats().stage_seconds), particle-steps per
// second, the bytes a step moves per particle (traffic.hpp) and the fraction of the
// backend's measured copy bandwidth that reaches. Writes DIR/scaling.{csv,json} and
// DIR/scaling.png (log–log).
#pragma once

#include <cstdint>
#include <vector>

#include "bench/common.hpp"

namespace drape::bench {

struct ScalingConfig {
  std::vector<std::int64_t> sizes;
  double seconds_per_point = 0.5;  // stepping time measured per point (after warm-up)
  std::int64_t max_steps = 2000;
  std::int64_t copy_entries = std::int64_t{1} << 22;  // 4M: 128 MB a vector in float64, past every cache
};

ScalingConfig scaling_config(bool quick);

int run_scaling(const BenchOptions& options);  // scaling_config(options.quick)
int run_scaling(const BenchOptions& options, const ScalingConfig& config);

}  // namespace drape::bench
