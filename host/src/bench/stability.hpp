// `drape bench stability`: the largest stable dt of each explicit integrator on springs
// and dampers whose rate |λ| (ω = √(K/m), or µ/m) spans 1 .. 1e4 s⁻¹ (K = 1 .. 1e8 N/m,
// m = 1), beside the theory of docs/numerics.md, correction 5; and the amplification per step of explicit
// and implicit Euler on an undamped spring (the energy one adds and the other removes).
// Writes DIR/stability.{csv,json}, DIR/amplification.{csv,json}, and two figures.
#pragma once

#include <vector>

#include "bench/common.hpp"

namespace drape::bench {

struct StabilityLimit {
  std::string system;  // undamped_spring | damper | damped_spring_zeta0.1 | ...
  Integrator integrator;
  std::string backend, precision;
  double rate = 0.0;        // |λ| of the nominal spring or damper (1/s)
  double stiffness = 0.0;   // K = rate² (m = 1); 0 for a damper
  double measured = 0.0;    // largest stable h|λ| found (NaN: none in the bracket)
  double theory = 0.0;      // NaN where there is no useful limit
  double dt_max = 0.0;      // measured / rate
};

struct StabilityConfig {
  std::vector<double> rates;  // |λ| values (1/s)
  std::int64_t steps = 1500;  // per sweep run; growth by 100× in that many steps = unstable
  int members = 300;          // oscillators per sweep run
  bool float32 = true;
};

StabilityConfig stability_config(bool quick);

// Every limit case on every backend and precision (the smoke test calls this on a tiny
// config).
std::vector<StabilityLimit> measure_stability_limits(const StabilityConfig& config,
                                                     const std::vector<BackendChoice>& backends, bool progress);

int run_stability(const BenchOptions& options);  // stability_config(options.quick)
int run_stability(const BenchOptions& options, const StabilityConfig& config);

}  // namespace drape::bench
