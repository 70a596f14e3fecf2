// Implicit Euler's conjugate gradients (issue 16 part 2): a solve warm-started from the
// last step's Δv reaches the cold solve's solution, in fewer iterations on a hanging
// cloth; the precision floor stops a float32 solve whose tolerance it cannot reach, as
// converged and near the best true residual that precision attains.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "backend_matrix.hpp"
#include "integrators/conjugate_gradient.hpp"
#include "integrators/stepper.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {
namespace {

// A side × side cloth hanging from two corners, released flat (the springs work at once).
Scene hanging_cloth(std::int64_t side, double dt, std::int64_t steps) {
  Scene s = testing::empty_scene(dt, steps, Integrator::ImplicitEuler);
  s.gravity = {0, -9.81, 0};
  Cloth c;
  c.rows = c.cols = side;
  c.spacing = 1.0 / double(side - 1);
  c.origin = {-0.5, 1, -0.5};
  c.total_mass = 1.0;
  c.structural = {2000, 0.0};
  c.shear = {2000, 0.0};
  c.bend = {200, 0.0};
  c.pins = {0, side - 1};
  s.cloths.push_back(c);
  return s;
}

struct Solver {
  SystemLayout layout;
  std::unique_ptr<Backend> backend;
  std::unique_ptr<DeviceVector> state, x, rhs, r, z, p, ap;
  ConjugateGradientWorkspace ws() const { return {x.get(), rhs.get(), r.get(), z.get(), p.get(), ap.get()}; }
};

Solver solver(const testing::BackendCase& c, Scene scene) {
  Solver s;
  expand_cloths(scene);
  s.layout = build_system(scene, c.precision);
  s.backend = create_backend(c.backend, c.precision);
  s.backend->initialize(s.layout.desc);
  const std::int64_t n = s.layout.capacity;
  Backend& b = *s.backend;
  s.state = b.allocate(2 * n);
  for (auto* v : {&s.x, &s.rhs, &s.r, &s.z, &s.p, &s.ap}) *v = b.allocate(n);
  b.upload(*s.state, s.layout.initial_state);
  return s;
}

std::vector<Real4> read(Backend& b, const DeviceVector& v) {
  std::vector<Real4> out;
  b.download(v, out);
  return out;
}

double distance(const std::vector<Real4>& a, const std::vector<Real4>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) d += (a[i][k] - b[i][k]) * (a[i][k] - b[i][k]);
  return std::sqrt(d);
}

double norm(const std::vector<Real4>& a) { return distance(a, std::vector<Real4>(a.size(), Real4{0, 0, 0, 0})); }

class CgWarmStart : public testing::BackendTest {};

// Two steps of the hanging cloth: the second solve from the first's Δv and from zero.
// Both meet the tolerance on the true residual and agree within what it allows (the
// cloth's system at this step is well conditioned: 20 × tolerance is a generous bound
// on the error of either solution; the guess itself, returned unchanged, is farther).
TEST_P(CgWarmStart, WarmAndColdStartsReachTheSameSolution) {
  Solver s = solver(GetParam(), hanging_cloth(20, 1.0 / 600, 2));
  Backend& b = *s.backend;
  const double h = 1.0 / 600, tol = is_float32() ? 1e-5 : 1e-10;
  const auto ws = s.ws();
  auto next = b.allocate(2 * s.layout.capacity);
  for (int step = 0; step < 3; ++step) {  // into the fall: Δv changes from step to step
    const ConjugateGradientResult first = solve_implicit_euler_system(b, *s.state, h, tol, 2000, ws);
    ASSERT_TRUE(first.converged);
    b.copy(*next, *s.state);
    b.implicit_update(*next, *s.x, h);
    b.copy(*s.state, *next);
  }
  const std::vector<Real4> guess = read(b, *s.x);
  const ConjugateGradientResult warm = solve_implicit_euler_system(b, *s.state, h, tol, 2000, ws, CgStart::Guess);
  const std::vector<Real4> from_guess = read(b, *s.x);
  const ConjugateGradientResult cold = solve_implicit_euler_system(b, *s.state, h, tol, 2000, ws, CgStart::Zero);
  const std::vector<Real4> from_zero = read(b, *s.x);
  EXPECT_TRUE(warm.warm);
  EXPECT_FALSE(cold.warm);
  EXPECT_TRUE(warm.converged);
  EXPECT_TRUE(cold.converged);
  EXPECT_LE(warm.relative_residual, 2 * tol);
  EXPECT_LE(cold.relative_residual, 2 * tol);
  const double scale = norm(from_zero);
  ASSERT_GT(scale, 0.0);
  EXPECT_LE(distance(from_guess, from_zero), 20 * tol * scale);
  EXPECT_GT(distance(guess, from_zero), 20 * tol * scale) << "the guess alone must fail the comparison above";
}

// A guess worse than zero (here: far off, |b − A x0| > |b|) is dropped for x = 0.
TEST_P(CgWarmStart, AGuessWorseThanZeroStartsCold) {
  Solver s = solver(GetParam(), hanging_cloth(12, 1.0 / 600, 1));
  Backend& b = *s.backend;
  std::vector<Real4> wild(static_cast<std::size_t>(s.layout.capacity), Real4{50, -70, 30, 0});
  for (std::size_t i = 0; i < wild.size(); ++i)
    if (s.layout.initial_state[i][3] == 0.0) wild[i] = {0, 0, 0, 0};  // zeros on the pins
  b.upload(*s.x, wild);
  const ConjugateGradientResult r =
      solve_implicit_euler_system(b, *s.state, 1.0 / 600, 1e-6, 2000, s.ws(), CgStart::Guess);
  EXPECT_FALSE(r.warm);
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.relative_residual, 2e-6);
}

// Steps of the hanging cloth as the pipeline takes them (no colliders: Stepper alone);
// returns the CG iterations of the steps after the first `settle` and the final state.
std::int64_t iterations_after(Solver& s, bool warm, double tol, int settle, int steps, std::vector<Real4>& end) {
  Backend& b = *s.backend;
  StepperOptions o;
  o.integrator = Integrator::ImplicitEuler;
  o.size = 2 * s.layout.capacity;
  o.cg_tolerance = tol;
  o.cg_max_iterations = 2000;
  o.cg_warm_start = warm;
  Stepper stepper(b, o);
  auto u0 = b.allocate(o.size), u1 = b.allocate(o.size);
  b.upload(*u0, s.layout.initial_state);
  StepCounters c;
  std::int64_t before = 0;
  for (int k = 0; k < steps; ++k) {
    if (k == settle) before = c.cg_iterations;
    stepper.step(*u0, *u1, 1.0 / 600, c);
    stepper.accept();
    std::swap(u0, u1);
  }
  EXPECT_EQ(c.cg_failures, 0);
  end = read(b, *u0);
  return c.cg_iterations - before;
}

// After a few steps of the hanging cloth the last Δv is a good start: over the next
// steps the warm solves take fewer iterations than cold ones at the same tolerance
// (measured: 0.86 × in float64 at 1e-6, where six decades are asked of each solve and
// the guess saves about one; less in float32 at 1e-4), and
// the cloth ends where the cold run's does (within what the tolerance allows).
TEST_P(CgWarmStart, WarmStartTakesFewerIterationsOnAHangingCloth) {
  Solver s = solver(GetParam(), hanging_cloth(30, 1.0 / 600, 20));
  const double tol = is_float32() ? 1e-4 : 1e-6;
  std::vector<Real4> cold_end, warm_end;
  const std::int64_t cold = iterations_after(s, false, tol, 5, 20, cold_end);
  const std::int64_t warm = iterations_after(s, true, tol, 5, 20, warm_end);
  EXPECT_LT(double(warm), (is_float32() ? 0.8 : 0.9) * double(cold)) << "warm " << warm << " against cold " << cold
                                               << " iterations over 15 steps";
  double worst = 0.0;
  for (std::size_t i = 0; i < cold_end.size() / 2; ++i)  // positions
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::fabs(cold_end[i][k] - warm_end[i][k]));
  EXPECT_LT(worst, 1e-4) << "m, after 20 steps";
}

// A tolerance below what the precision resolves: the solve stops at the floor, reports
// converged, and its true residual is within a factor 3 of the best one the same loop
// reaches when it runs on for a thousand iterations (looked at every batch). In float64
// a reachable tolerance is reached and the floor never cuts it short.
TEST_P(CgWarmStart, PrecisionFloorStopsAnUnreachableToleranceAsConverged) {
  Solver s = solver(GetParam(), hanging_cloth(40, 1.0 / 600, 1));
  Backend& b = *s.backend;
  const double h = 1.0 / 600;
  const auto ws = s.ws();
  if (!is_float32()) {
    const ConjugateGradientResult r = solve_implicit_euler_system(b, *s.state, h, 1e-12, 2000, ws);
    EXPECT_TRUE(r.converged);
    EXPECT_FALSE(r.at_floor);
    EXPECT_LE(r.relative_residual, 1e-11);
    return;
  }
  const ConjugateGradientResult r = solve_implicit_euler_system(b, *s.state, h, 1e-12, 2000, ws);
  EXPECT_TRUE(r.converged);
  EXPECT_TRUE(r.at_floor);
  EXPECT_LT(r.iterations, 2000);
  EXPECT_GT(r.relative_residual, 1e-12) << "float32 cannot resolve 1e-12";

  // The same loop left to run: the best true residual it attains.
  const CgLoop loop = start_conjugate_gradient(b, *s.state, h, 0.0, 1000, ws);
  b.cg_start(loop);
  double best = std::numeric_limits<double>::infinity();
  auto check = b.allocate(s.layout.capacity);
  while (b.cg_outcome().stop == CgStop::Running) {
    b.cg_iterate(*s.state, h, *s.x, *s.r, *s.z, *s.p, *s.ap, kConjugateGradientIterationsPerWait);
    b.implicit_matvec(*s.state, h, *s.x, *check);
    b.combine(*check, *s.rhs, {-1.0}, {check.get()});
    best = std::min(best, std::sqrt(b.dot(*check, *check)) / loop.b_norm);
  }
  EXPECT_LE(r.relative_residual, 3 * best) << "stopped at " << r.iterations << " iterations";
  EXPECT_LE(r.relative_residual, kConjugateGradientFloorWindow * testing::epsilon_of(precision()));
}

INSTANTIATE_TEST_SUITE_P(AllBackends, CgWarmStart, ::testing::ValuesIn(testing::all_backend_cases()),
                         testing::case_name);

}  // namespace
}  // namespace drape
