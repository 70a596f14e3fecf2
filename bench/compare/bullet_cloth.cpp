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
//   drape_bullet_compare [repeats] [--cases LIST] [--reference FILE] [--phases] [--no-bullet]
//
// Runs are interleaved (each case once per round, Bullet last); the fastest of each is
// shown. LIST: comma-separated cases precision:tolerance:start, e.g. f32:1e-2:warm,f64:1e-4:cold
// (default: the set below). --reference FILE reads the reference's final positions from
// FILE if it exists, else computes them and writes FILE (a baseline build can then skip
// the slow float64 1e-10 run). Besides the sag, each run's vertex positions are compared
// with the reference's (RMS and largest distance, mm). --phases times the solve's
// operations on each case's final state (implicit_rhs with the block assembly, the CG
// passes, the start and the final residual) and prints µs per step from the counts a
// step makes of each.
#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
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
  std::vector<double> positions;  // xyz of every slot after the run (drape runs)
  std::string phases;             // --phases: the table
};

struct DrapeCase {
  Precision precision;
  double tolerance;
  bool warm;
};

std::string case_name(const DrapeCase& c) {
  char tol[32];
  std::snprintf(tol, sizeof tol, "%g", c.tolerance);
  return std::string("drape cpu ") + to_string(c.precision) + " tol " + tol + (c.warm ? " warm" : " cold");
}

double seconds_of(const std::function<void()>& f, int reps) {
  f();  // warm-up
  const auto t0 = Clock::now();
  for (int k = 0; k < reps; ++k) f();
  return std::chrono::duration<double>(Clock::now() - t0).count() / reps;
}

// The solve's operations on the run's final state, µs a call and a step. Calls a step
// (host/src/integrators/conjugate_gradient.cpp, Stepper::implicit_euler): the right-hand
// side and the blocks once (the block assembly in implicit_rhs, or at the first product or
// preconditioner after it: "rhs + blocks" touches the state so that neither is cached);
// a warm start one product, a combine, a preconditioner, a copy and three dots; per
// iteration the product with p·Ap, the update with r·r, r·z and P⁻¹ r, and the direction
// update (one fewer than the iterations: none after the last); the final true residual a
// product, a combine and a dot; the state copy and update.
std::string time_phases(Backend& b, DeviceVector& state, std::int64_t n, double h, double iterations, bool warm) {
  auto x = b.allocate(n), rhs = b.allocate(n), r = b.allocate(n), z = b.allocate(n), p = b.allocate(n),
       ap = b.allocate(n), u1 = b.allocate(2 * n);
  b.implicit_rhs(state, h, *rhs);
  b.copy(*r, *rhs);
  b.implicit_precondition(state, h, *r, *z);
  b.copy(*p, *z);
  b.copy(*x, *z);
  const int reps = 40;
  const double touch = seconds_of([&] { b.combine(state, state, {0.0}, {&state}); }, reps);
  const double rhs_blocks = seconds_of([&] {
    b.combine(state, state, {0.0}, {&state});
    b.implicit_rhs(state, h, *rhs);
    b.implicit_precondition(state, h, *r, *z);
  }, reps) - touch;
  const double precondition = seconds_of([&] { b.implicit_precondition(state, h, *r, *z); }, reps);
  const double matvec_dot = seconds_of([&] { b.implicit_matvec_dot(state, h, *p, *ap); }, reps);
  const double matvec = seconds_of([&] { b.implicit_matvec(state, h, *x, *ap); }, reps);
  const double advance = seconds_of([&] { b.implicit_cg_advance(state, h, 1e-9, *x, *r, *z, *p, *ap); }, reps);
  const double direction = seconds_of([&] { b.combine(*p, *z, {0.5}, {p.get()}); }, reps);
  const double combine = seconds_of([&] { b.combine(*r, *rhs, {-1.0}, {r.get()}); }, reps);
  const double dot = seconds_of([&] { (void)b.dot(*r, *z); }, reps);
  const double copy_vec = seconds_of([&] { b.copy(*p, *z); }, reps);
  const double update = seconds_of([&] {
    b.copy(*u1, state);
    b.implicit_update(*u1, *x, h);
  }, reps);
  struct Row {
    const char* name;
    double per_call, calls;
  };
  const double w = warm ? 1.0 : 0.0;
  const std::vector<Row> rows = {
      {"rhs + blocks", rhs_blocks, 1},
      {"start: products, preconditioner", matvec + precondition, w},
      {"start: combines, copies, dots", combine + 2 * copy_vec + 3 * dot, 1},
      {"CG: A p and p.Ap", matvec_dot, iterations},
      {"CG: x, r, P^-1 r, r.r, r.z", advance, iterations},
      {"CG: p = z + beta p", direction, std::max(0.0, iterations - 1)},
      {"final |b - A x|", matvec + combine + dot, 1},
      {"state copy + update", update, 1},
  };
  std::string out;
  char line[160];
  double total = 0;
  for (const Row& row : rows) total += row.per_call * row.calls;
  for (const Row& row : rows) {
    std::snprintf(line, sizeof line, "    %-34s %9.1f us/call x %6.1f = %8.1f us/step (%4.1f%%)\n", row.name,
                  1e6 * row.per_call, row.calls, 1e6 * row.per_call * row.calls,
                  100.0 * row.per_call * row.calls / total);
    out += line;
  }
  std::snprintf(line, sizeof line, "    %-34s %48.1f us/step\n", "sum", 1e6 * total);
  out += line;
  return out;
}

// The steps as the pipeline takes them for this scene (no colliders, no contacts): the
// Stepper alone, timed from the first step to the last.
Run run_drape(const DrapeCase& c, bool phases = false) {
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
  for (std::int64_t i = 0; i < layout.capacity; ++i) {
    r.sag = std::min(r.sag, state[std::size_t(i)][1]);
    for (int d = 0; d < 3; ++d) r.positions.push_back(state[std::size_t(i)][d]);
  }
  if (phases)
    r.phases = time_phases(*backend, *u0, layout.capacity, scene.time.dt, r.iterations_per_step, c.warm);
  return r;
}

std::vector<DrapeCase> parse_cases(const std::string& list) {
  std::vector<DrapeCase> cases;
  std::size_t at = 0;
  while (at < list.size()) {
    const std::size_t end = std::min(list.find(',', at), list.size());
    const std::string item = list.substr(at, end - at);
    const std::size_t a = item.find(':'), b = item.rfind(':');
    if (a == std::string::npos || b == a) {
      std::fprintf(stderr, "drape_bullet_compare: bad case '%s' (precision:tolerance:warm|cold)\n", item.c_str());
      std::exit(2);
    }
    const std::string prec = item.substr(0, a), start = item.substr(b + 1);
    cases.push_back({prec == "f64" ? Precision::Float64 : Precision::Float32,
                     std::atof(item.substr(a + 1, b - a - 1).c_str()), start == "warm"});
    at = end + 1;
  }
  return cases;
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
  int repeats = 1;
  std::string case_list = "f32:1e-1:warm,f32:3e-2:warm,f32:1e-2:warm,f32:3e-3:warm,f32:1e-3:warm,f32:1e-4:warm,"
                          "f32:1e-4:cold,f32:1e-8:warm,f64:1e-2:warm,f64:1e-4:warm";
  std::string reference_file;
  bool phases = false, bullet = true;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--cases" && k + 1 < argc) case_list = argv[++k];
    else if (a == "--reference" && k + 1 < argc) reference_file = argv[++k];
    else if (a == "--phases") phases = true;
    else if (a == "--no-bullet") bullet = false;
    else repeats = std::max(1, std::atoi(a.c_str()));
  }
  const Scene scene = bench_scenes::issue16_cloth_scene();
  const double vertex_steps = double(scene.cloths.front().rows * scene.cloths.front().cols) * double(*scene.time.steps);
  Run reference;
  bool have_reference = false;
  if (!reference_file.empty()) {
    std::ifstream in(reference_file);
    double v;
    while (in >> v) reference.positions.push_back(v);
    have_reference = !reference.positions.empty();
    if (have_reference) {
      reference.sag = std::numeric_limits<double>::infinity();
      for (std::size_t i = 1; i < reference.positions.size(); i += 3) reference.sag = std::min(reference.sag, reference.positions[i]);
      std::printf("reference: float64, cg_tolerance 1e-10, cold, read from %s: sag %.6f m\n", reference_file.c_str(),
                  reference.sag);
    }
  }
  if (!have_reference) {
    reference = run_drape({Precision::Float64, 1e-10, false});
    std::printf("reference: float64, cg_tolerance 1e-10, cold: sag %.6f m, %.1f CG iterations a step\n", reference.sag,
                reference.iterations_per_step);
    if (!reference_file.empty()) {
      std::ofstream out(reference_file);
      out.precision(17);
      for (double v : reference.positions) out << v << '\n';
    }
  }
  const std::vector<DrapeCase> cases = parse_cases(case_list);
  std::vector<Run> best(cases.size() + 1);
  for (int rep = 0; rep < repeats; ++rep) {
    for (std::size_t k = 0; k < cases.size(); ++k) {
      Run r = run_drape(cases[k], phases && rep == 0);
      r.name = case_name(cases[k]);
      if (rep == 0 || r.seconds < best[k].seconds) {
        if (rep > 0) r.phases = best[k].phases;
        best[k] = r;
      }
    }
    if (bullet) {
      Run b = run_bullet();
      if (b.seconds < best.back().seconds) best.back() = b;
    }
  }
  const double drop = 1.0 - reference.sag;  // the reference's lowest vertex fell this far from y = 1
  std::printf("%-32s %11s %8s %9s %6s %10s %8s %9s %9s\n", "run", "Mvtx-step/s", "ms/step", "CG it/stp", "fails",
              "sag (m)", "sag err", "rms (mm)", "max (mm)");
  for (const Run& r : best) {
    if (r.name.empty()) continue;
    const bool drape_run = r.name.rfind("drape", 0) == 0;
    double rms = 0, most = 0;
    if (drape_run && r.positions.size() == reference.positions.size()) {
      for (std::size_t i = 0; i < r.positions.size(); i += 3) {
        double d2 = 0;
        for (int d = 0; d < 3; ++d) d2 += std::pow(r.positions[i + d] - reference.positions[i + d], 2);
        rms += d2;
        most = std::max(most, std::sqrt(d2));
      }
      rms = std::sqrt(rms / double(r.positions.size() / 3));
    }
    std::printf("%-32s %11.3f %8.2f %9.1f %6lld %10.6f %7.3f%% %9.3f %9.3f\n", r.name.c_str(),
                vertex_steps / r.seconds / 1e6, 1e3 * r.seconds / double(*scene.time.steps), r.iterations_per_step,
                static_cast<long long>(r.failures), r.sag, drape_run ? 100.0 * (r.sag - reference.sag) / drop : 0.0,
                1e3 * rms, 1e3 * most);
  }
  if (phases)
    for (const Run& r : best)
      if (!r.phases.empty()) std::printf("phases of %s (its final state, first round):\n%s", r.name.c_str(), r.phases.c_str());
  return 0;
}
