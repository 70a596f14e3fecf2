// Long-run energy behaviour: the symplectic schemes keep the oscillator's energy error
// bounded (no drift) over 10^5 steps.
#include <cmath>

#include "oscillators.hpp"

namespace drape::testing {
namespace {

class Energy : public BackendTest {};

TEST_P(Energy, SymplecticSchemesKeepEnergyBoundedOver1e5Steps) {
  const OscillatorSpec osc{1.0, 0.0, 1.0, 10.0, 1.0, 0.0};  // ω = 1
  const double h = 0.1;
  const std::int64_t steps = 100000;
  struct Bound {
    Integrator integrator;
    double bound;  // on |E − E0| / E0: the modified-energy oscillation, O(hω) and O((hω)²)
  };
  for (const Bound& b : {Bound{Integrator::SymplecticEuler, 0.06}, Bound{Integrator::Verlet, 0.004}}) {
    SCOPED_TRACE(to_string(b.integrator));
    Scene scene = oscillator_scene({osc}, h, steps, b.integrator);
    scene.time.output_every = 997;  // sample the energy at phases spread over the orbit
    Simulation sim(scene, options());
    const double e0 = sim.stats().potential_energy;  // starts at rest: all potential
    double worst = 0.0, last = 0.0;
    while (!sim.done()) {
      sim.advance();
      if (!sim.frame_due()) continue;
      const SimulationStats st = sim.stats();
      last = std::abs(st.kinetic_energy + st.potential_energy - e0) / e0;
      worst = std::max(worst, last);
    }
    EXPECT_LT(worst, b.bound);
    EXPECT_GT(worst, 1e-4 * b.bound);  // the samples did see the energy oscillation
  }
}

// Explicit Euler, on the same oscillator, drifts without bound: the contrast that makes
// the bound above meaningful.
TEST_P(Energy, ExplicitEulerDriftsOnTheSameOscillator) {
  // Far from the anchor: the amplitude grows to ~150 m and must not cross it.
  const OscillatorSpec osc{1.0, 0.0, 1.0, 1000.0, 1.0, 0.0};
  Simulation sim(oscillator_scene({osc}, 0.1, 1000, Integrator::ExplicitEuler), options());
  const double e0 = sim.stats().potential_energy;
  run_to_end(sim);
  const SimulationStats st = sim.stats();
  // (1 + (hω)²)^n = 1.01^1000 ≈ 2e4.
  EXPECT_GT((st.kinetic_energy + st.potential_energy) / e0, 1e4);
}

// The reported spring energy reads each spring's ends by slot: with contacts the spring
// ends take the first slots and the free particles (declared first here) come after.
TEST_P(Energy, SpringEnergyFollowsTheSlotsWithContacts) {
  for (const bool contacts : {false, true}) {
    SCOPED_TRACE(contacts ? "contacts" : "no contacts");
    Scene scene = empty_scene(0.001, 1, Integrator::SymplecticEuler);
    scene.gravity = {0, 0, 0};
    scene.contacts.enabled = contacts;
    // ids 0..2, free, no two of them 2 m apart (the spring's length)
    scene.particles.push_back({{{10, 0, 0}, {10, 5, 0}, {10, 0, 7}}, {}, 1.0, 0.1, false});
    scene.particles.push_back({{{0, 0, 0}, {2, 0, 0}}, {}, 1.0, 0.1, false});  // ids 3, 4
    scene.springs.push_back({3, 4, 100.0, 0.0, 1.0});  // stretched by 1 m: 0.5 k 1² = 50 J
    Simulation sim(scene, options());
    EXPECT_NEAR(sim.stats().potential_energy, 50.0, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, Energy, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
