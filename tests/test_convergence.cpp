// Convergence order of every scheme on the undamped oscillator: the slope of log error
// against log dt, fitted over errors between 1e-2 and 1e-9 (above round-off), ending at
// a time that is no multiple of half a period so that no error cancels by symmetry.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "oscillators.hpp"

namespace drape::testing {
namespace {

struct OrderCase {
  Integrator integrator;
  double order;
};

class Convergence : public BackendTest {};

TEST_P(Convergence, SlopeOfLogErrorMatchesTheOrder) {
  const std::vector<OrderCase> cases = {
      {Integrator::ExplicitEuler, 1}, {Integrator::ImplicitEuler, 1}, {Integrator::SymplecticEuler, 1},
      {Integrator::Verlet, 2},        {Integrator::Rk4, 4},           {Integrator::Dopri5, 5},
      {Integrator::CashKarp, 5}};
  // ω = 2, unit amplitude (the errors are absolute), far from the anchor so the spring stays
  // linear.
  const OscillatorSpec osc{4.0, 0.0, 1.0, 10.0, 1.0, 0.5};
  // Half a period is π/2; neither end time is a multiple of it. The high orders run
  // longer (ωT = 22.6), so that their 1e-2 errors come at small hω, in the asymptotic
  // regime; the low orders run shorter (ωT = 0.5), so that their errors reach 1e-2 in a
  // few dozen steps.
  // In float32 the round-off floor is near 1e-6 of the amplitude: fit above it.
  const double lowest_error = is_float32() ? 3e-5 * osc.displacement : 1e-9;
  for (const auto& c : cases) {
    SCOPED_TRACE(to_string(c.integrator));
    // In float32 the 5th-order pairs fall from 1e-2 to the round-off floor (~3e-6)
    // while still pre-asymptotic (local slope 5.2–5.4 there even in float64): their
    // order is asserted in float64 on every backend, and float32 checks orders 1–4.
    if (is_float32() && c.order > 4) continue;
    const double end_time = c.order >= 4 ? 11.3 : 0.25;
    // The 5th-order pairs are pre-asymptotic above ~1e-5 (local slope 5.2–5.4 between
    // 1e-2 and 1e-5, measured): fit them over [1e-9, 1e-5], the others from 1e-2 down.
    const double highest_error = c.order >= 5 ? 1e-5 : 1e-2;
    std::vector<double> dts, errors;
    // Denser sampling for the high orders, whose error falls fast between 1e-2 and round-off.
    const double ratio = c.order >= 4 ? std::pow(2.0, 0.25) : std::sqrt(2.0);
    std::int64_t previous = 0;
    for (double steps = 2; steps <= 40000; steps *= ratio) {
      const auto n = static_cast<std::int64_t>(std::round(steps));
      if (n == previous) continue;
      previous = n;
      const double dt = end_time / static_cast<double>(n);
      Simulation sim(oscillator_scene({osc}, dt, n, c.integrator), options());
      const ParticleSnapshot p = run_to_end(sim);
      const auto [x, v] = undamped_exact(osc, end_time);
      const double err = std::hypot(p.positions[1][0] - osc.rest_length - x, (p.velocities[1][0] - v) / 2.0);
      if (::testing::Test::HasFailure() || std::getenv("DRAPE_TEST_VERBOSE"))
        std::printf("%s dt %.4g error %.3g\n", to_string(c.integrator), dt, err);
      if (err < lowest_error) break;  // round-off from here on
      if (err <= highest_error) {
        dts.push_back(dt);
        errors.push_back(err);
      }
      if (dts.size() >= 8) break;  // enough for the fit; keeps the runs short
    }
    ASSERT_GE(dts.size(), 3u) << "too few points between " << highest_error << " and the round-off floor";
    EXPECT_NEAR(log_log_slope(dts, errors), c.order, 0.15);
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Convergence, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
