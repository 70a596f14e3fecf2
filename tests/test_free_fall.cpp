// Free fall, the textbook first example: explicit Euler's error is exactly (k/2) dt² |g|
// (docs/numerics.md, correction 4), implicit and symplectic Euler err by the same amount the other way
// (correction 3 there), and the second-order-and-up schemes integrate a constant
// acceleration exactly.
#include <cmath>

#include "backend_matrix.hpp"

namespace drape::testing {
namespace {

class FreeFall : public BackendTest {};

TEST_P(FreeFall, ErrorOfEachSchemeMatchesClosedForm) {
  const double dt = 0.01, g = -9.81;
  const std::int64_t k = 100;
  const Vec3 x0{0.25, 10.0, -0.5}, v0{1.0, 2.0, 0.0};
  for (Integrator integrator : all_integrators()) {
    SCOPED_TRACE(to_string(integrator));
    Scene scene = empty_scene(dt, k, integrator);
    scene.gravity = {0, g, 0};
    scene.particles.push_back(particles_at({x0}, {v0}, 1.0));
    Simulation sim(scene, options());
    const ParticleSnapshot p = run_to_end(sim);
    const double t = static_cast<double>(k) * dt;
    const double exact_y = x0[1] + v0[1] * t + 0.5 * g * t * t;
    const double exact_vy = v0[1] + g * t;
    const double euler_error = 0.5 * static_cast<double>(k) * dt * dt * std::abs(g);
    double expected_error = 0.0;  // numerical minus exact
    if (integrator == Integrator::ExplicitEuler) expected_error = euler_error;
    if (integrator == Integrator::ImplicitEuler || integrator == Integrator::SymplecticEuler)
      expected_error = -euler_error;
    // Rounding: a few hundred operations on values of order 10.
    const double tol = 20.0 * static_cast<double>(k) * epsilon_of(precision()) * 10.0;
    EXPECT_NEAR(p.positions[0][1] - exact_y, expected_error, tol);
    EXPECT_NEAR(p.velocities[0][1], exact_vy, tol);
    EXPECT_NEAR(p.positions[0][0], x0[0] + v0[0] * t, tol);  // no force along x
    EXPECT_EQ(p.positions[0][2], x0[2]);
  }
}

TEST_P(FreeFall, PinnedParticlesNeverMove) {
  for (Integrator integrator : all_integrators()) {
    SCOPED_TRACE(to_string(integrator));
    Scene scene = empty_scene(0.01, 50, integrator);
    scene.particles.push_back(particles_at({{1, 2, 3}}, {{5, 5, 5}}, 2.0, 0.0, /*pinned=*/true));
    scene.particles.push_back(particles_at({{0, 2, 0}}, {}, 1.0));
    scene.springs.push_back({0, 1, 100.0, 0.5, std::nullopt});
    Simulation sim(scene, options());
    const ParticleSnapshot p = run_to_end(sim);
    EXPECT_EQ(p.positions[0], (Vec3{1, 2, 3}));
    EXPECT_EQ(p.velocities[0], (Vec3{0, 0, 0}));
    EXPECT_NE(p.positions[1][1], 2.0);  // the free end did move
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, FreeFall, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape::testing
