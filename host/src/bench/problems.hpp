// The tradeoff benchmark's reference problems, each with a known answer at its end time:
// closed form for the oscillators, a converged float64 run for the chain and the cloth.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "bench/common.hpp"
#include "bench/progress.hpp"

namespace drape::bench {

struct ReferenceProblem {
  std::string name;         // oscillator | damped_oscillator | chain | cloth | stiff_cloth
  std::string description;  // one line, for the README and the JSON
  double duration = 1.0;    // seconds simulated
  std::int64_t coarse_steps = 16;  // steps at the largest dt swept
  int levels = 0;                  // dt levels swept (coarse_steps · 2^k, k < levels); 0: the plan's
  double scale = 1.0;       // errors are max position error / scale (m / m)
  std::function<Scene(Integrator)> build;
  std::vector<Vec3> answer;  // final positions of every particle, in id order
  double answer_uncertainty = 0.0;  // relative to scale; 0 for a closed form
  std::string answer_note;
};

// The problems named in `only` (all five when empty). Reference runs use rk4 on cpu in
// float64 at a dt 16× below the smallest dt swept (coarse_steps · 2^(levels−1) steps),
// checked against one at 8×: their difference / 15 (rk4 is 4th order) is the
// reference's own error estimate.
std::vector<ReferenceProblem> reference_problems(int levels, Progress& progress,
                                                 const std::vector<std::string>& only = {});
// The names reference_problems knows, for option checks.
const std::vector<std::string>& reference_problem_names();

// Max over particles of |x − answer| / scale; +inf when anything is non-finite.
double relative_error(const ReferenceProblem& p, const ParticleSnapshot& final_state);

}  // namespace drape::bench
