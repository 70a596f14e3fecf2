// Builds a scene in code, runs it through the installed drape and checks what it reads
// back: free fall against the closed form (velocity Verlet integrates a constant
// acceleration exactly), a written velocity, and an external force that cancels gravity.
#include <drape/config.hpp>
#include <drape/simulation.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace {

int failures = 0;

void expect_near(const char* what, double got, double want, double tol) {
  if (std::abs(got - want) <= tol) return;
  std::fprintf(stderr, "FAIL %s: got %.17g, want %.17g (tol %g)\n", what, got, want, tol);
  ++failures;
}

drape::Scene free_fall_scene(std::int64_t steps, double dt) {
  drape::Scene scene;
  scene.name = "consumer_free_fall";
  scene.backend = drape::BackendKind::Cpu;
  scene.time.dt = dt;
  scene.time.steps = steps;
  scene.time.integrator = drape::Integrator::Verlet;
  scene.gravity = {0.0, -9.81, 0.0};
  drape::ParticleGroup group;
  group.positions = {{0.0, 10.0, 0.0}, {1.0, 5.0, -2.0}, {-3.0, 0.5, 4.0}};
  group.velocities = {{1.0, 2.0, 0.0}, {0.0, 0.0, 0.5}, {-1.0, 7.0, 0.0}};
  group.mass = 0.5;
  group.radius = 0.05;
  scene.particles.push_back(group);
  return scene;
}

}  // namespace

int main() {
  const std::int64_t steps = 200;
  const double dt = 0.005, g = -9.81;
  const drape::Scene scene = free_fall_scene(steps, dt);
  drape::Simulation sim(scene);
  std::printf("drape consumer: backend %s (%s), opencl built in: %d, cuda built in: %d\n", sim.backend_name().c_str(),
              sim.device().c_str(), DRAPE_BUILT_WITH_OPENCL, DRAPE_BUILT_WITH_CUDA);

  // Particle 2 is held in place by an external force equal and opposite to its weight.
  const double mass = scene.particles[0].mass;
  sim.set_external_forces({2}, {{0.0, -mass * g, 0.0}});
  // Half way, particle 1 is given a new velocity; from there it falls from its state then.
  drape::Vec3 x1_mid{}, v1_new{0.0, 3.0, 0.0};
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() == steps / 2) {
      x1_mid = sim.particles().positions[1];
      sim.set_velocities({1}, {v1_new});
    }
  }

  const drape::ParticleSnapshot p = sim.particles();
  if (p.ids.size() != 3) {
    std::fprintf(stderr, "FAIL: %zu particles read back, want 3\n", p.ids.size());
    return 1;
  }
  const double t = static_cast<double>(steps) * dt, tol = 1e-9;
  expect_near("time", sim.time(), t, 1e-12);
  const auto& x0 = scene.particles[0].positions[0];
  const auto& v0 = scene.particles[0].velocities[0];
  expect_near("p0.x", p.positions[0][0], x0[0] + v0[0] * t, tol);
  expect_near("p0.y", p.positions[0][1], x0[1] + v0[1] * t + 0.5 * g * t * t, tol);
  expect_near("p0.vy", p.velocities[0][1], v0[1] + g * t, tol);
  const double t2 = t / 2;
  expect_near("p1.y", p.positions[1][1], x1_mid[1] + v1_new[1] * t2 + 0.5 * g * t2 * t2, tol);
  expect_near("p1.z", p.positions[1][2], x1_mid[2], tol);
  const auto& x2 = scene.particles[0].positions[2];
  const auto& v2 = scene.particles[0].velocities[2];
  expect_near("p2.x", p.positions[2][0], x2[0] + v2[0] * t, tol);
  expect_near("p2.y (weightless)", p.positions[2][1], x2[1] + v2[1] * t, tol);
  expect_near("p2.vy (weightless)", p.velocities[2][1], v2[1], tol);

  // Bad input is an exception with an exit code, not a crash.
  try {
    sim.set_positions({99}, {{0, 0, 0}});
    std::fprintf(stderr, "FAIL: an unknown id was accepted\n");
    ++failures;
  } catch (const drape::Error& e) {
    if (e.code() != drape::ExitCode::BadInput) ++failures;
  }
  if (failures) return 1;
  std::printf("drape consumer: OK (%zu particles, t = %g s)\n", p.ids.size(), sim.time());
  return 0;
}
