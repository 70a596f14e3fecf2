// Stability limits of the explicit schemes (docs/numerics.md, correction 5), measured in one run per
// scheme: a whole sweep of independent oscillators at one dt, each at its own h|λ|.
// The measured limit is where the sweep turns from decaying to growing; it must lie
// within 2% of theory. On the negative real axis (pure drag) the oscillators are
// dampers without stiffness; on the imaginary axis they are undamped springs.
#include <cmath>

#include "oscillators.hpp"

namespace drape::testing {
namespace {

// Members with h|λ| geometrically spaced in [lo, hi]; returns the smallest h|λ| whose
// motion grew by more than `growth` (the first unstable member), or 0 if none did.
double measured_limit(const RunOptions& options, Integrator integrator, bool real_axis, double lo, double hi,
                      std::int64_t steps, double growth) {
  const int members = 600;
  std::vector<OscillatorSpec> specs;
  std::vector<double> h_lambda;
  for (int i = 0; i < members; ++i) {
    const double hl = lo * std::pow(hi / lo, double(i) / double(members - 1));
    h_lambda.push_back(hl);
    OscillatorSpec o;
    o.mass = 1.0;
    if (real_axis) {  // v' = −(µ/m) v along the spring: λ = −µ/m, with dt = 1
      o.stiffness = 0.0;
      o.damping = hl;
      o.rest_length = 1000.0;  // far from the anchor: the direction stays fixed
      o.displacement = 0.0;
      o.velocity = 1e-3;
    } else {  // undamped: λ = ±iω, ω = sqrt(K/m)
      o.stiffness = hl * hl;
      o.displacement = 1e-3;
    }
    specs.push_back(o);
  }
  RunOptions sweep = options;
  sweep.stop_when_unstable = false;  // the unstable members are the point
  Simulation sim(oscillator_scene(specs, 1.0, steps, integrator), sweep);
  const ParticleSnapshot p = run_to_end(sim);
  for (int i = 0; i < members; ++i) {
    const auto& o = specs[static_cast<std::size_t>(i)];
    const double amplitude = real_axis ? std::abs(p.velocities[members + i][0]) / o.velocity
                                       : std::abs(p.positions[members + i][0] - o.rest_length) / o.displacement;
    if (!(amplitude < growth)) return h_lambda[static_cast<std::size_t>(i)];
  }
  return 0.0;
}

struct LimitCase {
  Integrator integrator;
  bool real_axis;
  double theory;  // in h|λ|
};

class Stability : public BackendTest {};

TEST_P(Stability, ExplicitLimitsMatchTheory) {
  const std::vector<LimitCase> cases = {
      {Integrator::ExplicitEuler, true, 2.0},      {Integrator::Rk4, true, 2.785},
      {Integrator::Dopri5, true, 3.307},           {Integrator::CashKarp, true, 3.734},
      {Integrator::SymplecticEuler, false, 2.0},   {Integrator::Verlet, false, 2.0},
      {Integrator::Rk4, false, 2.0 * std::sqrt(2.0)}};
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(to_string(c.integrator)) + (c.real_axis ? " on the real axis" : " on the imaginary axis"));
    // Growth by 100x over 1500 steps: decisive 0.3% past the limit, while members just
    // inside it (bounded, but with amplitude up to ~1/sqrt(1 − (hω/2)²) for the
    // symplectic schemes) stay below.
    const double limit = measured_limit(options(), c.integrator, c.real_axis, 0.8 * c.theory, 1.2 * c.theory, 1500, 100.0);
    EXPECT_NEAR(limit / c.theory, 1.0, 0.02) << "measured h|λ| limit " << limit << ", theory " << c.theory;
  }
}

// Explicit Euler gains energy on an undamped spring at every dt; implicit Euler loses it.
TEST_P(Stability, EulerEnergyGrowsExplicitAndDecaysImplicit) {
  std::vector<OscillatorSpec> specs;
  for (double hw : {0.01, 0.1, 1.0, 10.0}) specs.push_back({hw * hw, 0.0, 1.0, 1.0, 0.1, 0.0});
  for (Integrator integrator : {Integrator::ExplicitEuler, Integrator::ImplicitEuler}) {
    SCOPED_TRACE(to_string(integrator));
    RunOptions run = options();
    run.stop_when_unstable = false;  // explicit Euler at hω = 10 grows by design
    Simulation sim(oscillator_scene(specs, 1.0, 20, integrator), run);
    const ParticleSnapshot p = run_to_end(sim);
    const std::size_t n = specs.size();
    for (std::size_t i = 0; i < n; ++i) {
      const auto& o = specs[i];
      const double x = p.positions[n + i][0] - o.rest_length, v = p.velocities[n + i][0];
      const double energy = 0.5 * o.stiffness * x * x + 0.5 * o.mass * v * v;
      const double initial = 0.5 * o.stiffness * o.displacement * o.displacement;
      if (integrator == Integrator::ExplicitEuler)
        EXPECT_GT(energy, initial) << "hω = " << std::sqrt(o.stiffness);
      else
        EXPECT_LT(energy, initial) << "hω = " << std::sqrt(o.stiffness);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Stability, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
