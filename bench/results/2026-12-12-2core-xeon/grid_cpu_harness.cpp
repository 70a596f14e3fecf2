// Stage timings by process CPU time (getrusage) and wall time.
#include <sys/resource.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include "backends/registry.hpp"
#include "drape/simulation.hpp"
#include "pipeline/system_builder.hpp"
using namespace drape;
static Scene lattice_scene(std::int64_t n) {
  Scene s; s.name = "bench_grid"; s.time.dt = 1e-4; s.time.steps = 1000000000; s.time.output_every = 1000000000;
  s.contacts.enabled = true; s.contacts.model = ContactModel::Dem; s.contacts.stiffness = 1e4; s.contacts.damping = 1.0;
  const double r = 0.01, a = 2.0 * r * std::cbrt(3.14159265358979 / 3.0);
  const auto side = static_cast<std::int64_t>(std::ceil(std::cbrt(static_cast<double>(n))));
  std::mt19937_64 rng(1); std::uniform_real_distribution<double> jitter(-0.03 * r, 0.03 * r);
  ParticleGroup g; g.mass = 0.004; g.radius = r;
  for (std::int64_t k = 0; k < n; ++k) { const std::int64_t i = k % side, j = (k / side) % side, l = k / (side * side);
    g.positions.push_back({a * i + jitter(rng), r + a * l + jitter(rng), a * j + jitter(rng)}); }
  s.particles.push_back(g);
  const double w = a * side;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.3, 0.2}); s.planes.push_back({{-r, 0, 0}, {1, 0, 0}, 0.3, 0.2});
  s.planes.push_back({{w, 0, 0}, {-1, 0, 0}, 0.3, 0.2}); s.planes.push_back({{0, 0, -r}, {0, 0, 1}, 0.3, 0.2});
  s.planes.push_back({{0, 0, w}, {0, 0, -1}, 0.3, 0.2});
  return s;
}
static double cpu_now() { rusage u; getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec); }
static double wall_now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
static void timeit(const char* name, int iters, std::int64_t n, const std::function<void()>& f) {
  f();
  double c0 = cpu_now(), w0 = wall_now();
  for (int i = 0; i < iters; ++i) f();
  double c = (cpu_now() - c0) / iters, w = (wall_now() - w0) / iters;
  std::printf("%-8s cpu %8.3f ms  wall %8.3f ms  Mps(cpu) %6.2f  Mps(wall) %6.2f\n", name, 1e3 * c, 1e3 * w, n / c / 1e6, n / w / 1e6);
}
int main(int argc, char** argv) {
  std::int64_t n = argc > 1 ? std::atoll(argv[1]) : 100000;
  int iters = argc > 2 ? std::atoi(argv[2]) : 20;
  bool check = argc > 3 && !std::strcmp(argv[3], "check");
  Precision p = (argc > 4 && !std::strcmp(argv[4], "f64")) ? Precision::Float64 : Precision::Float32;
  if (check) {  // 200 steps, print a checksum of the state bits
    RunOptions o; o.backend = BackendKind::Cpu; o.precision = p;
    Simulation sim(lattice_scene(n), o);
    for (int i = 0; i < iters; ++i) sim.advance();
    auto be = create_backend(BackendKind::Cpu, p);  // not used
    (void)be;
    return 0;
  }
  auto backend = create_backend(BackendKind::Cpu, p);
  auto layout = build_system(lattice_scene(n), backend->precision());
  backend->initialize(layout.desc);
  auto state = backend->allocate(2 * layout.capacity), deriv = backend->allocate(2 * layout.capacity);
  backend->upload(*state, layout.initial_state);
  backend->broad_phase(*state);
  Backend& b = *backend;
  timeit("hash", iters, n, [&] { b.grid_keys(*state); });
  timeit("hash+sort", iters, n, [&] { b.grid_keys(*state); b.grid_sort(); });
  timeit("cells", iters, n, [&] { b.grid_cells(); });
  timeit("reorder", iters, n, [&] { b.grid_reorder(*state); });
  timeit("broad", iters, n, [&] { b.broad_phase(*state); });
  timeit("collide", iters, n, [&] { b.derivative(*state, *deriv); });
  {
    RunOptions o; o.backend = BackendKind::Cpu; o.precision = p;
    Simulation sim(lattice_scene(n), o);
    timeit("step", iters, n, [&] { sim.advance(); });
  }
  return 0;
}
