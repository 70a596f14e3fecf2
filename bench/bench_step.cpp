// Google Benchmark: one whole step per integrator, backend and precision, at 10^3 .. 10^6
// particles of a spring network (cloth vertices: the step every scheme pays the most
// for). Names are step/<backend>/<precision>/<integrator>/<particles>, so
//   drape_bench --benchmark_filter='/1000$'
// runs only the 10^3 size (the CI smoke test; no timing is a pass/fail condition).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bench/common.hpp"
#include "bench/scenes.hpp"

namespace {

using namespace drape;

void step_benchmark(benchmark::State& state, BackendKind backend, Precision precision, Integrator integrator,
                    std::int64_t particles) {
  Scene s = bench::spring_network(particles, integrator);
  s.time.dt = 1e-4;
  s.time.steps = drape::kMaxSteps;  // never done (the most validate accepts)
  s.time.output_every = s.time.steps.value();
  RunOptions o;
  o.backend = backend;
  o.precision = precision;
  Simulation sim(s, o);
  sim.advance();  // first-launch costs out of the measurement
  for (auto _ : state) sim.advance();
  state.SetItemsProcessed(state.iterations() * s.declared_particle_count());  // particle-steps
  state.SetLabel(sim.device());
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::vector<std::string> skipped;
  const std::vector<Integrator> integrators = {Integrator::ExplicitEuler, Integrator::SymplecticEuler, Integrator::Verlet,
                                               Integrator::Rk4,           Integrator::Dopri5,          Integrator::CashKarp,
                                               Integrator::ImplicitEuler};
  for (const auto& b : bench::usable_backends({}, skipped))
    for (Precision p : {Precision::Float64, Precision::Float32})
      for (Integrator i : integrators)
        for (std::int64_t n : {1'000, 10'000, 100'000, 1'000'000}) {
          const std::string name = "step/" + b.name + "/" + to_string(p) + "/" + to_string(i) + "/" + std::to_string(n);
          benchmark::RegisterBenchmark(name.c_str(), step_benchmark, b.kind, p, i, n)->Unit(benchmark::kMicrosecond);
        }
  for (const auto& s : skipped) fprintf(stderr, "drape_bench: skipping %s\n", s.c_str());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
