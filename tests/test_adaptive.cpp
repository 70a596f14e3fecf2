// Adaptive stepping: by the embedded pairs' error estimate and by step doubling. The
// error follows the tolerance, looser tolerances take fewer steps, steps land exactly
// on frame times and on the end, and a step forced below min_dt stops the run (exit 3).
#include <cmath>

#include "oscillators.hpp"

namespace drape::testing {
namespace {

struct AdaptiveCase {
  Integrator integrator;
  AdaptiveMethod method;
};

class Adaptive : public BackendTest {
 protected:
  Scene adaptive_oscillator(const AdaptiveCase& c, double tolerance, double duration) const {
    const OscillatorSpec osc{4.0, 0.0, 1.0, 10.0, 1.0, 0.5};
    Scene s = oscillator_scene({osc}, 0.01, 1, c.integrator);
    s.time.steps.reset();
    s.time.duration = duration;
    s.time.adaptive.enabled = true;
    s.time.adaptive.method = c.method;
    s.time.adaptive.tolerance = tolerance;
    s.time.adaptive.min_dt = 1e-9;
    return s;
  }
};

TEST_P(Adaptive, ErrorFollowsToleranceAndLooserTakesFewerSteps) {
  const OscillatorSpec osc{4.0, 0.0, 1.0, 10.0, 1.0, 0.5};
  const double duration = 3.7;
  const std::vector<AdaptiveCase> cases = {{Integrator::Dopri5, AdaptiveMethod::Embedded},
                                           {Integrator::CashKarp, AdaptiveMethod::Embedded},
                                           {Integrator::Rk4, AdaptiveMethod::StepDoubling},
                                           {Integrator::Verlet, AdaptiveMethod::StepDoubling}};
  const std::vector<double> tolerances =
      is_float32() ? std::vector<double>{1e-2, 1e-3, 1e-4} : std::vector<double>{1e-3, 1e-5, 1e-7, 1e-9};
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(to_string(c.integrator)) + " " + to_string(c.method));
    std::vector<double> errors;
    std::vector<std::int64_t> steps;
    for (double tol : tolerances) {
      Simulation sim(adaptive_oscillator(c, tol, duration), options());
      const ParticleSnapshot p = run_to_end(sim);
      EXPECT_EQ(sim.time(), duration);  // the last step ends exactly at the duration
      const auto [x, v] = undamped_exact(osc, duration);
      errors.push_back(std::hypot(p.positions[1][0] - osc.rest_length - x, (p.velocities[1][0] - v) / 2.0));
      steps.push_back(sim.step_index());
    }
    for (std::size_t i = 0; i + 1 < tolerances.size(); ++i) {
      EXPECT_LT(errors[i + 1], errors[i]) << "tighter tolerance " << tolerances[i + 1] << " gave a larger error";
      EXPECT_GT(steps[i], 0);
      EXPECT_LT(steps[i], steps[i + 1]) << "looser tolerance " << tolerances[i] << " took no fewer steps";
    }
    // The global error tracks the (local, per step) tolerance within a few decades.
    for (std::size_t i = 0; i < tolerances.size(); ++i) {
      EXPECT_LT(errors[i], 1e3 * tolerances[i]);
      EXPECT_GT(errors[i], 1e-4 * tolerances[i]);
    }
  }
}

TEST_P(Adaptive, StepsLandExactlyOnFrameTimes) {
  Scene s = adaptive_oscillator({Integrator::Dopri5, AdaptiveMethod::Embedded}, 1e-6, 1.0);
  s.time.frame_dt = 0.1;
  Simulation sim(s, options());
  std::int64_t frame = 0;
  while (!sim.done()) {
    sim.advance();
    if (sim.frame_due()) {
      ++frame;
      EXPECT_EQ(sim.time(), std::min(1.0, static_cast<double>(frame) * 0.1)) << "frame " << frame;
    }
  }
  EXPECT_EQ(frame, 10);
}

TEST_P(Adaptive, StepBelowMinDtStopsTheRun) {
  Scene s = adaptive_oscillator({Integrator::Dopri5, AdaptiveMethod::Embedded}, 1e-12, 1.0);
  s.springs[0].stiffness = 1e10;  // needs steps far below min_dt at this tolerance
  s.time.adaptive.min_dt = 1e-3;
  Simulation sim(s, options());
  try {
    run_to_end(sim);
    FAIL() << "expected the run to stop";
  } catch (const UnstableError& e) {
    EXPECT_EQ(e.code(), ExitCode::Unstable);
    EXPECT_NE(std::string(e.what()).find("min_dt"), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Adaptive, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
