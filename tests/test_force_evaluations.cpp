// force_evaluations per fixed step for every scheme, on every backend: what each scheme
// costs, and that the cached derivative (dopri5's FSAL stage, verlet's end acceleration)
// is reused exactly where it is valid and recomputed where the state changed after the
// step (colliders) or the forces depend on the velocity (verlet).
#include <gtest/gtest.h>

#include "oscillators.hpp"

namespace drape::testing {
namespace {

class ForceEvaluations : public BackendTest {};

struct Expected {
  Integrator integrator;
  std::int64_t per_step, first;  // evaluations = first + per_step · steps
};

std::int64_t evaluations(Scene s, const RunOptions& o) {
  Simulation sim(s, o);
  run_to_end(sim);
  return sim.stats().force_evaluations;
}

TEST_P(ForceEvaluations, PerStepForEachScheme) {
  const std::int64_t steps = 13;
  const OscillatorSpec undamped{4.0, 0.0, 1.0, 1.0, 0.1, 0.0};
  const OscillatorSpec damped{4.0, 0.3, 1.0, 1.0, 0.1, 0.0};
  // Undamped: verlet reuses its end acceleration, dopri5 its last stage.
  for (const Expected& e : {Expected{Integrator::ExplicitEuler, 1, 0}, Expected{Integrator::SymplecticEuler, 1, 0},
                            Expected{Integrator::Verlet, 1, 1}, Expected{Integrator::Rk4, 4, 0},
                            Expected{Integrator::Dopri5, 6, 1}, Expected{Integrator::CashKarp, 6, 0},
                            Expected{Integrator::ImplicitEuler, 1, 0}}) {
    EXPECT_EQ(evaluations(oscillator_scene({undamped}, 0.01, steps, e.integrator), options()), e.first + e.per_step * steps)
        << to_string(e.integrator);
  }
  // Damped: verlet's end acceleration was taken at the half-step velocity, so it is not
  // reused; dopri5's FSAL stage is F(u1) whatever the forces.
  EXPECT_EQ(evaluations(oscillator_scene({damped}, 0.01, steps, Integrator::Verlet), options()), 2 * steps);
  EXPECT_EQ(evaluations(oscillator_scene({damped}, 0.01, steps, Integrator::Dopri5), options()), 1 + 6 * steps);
  // A collider moves the state after the step: the cached stage is stale, every step
  // evaluates its first stage again.
  for (const Expected& e : {Expected{Integrator::Verlet, 2, 0}, Expected{Integrator::Dopri5, 7, 0},
                            Expected{Integrator::Rk4, 4, 0}}) {
    Scene s = oscillator_scene({undamped}, 0.01, steps, e.integrator);
    s.planes.push_back({{0, -1, 0}, {0, 1, 0}, 0.5, 0.0});
    EXPECT_EQ(evaluations(s, options()), e.first + e.per_step * steps) << to_string(e.integrator) << " with a plane";
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ForceEvaluations, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
