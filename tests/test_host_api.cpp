// What a host program linking drape does beyond stepping: write positions and
// velocities by id, push particles with its own forces, and the C API over all that.
#include <cmath>
#include <cstring>

#include "backend_matrix.hpp"
#include "drape/drape_c.h"

namespace drape::testing {
namespace {

class HostApi : public BackendTest {};

// With no other force, half a kick, the drift and half a kick integrate a constant
// force exactly, whatever the scheme.
TEST_P(HostApi, ConstantExternalForceMatchesClosedForm) {
  const double dt = 0.01, mass = 2.0;
  const std::int64_t k = 50;
  const Vec3 x0{1.0, 2.0, 3.0}, v0{0.5, -1.0, 0.0}, force{4.0, 0.0, -2.0};
  for (Integrator integrator : all_integrators()) {
    SCOPED_TRACE(to_string(integrator));
    Scene scene = empty_scene(dt, k, integrator);
    scene.gravity = {0, 0, 0};
    scene.particles.push_back(particles_at({x0, {0, 0, 0}}, {v0, {0, 0, 0}}, mass));
    Simulation sim(scene, options());
    sim.set_external_forces({0}, {force});
    const ParticleSnapshot p = run_to_end(sim);
    const double t = static_cast<double>(k) * dt, tol = 200.0 * epsilon_of(precision()) * 10.0;
    for (std::size_t c = 0; c < 3; ++c) {
      EXPECT_NEAR(p.positions[0][c], x0[c] + v0[c] * t + 0.5 * force[c] / mass * t * t, tol) << c;
      EXPECT_NEAR(p.velocities[0][c], v0[c] + force[c] / mass * t, tol) << c;
    }
    EXPECT_EQ(p.positions[1], (Vec3{0, 0, 0}));  // not listed: no force
  }
}

TEST_P(HostApi, ExternalForceUnderAdaptiveSteppingMatchesClosedForm) {
  Scene scene = empty_scene(0.05, 1, Integrator::Dopri5);
  scene.time.steps.reset();
  scene.time.duration = 1.0;
  scene.time.adaptive.enabled = true;
  scene.time.adaptive.tolerance = 1e-9;
  scene.particles.push_back(particles_at({{0, 1, 0}}, {{1, 0, 0}}, 0.5));
  Simulation sim(scene, options());
  sim.set_external_forces({0}, {{0, 0.25 * 9.81, 0}});  // half its weight (m = 0.5)
  const ParticleSnapshot p = run_to_end(sim);
  const double tol = is_float32() ? 1e-4 : 1e-9;
  EXPECT_NEAR(sim.time(), 1.0, 1e-12);
  EXPECT_NEAR(p.positions[0][1], 1.0 - 0.25 * 9.81, tol);
  EXPECT_NEAR(p.positions[0][0], 1.0, tol);
}

TEST_P(HostApi, ForceCancellingWeightHoldsParticleAndCanBeRemoved) {
  Scene scene = empty_scene(0.01, 20, Integrator::Verlet);
  scene.particles.push_back(particles_at({{0, 5, 0}}, {}, 3.0));
  Simulation sim(scene, options());
  sim.set_external_forces({0}, {{0, 3.0 * 9.81, 0}});
  for (int i = 0; i < 10; ++i) sim.advance();
  EXPECT_NEAR(sim.particles().positions[0][1], 5.0, 1e-5);
  sim.set_external_forces({}, {});
  run_to_end(sim);
  EXPECT_LT(sim.particles().positions[0][1], 5.0 - 0.01);  // falls once released
}

TEST_P(HostApi, WrittenPositionsAndVelocitiesAreReadBackAndUsed) {
  Scene scene = empty_scene(0.1, 10, Integrator::SymplecticEuler);
  scene.gravity = {0, 0, 0};
  scene.particles.push_back(particles_at({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}, {}, 1.0));
  scene.particles.push_back(particles_at({{9, 9, 9}}, {}, 1.0, 0.0, /*pinned=*/true));
  Simulation sim(scene, options());
  sim.set_positions({2, 0}, {{-2, 0, 0}, {10, 0, 0}});
  sim.set_velocities({0, 3}, {{1, 0, 0}, {5, 5, 5}});
  sim.set_positions({3}, {{7, 7, 7}});  // an animated pin
  ParticleSnapshot p = sim.particles();
  EXPECT_EQ(p.positions[0], (Vec3{10, 0, 0}));
  EXPECT_EQ(p.positions[2], (Vec3{-2, 0, 0}));
  EXPECT_EQ(p.velocities[0], (Vec3{1, 0, 0}));
  EXPECT_EQ(p.velocities[3], (Vec3{0, 0, 0}));  // pinned: stays at rest
  p = run_to_end(sim);
  EXPECT_NEAR(p.positions[0][0], 11.0, 1e-5);
  EXPECT_EQ(p.positions[1], (Vec3{1, 1, 1}));
  EXPECT_EQ(p.positions[3], (Vec3{7, 7, 7}));
}

TEST_P(HostApi, BadWritesAreRefusedAndChangeNothing) {
  Scene scene = empty_scene(0.1, 10, Integrator::Verlet);
  scene.particles.push_back(particles_at({{0, 0, 0}, {1, 1, 1}}, {}, 1.0));
  Simulation sim(scene, options());
  const auto expect_bad = [](auto&& call) {
    try {
      call();
      ADD_FAILURE() << "accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::BadInput) << e.what();
    }
  };
  expect_bad([&] { sim.set_positions({0, 2}, {{5, 5, 5}, {6, 6, 6}}); });        // no id 2
  expect_bad([&] { sim.set_positions({1, 1}, {{5, 5, 5}, {6, 6, 6}}); });        // twice
  expect_bad([&] { sim.set_velocities({0}, {}); });                              // lengths
  expect_bad([&] { sim.set_velocities({0}, {{NAN, 0, 0}}); });                   // non-finite
  expect_bad([&] { sim.set_external_forces({-1}, {{1, 0, 0}}); });              // no id -1
  expect_bad([&] { sim.set_states({0}, {{5, 5, 5}}, {}); });                      // lengths
  expect_bad([&] { sim.set_states({1}, {{5, 5, 5}}, {{INFINITY, 0, 0}}); });      // non-finite
  const ParticleSnapshot p = sim.particles();
  EXPECT_EQ(p.positions[0], (Vec3{0, 0, 0}));
  EXPECT_EQ(p.positions[1], (Vec3{1, 1, 1}));
}

// set_states (one upload, a kept grid rebuilt only as far as the moves need) against
// set_positions + set_velocities (a grid built each call): a DEM pile with a skin whose
// particles are all nudged every step, as the MPI halo refresh does with its ghosts.
TEST_P(HostApi, SetStatesActsAsSetPositionsAndSetVelocities) {
  Scene scene = empty_scene(0.0005, 60, Integrator::SymplecticEuler);
  scene.time.output_every = 1;  // stats().contacts is counted on frames
  std::vector<Vec3> x, v;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      x.push_back({0.05 * i + 0.002 * j, 0.03 + 0.05 * j, 0.0});
      v.push_back({i < 3 ? 2.0 : -2.0, 0.0, 0.0});
    }
  scene.particles.push_back(particles_at(x, v, 0.01));
  scene.particles.back().radius = 0.024;
  scene.planes.push_back(Plane{});
  scene.contacts.enabled = true;
  scene.contacts.model = ContactModel::Dem;
  scene.contacts.stiffness = 2000;
  scene.contacts.skin = 0.01;
  Simulation a(scene, options()), b(scene, options());
  std::vector<std::int64_t> ids(x.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int64_t>(i);
  std::int64_t contacts = 0;
  while (!a.done()) {
    a.advance();
    b.advance();
    ParticleSnapshot pa = a.particles();
    for (auto& p : pa.positions) p[2] += 1e-4;  // an outside write: every particle moves
    for (auto& w : pa.velocities) w[2] = 0.1;
    a.set_positions(ids, pa.positions);
    a.set_velocities(ids, pa.velocities);
    ParticleSnapshot pb = b.particles();
    for (auto& p : pb.positions) p[2] += 1e-4;
    for (auto& w : pb.velocities) w[2] = 0.1;
    b.set_states(ids, pb.positions, pb.velocities);
    contacts = std::max(contacts, a.stats().contacts);
  }
  EXPECT_GT(contacts, 0) << "the blocks must collide";
  const ParticleSnapshot pa = a.particles(), pb = b.particles();
  const double tol = precision() == Precision::Float64 ? 1e-12 : 1e-5;
  for (std::size_t i = 0; i < ids.size(); ++i)
    for (std::size_t c = 0; c < 3; ++c) {
      EXPECT_NEAR(pa.positions[i][c], pb.positions[i][c], tol) << i;
      EXPECT_NEAR(pa.velocities[i][c], pb.velocities[i][c], 1e3 * tol) << i;
    }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, HostApi, ::testing::ValuesIn(all_backend_cases()), case_name);

// The C API in-tree (so that the sanitizer run covers it; tests/consumer/c links the
// installed one).
TEST(CApi, StepsCopiesAndReportsErrors) {
  const char* scene =
      R"({ "backend": "cpu", "time": { "dt": 0.01, "steps": 10, "integrator": "verlet" },
           "particles": [ { "positions": [[0, 1, 0]], "mass": 1, "radius": 0 } ] })";
  drape_sim* sim = drape_create(scene, "cpu");
  ASSERT_NE(sim, nullptr) << drape_last_error();
  EXPECT_EQ(drape_step(sim, 4), 0);
  EXPECT_EQ(drape_done(sim), 0);
  EXPECT_EQ(drape_step(sim, 100), 0);
  EXPECT_EQ(drape_done(sim), 1);
  EXPECT_NEAR(drape_time(sim), 0.1, 1e-15);
  ASSERT_EQ(drape_particle_count(sim), 1);
  double xyz[3] = {0, 0, 0}, v[3] = {0, 0, 0};
  EXPECT_EQ(drape_copy_positions(sim, xyz, 3), 0);
  EXPECT_EQ(drape_copy_velocities(sim, v, 3), 0);
  EXPECT_NEAR(xyz[1], 1.0 - 0.5 * 9.81 * 0.01, 1e-12);
  EXPECT_NEAR(v[1], -0.981, 1e-12);

  EXPECT_EQ(drape_copy_positions(sim, xyz, 2), 2);
  EXPECT_NE(std::strstr(drape_last_error(), "capacity"), nullptr);
  EXPECT_EQ(drape_step(sim, 1), 2);
  EXPECT_EQ(drape_step(sim, -1), 2);
  EXPECT_EQ(drape_step(nullptr, 1), 2);
  EXPECT_EQ(drape_copy_positions(nullptr, xyz, 3), 2);
  EXPECT_EQ(drape_particle_count(nullptr), -1);
  EXPECT_TRUE(std::isnan(drape_time(nullptr)));
  drape_destroy(sim);

  EXPECT_EQ(drape_create(R"({ "time": { "dt": -1, "steps": 1 } })", nullptr), nullptr);
  EXPECT_NE(std::strstr(drape_last_error(), "time.dt"), nullptr) << drape_last_error();
  EXPECT_EQ(drape_create("not json", nullptr), nullptr);
  EXPECT_EQ(drape_create(nullptr, nullptr), nullptr);
  EXPECT_EQ(drape_create(scene, "abacus"), nullptr);
  EXPECT_NE(std::strstr(drape_last_error(), "abacus"), nullptr);
  drape_destroy(nullptr);
}

}  // namespace
}  // namespace drape::testing
