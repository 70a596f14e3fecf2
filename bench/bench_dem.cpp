// DEM spheres on the cpu backend: the whole step (Simulation::advance) on the lattice that
// bench/lammps/run_lattice.py compares with LAMMPS (bench_scenes.hpp: dem_lattice_scene),
// at 22³ and 47³ spheres, both precisions; threads from OMP_NUM_THREADS. Counters:
// rebuilds per 1000 steps and µs a step per pipeline stage. The steps time the settling
// lattice from its release on, as the LAMMPS comparison does.
//   drape_bench --benchmark_filter='dem_lattice/'
#include <benchmark/benchmark.h>

#include <algorithm>
#include <string>

#include "bench/bench_scenes.hpp"
#include "drape/simulation.hpp"

namespace {

using namespace drape;

void dem_lattice(benchmark::State& st, Precision p) {
  const std::int64_t side = st.range(0);
  try {
    RunOptions o;
    o.backend = BackendKind::Cpu;
    o.precision = p;
    Simulation sim(bench_scenes::dem_lattice_scene(side), o);
    sim.advance();
    sim.stats();  // rebuilds and stage times counted from here on
    for (auto _ : st) sim.advance();
    const SimulationStats stats = sim.stats();
    const double steps = static_cast<double>(std::max<benchmark::IterationCount>(1, st.iterations()));
    st.counters["rebuilds/1000steps"] = 1000.0 * static_cast<double>(stats.broad_phase_builds) / steps;
    for (const auto& [name, seconds] : stats.stage_seconds) {
      std::string counter = "us_" + name;
      std::replace(counter.begin(), counter.end(), ' ', '_');
      st.counters[counter] = 1e6 * seconds / steps;
    }
    st.counters["spheres/s"] = benchmark::Counter(static_cast<double>(side * side * side) * steps,
                                                  benchmark::Counter::kIsRate);
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
  }
}

int register_all() {
  for (Precision p : {Precision::Float64, Precision::Float32}) {
    const std::string label = std::string("dem_lattice/cpu_") + to_string(p);
    benchmark::RegisterBenchmark(label.c_str(), [p](benchmark::State& st) { dem_lattice(st, p); })
        ->Arg(22)
        ->Arg(47)
        ->Iterations(1000)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
  }
  return 0;
}

const int registered = register_all();

}  // namespace
