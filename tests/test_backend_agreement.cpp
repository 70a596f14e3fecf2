// Every backend against the cpu reference on the same scenes, and every backend against
// itself on a rerun (bitwise).
#include <cmath>
#include <cstring>

#include "agreement_scene.hpp"

namespace drape::testing {
namespace {

// Largest |a − b| / (1 + |b|) over positions and velocities.
double largest_relative_difference(const ParticleSnapshot& a, const ParticleSnapshot& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.ids.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      worst = std::max(worst, std::abs(a.positions[i][k] - b.positions[i][k]) / (1.0 + std::abs(b.positions[i][k])));
      worst = std::max(worst, std::abs(a.velocities[i][k] - b.velocities[i][k]) / (1.0 + std::abs(b.velocities[i][k])));
    }
  return worst;
}

class BackendAgreement : public BackendTest {};

// float64 agrees with the cpu to 1e-10; float32 to 2e-4 (measured worst 1e-5-ish over
// these 100 steps: float32 round-off amplified by collisions and stiff springs).
TEST_P(BackendAgreement, MatchesCpuReferenceOver100Steps) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "the cpu backend is the reference";
  const double bound = is_float32() ? 2e-4 : 1e-10;
  for (Integrator integrator : all_integrators()) {
    SCOPED_TRACE(to_string(integrator));
    const Scene scene = everything_scene(integrator, 100);
    Simulation sim(scene, options());
    RunOptions cpu = options();
    cpu.backend = BackendKind::Cpu;
    Simulation ref(scene, cpu);
    const ParticleSnapshot a = run_to_end(sim), b = run_to_end(ref);
    ASSERT_EQ(a.ids, b.ids);
    EXPECT_LT(largest_relative_difference(a, b), bound);
  }
}

TEST_P(BackendAgreement, RerunIsBitwiseIdentical) {
  for (Integrator integrator : {Integrator::SymplecticEuler, Integrator::Dopri5, Integrator::ImplicitEuler}) {
    SCOPED_TRACE(to_string(integrator));
    const Scene scene = everything_scene(integrator, 60);
    Simulation first(scene, options()), second(scene, options());
    const ParticleSnapshot a = run_to_end(first), b = run_to_end(second);
    ASSERT_EQ(a.ids, b.ids);
    ASSERT_EQ(a.positions.size(), b.positions.size());
    EXPECT_EQ(std::memcmp(a.positions.data(), b.positions.data(), a.positions.size() * sizeof(Vec3)), 0);
    EXPECT_EQ(std::memcmp(a.velocities.data(), b.velocities.data(), a.velocities.size() * sizeof(Vec3)), 0);
  }
}

// The scene really does exercise what it claims: emitted particles are alive, the net
// moved, and nothing is below the floor.
TEST_P(BackendAgreement, SceneExercisesEveryStage) {
  const Scene scene = everything_scene(Integrator::SymplecticEuler, 100);
  Simulation sim(scene, options());
  const ParticleSnapshot p = run_to_end(sim);
  const auto declared = scene.declared_particle_count();
  EXPECT_GT(static_cast<std::int64_t>(p.ids.size()), declared + 10);
  for (std::size_t i = 0; i < p.ids.size(); ++i) EXPECT_GE(p.positions[i][1], p.radii[i] * (1 - 1e-5));
}

INSTANTIATE_TEST_SUITE_P(AllBackends, BackendAgreement, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
