// The stages a run executes, seen at run time (stats: stage_seconds and the grid's build
// count after real steps), not in the stage list's labels: a scene runs the stages it
// needs, each of them takes time, and the ones it does not need are neither timed nor run
// (no broad phase and zero grid builds without contacts).
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "contact_helpers.hpp"
#include "oscillators.hpp"

namespace drape::testing {
namespace {

class StageRuntime : public BackendTest {};

struct Seen {
  std::map<std::string, double> seconds;
  std::int64_t builds = 0;
  std::int64_t steps = 0;
};

Seen run_and_take(const Scene& s, const RunOptions& o) {
  Simulation sim(s, o);
  Seen seen;
  while (!sim.done()) {
    sim.advance();
    const SimulationStats st = sim.stats();
    for (const auto& [stage, seconds] : st.stage_seconds) seen.seconds[stage] += seconds;
    seen.builds += st.broad_phase_builds;
    seen.steps = st.step;
  }
  return seen;
}

std::set<std::string> stages_of(const Seen& s) {
  std::set<std::string> out;
  for (const auto& [stage, seconds] : s.seconds) {
    EXPECT_GT(seconds, 0.0) << "stage " << stage << " is listed but never ran";
    out.insert(stage);
  }
  return out;
}

Scene oscillator(Integrator i, std::int64_t steps) {
  return oscillator_scene({OscillatorSpec{4.0, 0.0, 1.0, 1.0, 0.1, 0.0}}, 0.01, steps, i);
}

TEST_P(StageRuntime, EachSceneRunsTheStagesItNeedsAndNoOther) {
  using Set = std::set<std::string>;
  const std::int64_t steps = 20;
  {  // springs only: no grid, no collider, no emission
    const Seen s = run_and_take(oscillator(Integrator::SymplecticEuler, steps), options());
    EXPECT_EQ(stages_of(s), (Set{"integrate", "check"}));
    EXPECT_EQ(s.builds, 0);
  }
  {  // fixed steps resolve the colliders inside the step: no stage of their own
    Scene sc = oscillator(Integrator::SymplecticEuler, steps);
    sc.planes.push_back({{0, -1, 0}, {0, 1, 0}, 0.5, 0.0});
    EXPECT_EQ(stages_of(run_and_take(sc, options())), (Set{"integrate", "check"}));
    // adaptive ones after the accepted step
    sc.time.integrator = Integrator::Dopri5;
    sc.time.steps.reset();
    sc.time.duration = 0.2;
    sc.time.adaptive.enabled = true;
    EXPECT_EQ(stages_of(run_and_take(sc, options())), (Set{"integrate", "collide", "check"}));
  }
  {  // contacts: a build every step (and the one before the first), dem has no projection stage
    Scene sc = contact_scene(ContactModel::Dem, 1e-3, steps);
    sc.particles.push_back(particles_at({{0, 0, 0}, {0.15, 0, 0}}, {}, 1.0, 0.1));
    Seen s;
    DRAPE_OR_SKIP(s = run_and_take(sc, options()));
    EXPECT_EQ(stages_of(s), (Set{"integrate", "broad phase", "check"}));
    EXPECT_EQ(s.builds, steps + 1);
    sc.contacts.model = ContactModel::Impulse;
    DRAPE_OR_SKIP(s = run_and_take(sc, options()));
    EXPECT_EQ(stages_of(s), (Set{"integrate", "broad phase", "contacts", "check"}));
  }
  {  // emitters
    Scene sc = oscillator(Integrator::SymplecticEuler, steps);
    Emitter e;
    e.rate = 1000.0;
    e.max_particles = 10;
    e.mass = 1.0;
    e.lifetime = 1.0;
    sc.emitters.push_back(e);
    const Seen s = run_and_take(sc, options());
    EXPECT_EQ(stages_of(s), (Set{"emit", "integrate", "check"}));
    EXPECT_EQ(s.builds, 0);
  }
  {  // without the instability check there is no check stage
    RunOptions o = options();
    o.stop_when_unstable = false;
    EXPECT_EQ(stages_of(run_and_take(oscillator(Integrator::Rk4, steps), o)), (Set{"integrate"}));
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, StageRuntime, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
