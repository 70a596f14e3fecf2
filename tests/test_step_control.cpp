// The adaptive step controller (issue 16, part 1) on the issue's oscillator: an undamped
// spring of rest length 3 from a pinned particle, omega = 2 pi, amplitude 1, 10 s, max_dt
// 1. Error and cost follow the tolerance monotonically, few steps are rejected, and the
// error falls with the cost at about the pair's order. Also the controller's own rules.
#include <cmath>

#include "backends/registry.hpp"
#include "integrators/step_controller.hpp"
#include "integrators/stepper.hpp"
#include "pipeline/system_builder.hpp"
#include "oscillators.hpp"

namespace drape::testing {
namespace {

constexpr double kPi = 3.14159265358979323846;
const OscillatorSpec kIssueOscillator{4.0 * kPi * kPi, 0.0, 1.0, 3.0, 1.0, 0.0};

struct Outcome {
  double error = 0.0;
  std::int64_t evaluations = 0, steps = 0, rejected = 0;
  double rejected_fraction() const { return static_cast<double>(rejected) / static_cast<double>(steps + rejected); }
};

Scene issue_scene(Integrator integrator, AdaptiveMethod method, double tolerance) {
  Scene s = oscillator_scene({kIssueOscillator}, 0.01, 1, integrator);
  s.time.steps.reset();
  s.time.duration = 10.0;
  s.time.output_every = 1 << 30;
  s.time.adaptive.enabled = true;
  s.time.adaptive.method = method;
  s.time.adaptive.tolerance = tolerance;
  s.time.adaptive.min_dt = 1e-12;
  s.time.adaptive.max_dt = 1.0;
  return s;
}

Outcome run(const Scene& s, const RunOptions& o) {
  Simulation sim(s, o);
  const ParticleSnapshot p = run_to_end(sim);
  const auto [x, v] = undamped_exact(kIssueOscillator, 10.0);
  const SimulationStats st = sim.stats();
  return {std::hypot(p.positions[1][0] - kIssueOscillator.rest_length - x, p.velocities[1][0] - v),
          st.force_evaluations, st.step, st.rejected_steps};
}

class StepControl : public BackendTest {
 protected:
  // 1e-4 .. 1e-11 in float64; float32 stops where its rounding (about 1e-6 of the
  // amplitude, over some 10^3 steps) would dominate the error.
  std::vector<double> tolerances() const {
    std::vector<double> t;
    for (int e = 4; e <= (is_float32() ? 6 : 11); ++e) t.push_back(std::pow(10.0, -e));
    return t;
  }
};

TEST_P(StepControl, ErrorAndEvaluationsAreMonotoneInTheTolerance) {
  for (Integrator i : {Integrator::Dopri5, Integrator::CashKarp}) {
    SCOPED_TRACE(to_string(i));
    std::vector<Outcome> r;
    for (double tol : tolerances()) r.push_back(run(issue_scene(i, AdaptiveMethod::Embedded, tol), options()));
    for (std::size_t k = 0; k + 1 < r.size(); ++k) {
      EXPECT_LT(r[k + 1].error, r[k].error) << "tolerance " << tolerances()[k + 1] << " gave no smaller error";
      EXPECT_GT(r[k + 1].evaluations, r[k].evaluations) << "tolerance " << tolerances()[k] << " cost no less";
    }
  }
}

TEST_P(StepControl, FewerThanOneStepInTenIsRejected) {
  for (Integrator i : {Integrator::Dopri5, Integrator::CashKarp})
    for (double tol : tolerances()) {
      const Outcome r = run(issue_scene(i, AdaptiveMethod::Embedded, tol), options());
      EXPECT_LT(r.rejected_fraction(), 0.1)
          << to_string(i) << " at tolerance " << tol << ": " << r.rejected << " of " << r.steps + r.rejected;
    }
}

// A method of order p reaches an error e with work ~ e^(-1/p): the slope of log error
// against log evaluations is -p, here -5 for both pairs.
TEST_P(StepControl, WorkPrecisionSlopeIsTheOrder) {
  if (is_float32()) GTEST_SKIP() << "float32 reaches its rounding floor within two decades";
  for (Integrator i : {Integrator::Dopri5, Integrator::CashKarp}) {
    std::vector<double> evals, errors;
    for (double tol : tolerances()) {
      const Outcome r = run(issue_scene(i, AdaptiveMethod::Embedded, tol), options());
      evals.push_back(static_cast<double>(r.evaluations));
      errors.push_back(r.error);
    }
    const double slope = log_log_slope(evals, errors);
    EXPECT_GT(slope, -6.0) << to_string(i);
    EXPECT_LT(slope, -4.0) << to_string(i);
  }
}

// Every trial costs its stages, and a rejected step's retry starts from the same first
// stage: dopri5 evaluates F(u0) once for the run and then 6 stages a trial (its last
// stage is the next step's first); cash_karp 6 for a step's first trial, 5 for a retry;
// step doubling of rk4 three rk4 steps whose h/2 step starts from the h step's first
// stage (11; the retry from a new first stage).
TEST_P(StepControl, EvaluationsCountEveryTrialAndRejectionsAreCounted) {
  struct Case {
    Integrator integrator;
    AdaptiveMethod method;
    std::int64_t per_step, per_retry, first;
  };
  for (const Case& c : {Case{Integrator::Dopri5, AdaptiveMethod::Embedded, 6, 6, 1},
                        Case{Integrator::CashKarp, AdaptiveMethod::Embedded, 6, 5, 0},
                        Case{Integrator::Rk4, AdaptiveMethod::StepDoubling, 11, 11, 0}}) {
    SCOPED_TRACE(to_string(c.integrator));
    // A first step far too long for the tolerance: some rejections, whatever the controller.
    Scene s = issue_scene(c.integrator, c.method, 1e-7);
    s.time.dt = 0.5;
    const Outcome r = run(s, options());
    EXPECT_GT(r.rejected, 0);
    EXPECT_EQ(r.evaluations, c.first + c.per_step * r.steps + c.per_retry * r.rejected);
  }
}

// A rejected step is retried from its own start. Mid-run, with the FSAL stage cached from
// the step before, a trial that the controller rejects must leave that cache alone: the
// retry equals the same step taken by a fresh stepper, bit for bit. (dopri5 once took
// the rejected trial's last stage F(u1) as the retry's first; its estimate weights the
// first stage by 71/57600, the solution by 35/384, so the damage went unseen.)
TEST_P(StepControl, ARetryAfterARejectionEqualsAFreshStep) {
  const Scene s = issue_scene(Integrator::Dopri5, AdaptiveMethod::Embedded, 1e-9);
  auto backend = create_backend(GetParam().backend, GetParam().precision);
  const SystemLayout layout = build_system(s, backend->precision());
  backend->initialize(layout.desc);
  const std::int64_t size = 2 * layout.capacity;
  auto s0 = backend->allocate(size), s1 = backend->allocate(size), trial = backend->allocate(size),
       retry = backend->allocate(size), fresh = backend->allocate(size), err = backend->allocate(size);
  backend->upload(*s0, layout.initial_state);
  StepperOptions so;
  so.integrator = Integrator::Dopri5;
  so.size = size;
  Stepper running(*backend, so), restarted(*backend, so);
  StepCounters c;
  running.step(*s0, *s1, 0.01, c, err.get());
  running.accept();                              // the cache now holds F(s1)
  running.step(*s1, *trial, 0.3, c, err.get());  // too long: rejected, not accepted
  running.step(*s1, *retry, 0.01, c, err.get());
  restarted.step(*s1, *fresh, 0.01, c, err.get());
  std::vector<Real4> a, b;
  backend->download(*retry, a);
  backend->download(*fresh, b);
  EXPECT_TRUE(a == b) << "the retry did not start from F(s1)";
}

INSTANTIATE_TEST_SUITE_P(AllBackends, StepControl, ::testing::ValuesIn(all_backend_cases()), case_name);

// ---- the controller's rules, without a simulation ---------------------------------------

TEST(StepController, AcceptsUpToOneAndShrinksARejectedStep) {
  StepController c(4);
  const auto a = c.judge(1.0, 0.1);
  EXPECT_TRUE(a.accept);
  const auto r = c.judge(32.0, 0.1);  // 0.9 err^(-alpha), alpha = 0.7/5
  EXPECT_FALSE(r.accept);
  EXPECT_NEAR(r.next_h, 0.1 * 0.9 * std::pow(32.0, -0.14), 1e-15);
  EXPECT_EQ(c.judge(std::nan(""), 0.1).next_h, 0.1 * 0.2);  // non-finite: the smallest factor
  EXPECT_EQ(c.judge(1e30, 0.1).next_h, 0.1 * 0.2);
  EXPECT_EQ(c.rejected_steps(), 3);
}

TEST(StepController, NoGrowthRightAfterARejection) {
  StepController c(4);
  c.judge(2.0, 0.1);
  const auto a = c.judge(1e-6, 0.05);  // would grow tenfold
  EXPECT_TRUE(a.accept);
  EXPECT_EQ(a.next_h, 0.05);
  EXPECT_GT(c.judge(1e-6, 0.05).next_h, 0.05);  // the next one may
}

// The PI term: of two equal errors, the one after a larger previous error allows the
// larger step (err_prev^beta), and beta = 0 is the classic 0.9 err^(-1/5).
// For step doubling of verlet (order 2, k = 3) alpha = 0.7/3.
TEST(StepController, PreviousErrorWeighsTheProposal) {
  StepController small_before(4), large_before(4), classic(4, {0.9, 0.0, 0.2, 10.0});
  small_before.judge(1e-3, 0.1);
  large_before.judge(0.9, 0.1);
  EXPECT_LT(small_before.judge(0.5, 0.1).next_h, large_before.judge(0.5, 0.1).next_h);
  EXPECT_NEAR(classic.judge(0.5, 0.1).next_h, 0.1 * 0.9 * std::pow(0.5, -0.2), 1e-15);
  StepController order2(2);
  EXPECT_NEAR(order2.judge(4.0, 0.1).next_h, 0.1 * 0.9 * std::pow(4.0, -0.7 / 3.0), 1e-15);
}

TEST(StepController, SavedStateGivesTheSameDecisions) {
  StepController a(4);
  a.judge(0.3, 0.1);
  a.judge(3.0, 0.1);
  ByteWriter w;
  a.save(w);
  StepController b(4);
  ByteReader r(w.bytes(), "controller");
  b.restore(r);
  EXPECT_EQ(b.rejected_steps(), 1);
  for (double err : {0.2, 0.7, 5.0, 0.01}) EXPECT_EQ(a.judge(err, 0.1).next_h, b.judge(err, 0.1).next_h);
}

}  // namespace
}  // namespace drape::testing
