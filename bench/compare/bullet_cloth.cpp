// Issue 16 part 2's cloth (bench/bench_scenes.hpp issue16_cloth_scene: 100 × 100, 1 kg,
// two corner pins, dt = 1/600 s, 300 steps) in drape's implicit Euler, cold and warm CG
// starts at two tolerances in both precisions, beside Bullet's btSoftBody on the same
// grid, mass, pins and step (4 position iterations, one thread), in one run. Prints
// vertex-steps per second, CG iterations per step and the sag (lowest vertex y after the
// run) against a converged float64 reference (cg_tolerance 1e-10, cold). Bullet's links
// take a stiffness in [0, 1] per position iteration, not N/m: it runs the same topology
// at its stiffest (structural and shear 1, bend 0.1), so its sag is shown, not compared.
// Bullet is a comparison here, never a dependency of drape.
//
//   drape_bullet_compare [repeats]   (runs are interleaved; the fastest of each is shown)
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backends/registry.hpp"
#include "bench/bench_scenes.hpp"
#include "integrators/stepper.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace {

using namespace drape;
using Clock = std::chrono::steady_clock;

struct Run {
  std::string name;
  double seconds = std::numeric_limits<double>::infinity();
  double iterations_per_step = 0.0;
  std::int64_t failures = 0;
  double sag = 0.0;
};

struct DrapeCase {
  Precision precision;
  double tolerance;
  bool warm;
};

// The steps as the pipeline takes them for this scene (no colliders, no contacts): the
// Stepper alone, timed from the first step to the last.
Run run_drape(const DrapeCase& c) {
  Scene scene = bench_scenes::issue16_cloth_scene(c.tolerance);
  expand_cloths(scene);
  const SystemLayout layout = build_system(scene, c.precision);
  const auto backend = create_backend(BackendKind::Cpu, c.precision);
  backend->initialize(layout.desc);
  StepperOptions o;
  o.integrator = Integrator::ImplicitEuler;
  o.size = 2 * layout.capacity;
  o.velocity_dependent_forces = false;
  o.cg_tolerance = scene.time.cg_tolerance;
  o.cg_max_iterations = scene.time.cg_max_iterations;
  o.cg_warm_start = c.warm;
  Stepper stepper(*backend, o);
  auto u0 = backend->allocate(o.size), u1 = backend->allocate(o.size);
  backend->upload(*u0, layout.initial_state);
  StepCounters counters;
  const std::int64_t steps = *scene.time.steps;
  const auto t0 = Clock::now();
  for (std::int64_t k = 0; k < steps; ++k) {
    stepper.step(*u0, *u1, scene.time.dt, counters);
    stepper.accept();
    std::swap(u0, u1);
  }
  backend->synchronize();
  Run r;
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.iterations_per_step = double(counters.cg_iterations) / double(steps);
  r.failures = counters.cg_failures;
  std::vector<Real4> state;
  backend->download(*u0, state);
  r.sag = std::numeric_limits<double>::infinity();
  for (std::int64_t i = 0; i < layout.capacity; ++i) r.sag = std::min(r.sag, state[std::size_t(i)][1]);
  return r;
}

Run run_bullet() {
  const Scene scene = bench_scenes::issue16_cloth_scene();
  const Cloth& c = scene.cloths.front();
  const double side = c.spacing * double(c.cols - 1);
  btSoftBodyRigidBodyCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btSoftRigidDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, -9.81, 0));
  btSoftBodyWorldInfo& info = world.getWorldInfo();
  info.m_gravity = btVector3(0, -9.81, 0);
  info.m_sparsesdf.Initialize();
  const btScalar y = btScalar(c.origin[1]), x0 = btScalar(c.origin[0]), z0 = btScalar(c.origin[2]);
  const btScalar x1 = x0 + btScalar(side), z1 = z0 + btScalar(side);
  // Pins at the two corners of the first row (drape's vertices 0 and cols − 1).
  btSoftBody* cloth = btSoftBodyHelpers::CreatePatch(info, btVector3(x0, y, z0), btVector3(x1, y, z0),
                                                     btVector3(x0, y, z1), btVector3(x1, y, z1), int(c.cols),
                                                     int(c.rows), 1 + 2, true);
  btSoftBody::Material* bend = cloth->appendMaterial();
  bend->m_kLST = 0.1f;
  cloth->generateBendingConstraints(2, bend);
  cloth->m_cfg.piterations = 4;
  cloth->setTotalMass(btScalar(c.total_mass));
  world.addSoftBody(cloth);
  const std::int64_t steps = *scene.time.steps;
  const auto t0 = Clock::now();
  for (std::int64_t k = 0; k < steps; ++k) world.stepSimulation(btScalar(scene.time.dt), 0);
  Run r;
  r.name = "bullet btSoftBody (piterations 4)";
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  r.sag = std::numeric_limits<double>::infinity();
  for (int i = 0; i < cloth->m_nodes.size(); ++i) r.sag = std::min(r.sag, double(cloth->m_nodes[i].m_x.y()));
  world.removeSoftBody(cloth);
  delete cloth;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
  const Scene scene = bench_scenes::issue16_cloth_scene();
  const double vertex_steps = double(scene.cloths.front().rows * scene.cloths.front().cols) * double(*scene.time.steps);
  const Run reference = run_drape({Precision::Float64, 1e-10, false});
  std::printf("reference: float64, cg_tolerance 1e-10, cold: sag %.6f m, %.1f CG iterations a step\n", reference.sag,
              reference.iterations_per_step);
  std::vector<DrapeCase> cases;
  for (Precision p : {Precision::Float32, Precision::Float64})
    for (double tol : {1e-4, 1e-8})
      for (bool warm : {false, true}) cases.push_back({p, tol, warm});
  std::vector<Run> best(cases.size() + 1);
  for (int rep = 0; rep < repeats; ++rep) {
    for (std::size_t k = 0; k < cases.size(); ++k) {
      Run r = run_drape(cases[k]);
      r.name = std::string("drape cpu ") + to_string(cases[k].precision) + " tol " +
               (cases[k].tolerance == 1e-4 ? "1e-4" : "1e-8") + (cases[k].warm ? " warm" : " cold");
      if (r.seconds < best[k].seconds) best[k] = r;
    }
    Run b = run_bullet();
    if (b.seconds < best.back().seconds) best.back() = b;
  }
  std::printf("%-34s %12s %10s %10s %12s %10s\n", "run", "Mvtx-step/s", "CG it/step", "failures", "sag (m)",
              "sag err");
  for (const Run& r : best) {
    const bool drape_run = r.name.rfind("drape", 0) == 0;
    std::printf("%-34s %12.3f %10.1f %10lld %12.6f %9.3f%%\n", r.name.c_str(), vertex_steps / r.seconds / 1e6,
                r.iterations_per_step, static_cast<long long>(r.failures), r.sag,
                drape_run ? 100.0 * (r.sag - reference.sag) / (1.0 - reference.sag) : 0.0);
  }
  return 0;
}
