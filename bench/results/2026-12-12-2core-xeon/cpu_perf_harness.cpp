// Timings for cpu_perf_targets.md: issue 3's DEM step at 10^5 spheres and issue 4's cloth
// substep, by process CPU time (getrusage, all threads) and wall time, best of `reps`
// repetitions of `iters` calls. Built against libdrape (see cpu_perf_targets.md), so the
// same binary times the library before and after a change (LD_LIBRARY_PATH).
//   cpu_perf_harness dem   N iters reps f32|f64     stages of the lattice DEM step
//   cpu_perf_harness cloth SIDE iters reps f32|f64  gather, substep, CG iteration, steps
//   cpu_perf_harness hash  dem|cloth N steps f32|f64  FNV-1a hash of the state after
//                                                   `steps` Simulation::advance calls
// Environment: HARNESS_BROAD_PHASE=grid runs the DEM lattice on the bounded grid.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>

#include "backends/registry.hpp"
#include "drape/simulation.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"
#include "bench/bench_scenes.hpp"

using namespace drape;

// The benchmarks' scenes (bench/bench_scenes.hpp), so these numbers are about the same
// systems as drape_bench's. HARNESS_BROAD_PHASE=grid: the bounded grid instead of the
// default hashed grid.
static Scene lattice_scene(std::int64_t n) {
  const char* bp = std::getenv("HARNESS_BROAD_PHASE");
  return bench_scenes::lattice_scene(n, bp && std::strcmp(bp, "grid") == 0 ? BroadPhase::Grid : BroadPhase::HashedGrid);
}
using bench_scenes::cloth_scene;

static double cpu_now() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
static double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

static int g_iters = 10, g_reps = 3;
static void timeit(const char* name, std::int64_t items, const std::function<void()>& f) {
  f();
  double best_c = 1e30, best_w = 1e30;
  for (int r = 0; r < g_reps; ++r) {
    const double c0 = cpu_now(), w0 = wall_now();
    for (int i = 0; i < g_iters; ++i) f();
    best_c = std::min(best_c, (cpu_now() - c0) / g_iters);
    best_w = std::min(best_w, (wall_now() - w0) / g_iters);
  }
  std::printf("%-14s cpu %9.3f ms  wall %9.3f ms  M/s(cpu) %7.2f  M/s(wall) %7.2f\n", name, 1e3 * best_c,
              1e3 * best_w, items / best_c / 1e6, items / best_w / 1e6);
  std::fflush(stdout);
}

static std::uint64_t fnv(const ParticleSnapshot& snap) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  };
  mix(snap.ids.data(), snap.ids.size() * sizeof(std::int64_t));
  mix(snap.positions.data(), snap.positions.size() * sizeof(Vec3));
  mix(snap.velocities.data(), snap.velocities.size() * sizeof(Vec3));
  return h;
}

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: see the file's head\n");
    return 2;
  }
  const std::string mode = argv[1];
  const Precision p = std::strcmp(argv[argc - 1], "f64") == 0 ? Precision::Float64 : Precision::Float32;
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.precision = p;
  if (mode == "hash") {
    const bool dem = std::strcmp(argv[2], "dem") == 0;
    const std::int64_t n = std::atoll(argv[3]);
    const int steps = std::atoi(argv[4]);
    for (Integrator integ : {Integrator::SymplecticEuler, Integrator::ImplicitEuler, Integrator::Verlet}) {
      if (dem && integ != Integrator::SymplecticEuler) continue;
      Simulation sim(dem ? lattice_scene(n) : cloth_scene(n, integ), o);
      for (int i = 0; i < steps; ++i) sim.advance();
      std::printf("%s %s %lld integrator %d: %016llx\n", argv[2], argv[argc - 1], (long long)n, int(integ),
                  (unsigned long long)fnv(sim.particles()));
    }
    return 0;
  }
  const std::int64_t n = std::atoll(argv[2]);
  g_iters = std::atoi(argv[3]);
  g_reps = std::atoi(argv[4]);
  auto backend = create_backend(BackendKind::Cpu, p);
  Backend& b = *backend;
  if (mode == "dem") {
    auto layout = build_system(lattice_scene(n), b.precision());
    b.initialize(layout.desc);
    auto state = b.allocate(2 * layout.capacity), deriv = b.allocate(2 * layout.capacity);
    b.upload(*state, layout.initial_state);
    b.broad_phase(*state);
    timeit("broad(4 ops)", n, [&] { b.broad_phase(*state); });
    timeit("derivative", n, [&] { b.derivative(*state, *deriv); });
    timeit("copy", n, [&] { b.copy(*deriv, *state); });
    timeit("kick_drift", n, [&] { b.kick_drift(*deriv, *state, 0.0, 0.0); });
    timeit("collide", n, [&] { b.collide(*state, *deriv, 1e-4); });
    timeit("find_unstable", n, [&] { b.find_unstable(*state, {0, 0, 0}, 1e9); });
    Simulation sim(lattice_scene(n), o);
    timeit("step(advance)", n, [&] { sim.advance(); });
    return 0;
  }
  // cloth
  const std::int64_t side = n, verts = side * side;
  Scene scene = cloth_scene(side, Integrator::SymplecticEuler);
  const ClothSurfaces surfaces = expand_cloths(scene);  // the cloth's vertices and springs
  auto layout = build_system(scene, b.precision());
  b.initialize(layout.desc);
  const std::int64_t cap = layout.capacity;
  auto state = b.allocate(2 * cap), deriv = b.allocate(2 * cap);
  auto pa = b.allocate(cap), pb = b.allocate(cap), pc = b.allocate(cap);
  std::vector<Real4> x = layout.initial_state;
  for (std::int64_t i = 0; i < cap; ++i) x[static_cast<std::size_t>(i)][1] += 1e-3 * double(i % 7);
  b.upload(*state, x);
  std::vector<Real4> ones(static_cast<std::size_t>(cap), Real4{1, 0.5, 0.25, 0});
  b.upload(*pa, ones);
  b.upload(*pb, ones);
  timeit("gather", verts, [&] { b.derivative(*state, *deriv); });
  timeit("substep", verts, [&] {
    b.derivative(*state, *deriv);
    b.kick_drift(*state, *deriv, 2e-5, 2e-5);
  });
  const double h = 1.0 / 240;
  timeit("matvec", verts, [&] { b.implicit_matvec(*state, h, *pa, *pc); });
  timeit("precondition", verts, [&] { b.implicit_precondition(*state, h, *pb, *pc); });
  timeit("cg_iteration", verts, [&] {
    b.implicit_matvec(*state, h, *pa, *pc);
    (void)b.dot(*pa, *pc);
    b.combine(*pb, *pb, {1e-9}, {pa.get()});
    b.combine(*pb, *pb, {-1e-9}, {pc.get()});
    b.implicit_precondition(*state, h, *pb, *pc);
    (void)b.dot(*pb, *pc);
    b.combine(*pa, *pc, {1e-3}, {pa.get()});
  });
  {
    Simulation sim(cloth_scene(side, Integrator::SymplecticEuler), o);
    timeit("explicit_step", verts, [&] { sim.advance(); });
  }
  return 0;
}
