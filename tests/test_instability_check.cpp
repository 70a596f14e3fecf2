// The per-step instability check (exit 3) on every backend, including a backend that
// takes each step's report one step late (cuda, opencl: the check is queued and read
// during the next step): the run stops at the step the state went bad or the one after, never
// lets a bad state out (frames, reads, checkpoints see only checked states), and the
// message names the step and a particle that really is bad.
#include <cmath>
#include <optional>
#include <regex>
#include <string>

#include "backend_matrix.hpp"

namespace drape::testing {
namespace {

class InstabilityCheck : public BackendTest {};

// One particle on a stiff spring to a pinned one, explicit Euler far beyond its
// stability limit (h·ω = 10): the amplitude grows tenfold a step until it overflows or
// runs away.
Scene diverging_spring(std::int64_t output_every) {
  Scene s = empty_scene(1e-2, 400, Integrator::ExplicitEuler);
  s.gravity = {0, 0, 0};
  s.time.output_every = output_every;
  s.particles.push_back(particles_at({{0, 0, 0}}, {{0, 0, 0}}, 1.0, 0.0, /*pinned=*/true));
  s.particles.push_back(particles_at({{1.01, 0, 0}}, {{0, 0, 0}}, 1.0));
  Spring k;
  k.a = 0;
  k.b = 1;
  k.stiffness = 1e6;  // ω = 1000 /s
  k.rest_length = 1.0;
  s.springs.push_back(k);
  return s;
}

// The run-away limit here is about 1.01e6 m from the box centre (0.505, 0, 0): a particle
// beyond twice that is bad for certain.
constexpr double kSurelyBad = 2.1e6;

struct Stop {
  std::int64_t step = -1;  // the step at which advance() threw
  std::string message;
  bool bad_state_seen = false;  // a frame read showed a non-finite or runaway particle
};

Stop run_until_unstable(const Scene& s, const RunOptions& o) {
  Simulation sim(s, o);
  Stop stop;
  try {
    while (!sim.done()) {
      sim.advance();
      if (!sim.frame_due()) continue;
      for (const Vec3& x : sim.particles().positions)
        if (!std::isfinite(x[0]) || std::abs(x[0]) > kSurelyBad) stop.bad_state_seen = true;
    }
  } catch (const UnstableError& e) {
    stop.step = sim.step_index();
    stop.message = e.what();
  }
  return stop;
}

TEST_P(InstabilityCheck, StopsWithinOneStepOfTheBadStateAndNamesIt) {
  const Stop every_step = run_until_unstable(diverging_spring(1), options());      // a frame each step
  const Stop deferred = run_until_unstable(diverging_spring(1000), options());     // no frame until the end
  ASSERT_GT(every_step.step, 0) << "the explicit run should have been stopped";
  ASSERT_GT(deferred.step, 0) << "the explicit run should have been stopped";
  EXPECT_FALSE(every_step.bad_state_seen);
  EXPECT_FALSE(deferred.bad_state_seen);
  EXPECT_GE(deferred.step, every_step.step);
  EXPECT_LE(deferred.step, every_step.step + 1);
  // The message names the step the run stopped at and the particle (id 1: the pinned
  // one never moves).
  for (const Stop* s : {&every_step, &deferred}) {
    EXPECT_NE(s->message.find("at step " + std::to_string(s->step) + " "), std::string::npos) << s->message;
    EXPECT_NE(s->message.find("particle 1 "), std::string::npos) << s->message;
  }
}

TEST_P(InstabilityCheck, ReadsBetweenFramesSeeOnlyCheckedStates) {
  // particles() after a step that is not a frame: either a good state, or the
  // UnstableError of that step (never a state the check would have refused).
  Simulation sim(diverging_spring(1000), options());
  bool stopped = false;
  for (int step = 0; step < 400 && !stopped; ++step) {
    try {
      sim.advance();
      const ParticleSnapshot p = sim.particles();
      for (const Vec3& x : p.positions) {
        ASSERT_TRUE(std::isfinite(x[0])) << "step " << sim.step_index();
        ASSERT_LT(std::abs(x[0]), kSurelyBad) << "step " << sim.step_index();
      }
    } catch (const UnstableError&) {
      stopped = true;
    }
  }
  EXPECT_TRUE(stopped);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, InstabilityCheck, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
