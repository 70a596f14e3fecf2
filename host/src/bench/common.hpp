// What every `drape bench` task shares: its options, the backends it runs on, a timed
// run of one scene, and the metadata (device, date, commit) written beside each result.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "drape/scene.hpp"
#include "drape/simulation.hpp"

namespace drape::bench {

struct BenchOptions {
  bool quick = false;                            // the ~1 minute version: fewer sizes and steps
  std::filesystem::path out = "drape-bench";     // created when missing
  std::vector<BackendKind> backends;             // empty: every backend usable here
  bool progress = true;                          // progress line on a terminal (stderr)
  bool plots = true;                             // run gnuplot (the .dat/.gp are always written)
  std::vector<std::string> problems;             // tradeoff: the problems to sweep; empty: all
};

struct BackendChoice {
  BackendKind kind = BackendKind::Cpu;
  std::string name;    // cpu | opencl | cuda
  std::string device;  // as the backend names it, plus the CPU model for cpu
};

// The requested backends (all built ones when empty) that have a device here; the others
// are reported in `skipped` ("cuda: no CUDA device") and left out, never an error.
std::vector<BackendChoice> usable_backends(const std::vector<BackendKind>& requested,
                                           std::vector<std::string>& skipped);

// "cpu: CPU reference (Eigen, OpenMP, 2 threads), Intel(R) Xeon(R) ..." for titles.
std::string device_label(const BackendChoice& b);
std::string devices_label(const std::vector<BackendChoice>& backends);

// {"benchmark", "date" (UTC), "commit" (git, when run in a checkout), "quick", "devices"}.
std::string meta_json(const std::string& benchmark, const BenchOptions& options,
                      const std::vector<BackendChoice>& backends);

struct RunResult {
  bool completed = false;  // reached the end time / step count
  std::string failure;     // why not (the UnstableError message)
  ParticleSnapshot final_state;
  double wall_seconds = 0.0;  // stepping only: construction (kernel builds, uploads) excluded
  std::int64_t steps = 0;
  std::int64_t force_evaluations = 0;
  std::int64_t rejected_steps = 0;  // adaptive: trial steps rejected and retried
  std::int64_t cg_iterations = 0;
};

// Runs `scene` to its end. Short runs are repeated (until `min_seconds` of stepping in
// all or `max_repeats` runs) and the fastest kept, so that sub-millisecond timings are
// not one scheduler hiccup. An adaptive run stopped by options.steps before its end time
// is reported as not completed.
RunResult timed_run(const Scene& scene, const RunOptions& options, double min_seconds = 0.0, int max_repeats = 1);

// Fixed stepping: `steps` steps of duration/steps; adaptive: to `duration` from a first
// step `first_dt`. Both write no frames (one at the end).
void set_fixed_steps(Scene& scene, double duration, std::int64_t steps);
void set_adaptive(Scene& scene, double duration, AdaptiveMethod method, double tolerance, double first_dt);

}  // namespace drape::bench
