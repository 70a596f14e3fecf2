// Issue 16 part 3: XPBD beside implicit Euler on issue 16's cloth (bench/bench_scenes.hpp
// issue16_cloth_scene: 100 × 100, 1 kg, k = 2000 structural + shear, bend 200, two corner
// pins, dt = 1/600 s, 300 steps), cpu backend. Prints the wall time of each run and its
// sag (lowest vertex y at the end) against a converged float64 reference (implicit
// Euler, cg_tolerance 1e-10), and the machine's load average, since timings on a shared
// machine mean little without it.
//
//   drape_xpbd_compare [repeats]   (the fastest of each is shown)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "bench/bench_scenes.hpp"
#include "drape/simulation.hpp"

namespace {

using namespace drape;

struct Case {
  std::string name;
  Integrator integrator;
  Precision precision;
  double cg_tolerance = 1e-4;
  std::int64_t iterations = 10, substeps = 1;
};

struct Result {
  double seconds = std::numeric_limits<double>::infinity();
  double sag = 0.0;
};

Result run(const Case& c) {
  Scene s = bench_scenes::issue16_cloth_scene(c.cg_tolerance);
  s.time.integrator = c.integrator;
  s.time.xpbd_iterations = c.iterations;
  s.time.xpbd_substeps = c.substeps;
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.precision = c.precision;
  Simulation sim(s, o);
  const auto t0 = std::chrono::steady_clock::now();
  while (!sim.done()) sim.advance();
  Result r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.sag = std::numeric_limits<double>::infinity();
  for (const Vec3& x : sim.particles().positions) r.sag = std::min(r.sag, x[1]);
  return r;
}

double load_average() {
  double load = -1;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1;
    std::fclose(f);
  }
  return load;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 1;
  const Result reference = run({"reference", Integrator::ImplicitEuler, Precision::Float64, 1e-10});
  std::printf("reference: implicit Euler, float64, cg_tolerance 1e-10: sag %.6f m (load average %.2f)\n",
              reference.sag, load_average());
  std::vector<Case> cases;
  for (Precision p : {Precision::Float32, Precision::Float64}) {
    cases.push_back({"implicit_euler tol 1e-4", Integrator::ImplicitEuler, p, 1e-4});
    for (std::int64_t it : {10, 40, 160}) cases.push_back({"xpbd " + std::to_string(it) + " sweeps", Integrator::Xpbd, p, 1e-4, it});
    cases.push_back({"xpbd 10 sweeps x 4 substeps", Integrator::Xpbd, p, 1e-4, 10, 4});
  }
  std::vector<Result> best(cases.size());
  for (int rep = 0; rep < repeats; ++rep)
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const Result r = run(cases[k]);
      if (r.seconds < best[k].seconds) best[k] = r;
    }
  const double drop = 1.0 - reference.sag;  // how far the reference's lowest vertex fell
  std::printf("%-30s %-8s %10s %12s %10s\n", "run", "precision", "wall (s)", "sag (m)", "sag err");
  for (std::size_t k = 0; k < cases.size(); ++k)
    std::printf("%-30s %-8s %10.3f %12.6f %9.2f%%\n", cases[k].name.c_str(), to_string(cases[k].precision),
                best[k].seconds, best[k].sag, 100.0 * (best[k].sag - reference.sag) / drop);
  std::printf("load average at the end: %.2f\n", load_average());
  return 0;
}
