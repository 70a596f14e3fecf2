// time.integrator "xpbd" (issue 16 part 3): the static stretch of a hanging chain in
// closed form, approached monotonically as the sweeps grow; free fall in closed form;
// momentum kept by the constraints; pins that never move; stability at dt = 1/60 on the
// stiff cloth where explicit Euler exits 3; every backend against the cpu reference; the
// scene rules. Every physics body runs on every backend × precision.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "cloth_solver_fixtures.hpp"
#include "drape/error.hpp"
#include "drape/scene_io.hpp"

namespace drape {
namespace {

using testing::BackendTest;
using testing::all_backend_cases;
using testing::case_name;
using testing::empty_scene;
using testing::particles_at;
using testing::chain_equilibrium_error;
using testing::square_cloth;
using testing::validate_refusal;

constexpr double kGravity = 9.81;

// The shared hanging chain (cloth_solver_fixtures.hpp) under this solver.
Scene hanging_chain(int free, double mass, double stiffness, double rest, std::int64_t iterations) {
  Scene s = empty_scene(0.01, 400, Integrator::Xpbd);
  s.time.xpbd_iterations = iterations;
  s.drag = 1.0;
  testing::add_hanging_chain(s, free, mass, stiffness, rest);
  return s;
}

class Xpbd : public BackendTest {};

TEST_P(Xpbd, HangingChainApproachesItsStaticStretchAsSweepsGrow) {
  const int free = 6;
  const double mass = 0.05, stiffness = 400.0, rest = 0.1;
  double previous = INFINITY;
  for (std::int64_t iterations : {2, 4, 8, 16, 64}) {
    Simulation sim(hanging_chain(free, mass, stiffness, rest, iterations), options());
    const double error = chain_equilibrium_error(testing::run_to_end(sim), free, mass, stiffness, rest);
    EXPECT_LT(error, previous) << iterations << " sweeps: error must fall as the sweeps grow";
    previous = error;
  }
  // The total stretch is 21 m g / k = 2.6 cm; 64 sweeps land on it to well under 0.1 %.
  EXPECT_LT(previous, is_float32() ? 2e-5 : 1e-6) << "m from the static equilibrium with 64 sweeps";
}

TEST_P(Xpbd, FreeFallIsSymplecticEulersClosedForm) {
  const double h = 0.01;
  const int steps = 50;
  Scene s = empty_scene(h, steps, Integrator::Xpbd);
  s.particles.push_back(particles_at({{0, 10, 0}}, {{1, 2, 0}}, 1.0));
  Simulation sim(s, options());
  const ParticleSnapshot p = testing::run_to_end(sim);
  // v_n = v0 + n h g, x_n = x0 + n h v0 + h² g n (n + 1) / 2 (velocity first).
  const double t = steps * h, fall = h * h * -kGravity * steps * (steps + 1) / 2.0;
  // XPBD takes v from the motion, (x1 − x0)/h: a rounding of x (|x| ε) is |x| ε / h in v,
  // once a step, and the position integrates those.
  const double v_tol = 2 * steps * 10 * testing::epsilon_of(precision()) / h, x_tol = t * v_tol;
  EXPECT_NEAR(p.positions[0][0], 1.0 * t, x_tol);
  EXPECT_NEAR(p.positions[0][1], 10 + 2.0 * t + fall, x_tol);
  EXPECT_NEAR(p.velocities[0][1], 2.0 - kGravity * t, v_tol);
}

TEST_P(Xpbd, ConstraintsKeepMomentumWithoutGravity) {
  Scene s = empty_scene(0.01, 100, Integrator::Xpbd);
  s.gravity = {0, 0, 0};
  s.particles.push_back(particles_at({{0, 0, 0}, {0.12, 0, 0}, {0.2, 0.1, 0}, {0.3, 0.05, 0.02}},
                                     {{1, 0, 0}, {-1, 0.5, 0}, {0, 0, 2}, {0.3, -1, 0}}, 0.1));
  for (int i = 0; i < 3; ++i) s.springs.push_back({i, i + 1, 500.0, 0.2, 0.1});
  s.springs.push_back({0, 3, 300.0, 0.0, 0.25});
  Simulation sim(s, options());
  const Vec3 p0 = sim.stats().momentum;
  const ParticleSnapshot p = testing::run_to_end(sim);
  const Vec3 p1 = sim.stats().momentum;
  const double tol = is_float32() ? 1e-5 : 1e-13;
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(p1[d], p0[d], tol) << "momentum component " << d;
  double pulled = 0;  // and the springs did act: the particles left their free flight
  for (std::size_t i = 0; i < p.positions.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      const double free_flight = s.particles[0].positions[i][d] + s.particles[0].velocities[i][d] * 1.0;
      pulled = std::max(pulled, std::abs(p.positions[i][d] - free_flight));
    }
  EXPECT_GT(pulled, 0.5) << "m, largest distance from free flight";
}

TEST_P(Xpbd, StableOnTheStiffClothWhereExplicitDiverges) {
  testing::expect_stable_on_the_stiff_cloth(Integrator::Xpbd, options());
}

// A soft cloth falling from horizontal: XPBD's error against an rk4 reference halves with
// the step (first order). Where compliance dominates (soft springs, small steps) the
// sweeps must take the whole correction: a Jacobi scaling that softened every spring by
// a fixed factor would leave the error stalled at that factor whatever the step.
TEST_P(Xpbd, SoftClothConvergesAtFirstOrderInTheStep) {
  auto scene = [](Integrator integrator, double dt) {
    Scene s = empty_scene(dt, static_cast<std::int64_t>(std::llround(0.5 / dt)), integrator);
    Cloth c = square_cloth(6, 20.0, 0.0);
    c.spacing = 0.1;
    c.v = {0, 0, 1};
    c.total_mass = 0.36;
    c.bend = {};
    s.cloths.push_back(c);
    return s;
  };
  Simulation reference(scene(Integrator::Rk4, 1.0 / 8000), options());
  const ParticleSnapshot exact = testing::run_to_end(reference);
  std::vector<double> errors;
  for (double dt : {1.0 / 250, 1.0 / 500, 1.0 / 1000}) {
    Simulation sim(scene(Integrator::Xpbd, dt), options());
    const ParticleSnapshot p = testing::run_to_end(sim);
    double worst = 0;
    for (std::size_t i = 0; i < p.positions.size(); ++i)
      for (int d = 0; d < 3; ++d) worst = std::max(worst, std::abs(p.positions[i][d] - exact.positions[i][d]));
    errors.push_back(worst);
  }
  for (std::size_t k = 1; k < errors.size(); ++k)
    EXPECT_LT(errors[k], 0.65 * errors[k - 1]) << "halving the step must about halve the error (" << errors[k - 1]
                                               << " m, then " << errors[k] << " m)";
}

TEST_P(Xpbd, AgreesWithTheCpuReference) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "the reference itself";
  Scene s = empty_scene(1.0 / 120, 40, Integrator::Xpbd);
  s.time.xpbd_substeps = 2;
  s.cloths.push_back(square_cloth(8, 2000, 0.5));
  s.planes.push_back({{0, 0.7, 0}, {0, 1, 0}});
  RunOptions reference_options = options();
  reference_options.backend = BackendKind::Cpu;
  Simulation reference(s, reference_options), device(s, options());
  const ParticleSnapshot a = testing::run_to_end(reference), b = testing::run_to_end(device);
  ASSERT_EQ(a.positions.size(), b.positions.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    for (int d = 0; d < 3; ++d) worst = std::max(worst, std::abs(a.positions[i][d] - b.positions[i][d]));
  EXPECT_LT(worst, is_float32() ? 2e-4 : 1e-11) << "m, largest vertex distance from the cpu reference";
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Xpbd, ::testing::ValuesIn(all_backend_cases()), case_name);

// ---- scene keys and rules ---------------------------------------------------------------

const char* kXpbdScene = R"({"time": {"dt": 0.01, "steps": 2, "integrator": "xpbd", "xpbd_iterations": 7,
  "xpbd_substeps": 3}, "particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0}]})";

TEST(XpbdScene, KeysAreRead) {
  const Scene s = parse_scene(kXpbdScene, "xpbd");
  EXPECT_EQ(s.time.integrator, Integrator::Xpbd);
  EXPECT_EQ(s.time.xpbd_iterations, 7);
  EXPECT_EQ(s.time.xpbd_substeps, 3);
  EXPECT_STREQ(to_string(Integrator::Xpbd), "xpbd");
}

TEST(XpbdScene, RulesNameTheCauseAndTheFix) {
  Scene s = parse_scene(kXpbdScene, "xpbd");
  s.time.xpbd_iterations = 0;
  EXPECT_NE(validate_refusal(s).find("xpbd_iterations"), std::string::npos);
  s = parse_scene(kXpbdScene, "xpbd");
  s.time.adaptive.enabled = true;
  s.time.adaptive.method = AdaptiveMethod::StepDoubling;
  s.time.steps.reset();
  s.time.duration = 0.02;
  EXPECT_NE(validate_refusal(s).find("remove time.adaptive"), std::string::npos) << validate_refusal(s);
  s = parse_scene(kXpbdScene, "xpbd");
  s.cloths.push_back(square_cloth(3, 100, 0));
  s.cloths[0].drag = 0.5;
  EXPECT_NE(validate_refusal(s).find("cloths[0].drag"), std::string::npos);
  s.cloths[0].drag = 0.0;
  EXPECT_EQ(validate_refusal(s), "");
}

}  // namespace
}  // namespace drape
