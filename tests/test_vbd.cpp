// time.integrator "vbd" (issue 16 part 3): the step's incremental potential falls with
// every Gauss–Seidel iteration; a hanging chain comes to its static stretch in closed
// form, closer as the iterations grow; stability at dt = 1/60 on the stiff cloth where
// explicit Euler exits 3; every backend against the cpu reference; the scene rules.
// Every physics body runs on every backend × precision.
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

double distance(const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

// A free 4×4 net of explicit springs (edges and diagonals, undamped) under gravity,
// started stretched and moving so the first step has work to do.
Scene spring_net(std::int64_t iterations) {
  Scene s = empty_scene(1.0 / 60, 1, Integrator::Vbd);
  s.time.vbd_iterations = iterations;
  std::vector<Vec3> x, v;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      x.push_back({0.12 * c + 0.01 * ((r * 7 + c * 3) % 5), -0.13 * r, 0.02 * ((r + 2 * c) % 3)});
      v.push_back({0.3 * ((c + r) % 3) - 0.3, 0.1 * r, 0.2 * (c % 2)});
    }
  s.particles.push_back(particles_at(x, v, 0.02));
  auto id = [](int r, int c) { return static_cast<std::int64_t>(4 * r + c); };
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      if (c + 1 < 4) s.springs.push_back({id(r, c), id(r, c + 1), 300.0, 0.0, 0.1});
      if (r + 1 < 4) s.springs.push_back({id(r, c), id(r + 1, c), 300.0, 0.0, 0.1});
      if (r + 1 < 4 && c + 1 < 4) s.springs.push_back({id(r, c), id(r + 1, c + 1), 100.0, 0.0, 0.14});
    }
  return s;
}

// The step's incremental potential at positions x: inertia about y = x0 + h (v0 + h g)
// for the free particles, plus the springs' elastic energy.
double incremental_energy(const Scene& s, const std::vector<Vec3>& x) {
  const double h = s.time.dt, m = s.particles[0].mass;
  double e = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const Vec3& x0 = s.particles[0].positions[i];
    const Vec3& v0 = s.particles[0].velocities[i];
    for (int d = 0; d < 3; ++d) {
      const double y = x0[d] + h * (v0[d] + h * s.gravity[d]);
      e += m / (2 * h * h) * (x[i][d] - y) * (x[i][d] - y);
    }
  }
  for (const Spring& sp : s.springs) {
    const double stretch = distance(x[sp.a], x[sp.b]) - *sp.rest_length;
    e += 0.5 * sp.stiffness * stretch * stretch;
  }
  return e;
}

class Vbd : public BackendTest {};

TEST_P(Vbd, IncrementalEnergyFallsEveryIteration) {
  std::vector<double> energy;
  for (std::int64_t iterations = 1; iterations <= 4; ++iterations) {
    const Scene s = spring_net(iterations);
    Simulation sim(s, options());
    energy.push_back(incremental_energy(s, testing::run_to_end(sim).positions));
  }
  // Rounding of the positions (float32: ~1e-7 m on ~0.4 m) moves E by less than this.
  const double noise = (is_float32() ? 1e-5 : 1e-12) * energy.front();
  for (std::size_t k = 1; k < energy.size(); ++k)
    EXPECT_LT(energy[k], energy[k - 1] - noise) << "iteration " << k + 1 << " must lower E (J) below iteration " << k;
}

// The shared hanging chain (cloth_solver_fixtures.hpp) under this solver.
Scene hanging_chain(int free, double mass, double stiffness, double rest, std::int64_t iterations) {
  Scene s = empty_scene(0.02, 100, Integrator::Vbd);
  s.time.vbd_iterations = iterations;
  s.drag = 5.0;  // with implicit Euler's own damping, settles well within the 2 s
  testing::add_hanging_chain(s, free, mass, stiffness, rest);
  return s;
}

TEST_P(Vbd, HangingChainApproachesItsStaticStretchAsIterationsGrow) {
  const int free = 6;
  const double mass = 0.05, stiffness = 400.0, rest = 0.1;
  double previous = INFINITY;
  for (std::int64_t iterations : {1, 3, 10, 30}) {
    Simulation sim(hanging_chain(free, mass, stiffness, rest, iterations), options());
    const double error = chain_equilibrium_error(testing::run_to_end(sim), free, mass, stiffness, rest);
    EXPECT_LT(error, previous) << iterations << " iterations: error must fall as the iterations grow";
    previous = error;
  }
  // The total stretch is 21 m g / k = 2.6 cm. A fixed iteration count leaves the chain
  // resting short of it (each step stops early), by 3% at 10 iterations; 30 land on it
  // to well under 0.1 %.
  EXPECT_LT(previous, is_float32() ? 2e-5 : 1e-6) << "m from the static equilibrium with 30 iterations";
}

TEST_P(Vbd, StableOnTheStiffClothWhereExplicitDiverges) {
  testing::expect_stable_on_the_stiff_cloth(Integrator::Vbd, options());
}

TEST_P(Vbd, AgreesWithTheCpuReference) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "the reference itself";
  Scene s = empty_scene(1.0 / 120, 40, Integrator::Vbd);
  s.time.vbd_iterations = 5;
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

INSTANTIATE_TEST_SUITE_P(AllBackends, Vbd, ::testing::ValuesIn(all_backend_cases()), case_name);

// ---- scene keys and rules ---------------------------------------------------------------

const char* kVbdScene = R"({"time": {"dt": 0.01, "steps": 2, "integrator": "vbd", "vbd_iterations": 7},
  "particles": [{"positions": [[0, 0, 0], [0, -0.1, 0]], "mass": 1, "radius": 0}],
  "springs": [{"a": 0, "b": 1, "stiffness": 100}]})";

TEST(VbdScene, KeysAreRead) {
  const Scene s = parse_scene(kVbdScene, "vbd");
  EXPECT_EQ(s.time.integrator, Integrator::Vbd);
  EXPECT_EQ(s.time.vbd_iterations, 7);
  EXPECT_STREQ(to_string(Integrator::Vbd), "vbd");
}

std::string parse_refusal(const std::string& text) {
  try {
    parse_scene(text, "vbd");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    return e.what();
  }
  return "";
}

TEST(VbdScene, RulesNameTheCauseAndTheFix) {
  Scene s = parse_scene(kVbdScene, "vbd");
  EXPECT_EQ(validate_refusal(s), "");
  s.time.vbd_iterations = 0;
  EXPECT_NE(validate_refusal(s).find("time.vbd_iterations"), std::string::npos) << validate_refusal(s);
  s = parse_scene(kVbdScene, "vbd");
  s.time.adaptive.enabled = true;
  s.time.adaptive.method = AdaptiveMethod::StepDoubling;
  s.time.steps.reset();
  s.time.duration = 0.02;
  EXPECT_NE(validate_refusal(s).find("remove time.adaptive"), std::string::npos) << validate_refusal(s);
  s = parse_scene(kVbdScene, "vbd");
  s.springs.clear();
  EXPECT_NE(validate_refusal(s).find("symplectic_euler"), std::string::npos) << validate_refusal(s);
  s.cloths.push_back(square_cloth(3, 100, 0));
  EXPECT_EQ(validate_refusal(s), "");
  s.cloths[0].drag = 0.5;
  EXPECT_NE(validate_refusal(s).find("cloths[0].drag"), std::string::npos) << validate_refusal(s);
  // The parser applies the same rules, with the key's path.
  std::string text = kVbdScene;
  text.replace(text.find("\"vbd_iterations\": 7"), 19, "\"vbd_iterations\": 0");
  EXPECT_NE(parse_refusal(text).find("time.vbd_iterations"), std::string::npos) << parse_refusal(text);
  text = kVbdScene;
  text.replace(text.find("\"vbd_iterations\""), 16, "\"vbd_iteration\"");
  EXPECT_NE(parse_refusal(text).find("vbd_iteration"), std::string::npos) << parse_refusal(text);
}

}  // namespace
}  // namespace drape
