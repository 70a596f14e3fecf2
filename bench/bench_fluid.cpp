// SPH fluids (docs/fluids.md): the whole step (Simulation::advance) of
// a dam break, a cube of side ∛n particles (spacing 0.02 m) released at one end of a tank
// twice its width, each model (pbf, dfsph, wcsph); and PBF's density-error tolerance against its cost (the
// speed–accuracy trade of issue 18), at 10^4 particles. The timed steps start 25 steps
// after the release (the column already falling and spreading). Counters: particles,
// iterations a step (PBF's corrections; DFSPH's two solves together; WCSPH: 1), the average density error over the
// timed steps, µs a step per pipeline stage. Threads from OMP_NUM_THREADS. The device
// backends built in (opencl, cuda: the same kernels) get rows of their own beside the
// cpu's, fluid_step/<backend>_<precision>/<pbf|dfsph|wcsph>/<n>, at 10^4 (PBF also 10^5; on cuda every model to 10^6 in float32).
//   drape_bench --benchmark_filter='fluid_'
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "drape/config.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

namespace {

using namespace drape;

std::string dam_break(std::int64_t count, const std::string& model, double max_error) {
  const int side = static_cast<int>(std::lround(std::cbrt(static_cast<double>(count))));
  const double s = 0.02, w = side * s;
  // WCSPH's step from its CFL limit 0.4 s / c at the default c = 10 √(2 g H).
  const double dt = model == "wcsph" ? 0.9 * 0.4 * s / (10.0 * std::sqrt(2.0 * 9.81 * w)) : 0.002;
  return fmt::format(R"({{"time": {{"dt": {}, "steps": 1000000, "output_every": 1000000}},
     "fluids": [{{"block": {{"min": [0, 0, 0], "max": [{}, {}, {}]}}, "spacing": {}}}],
     "fluid": {{"model": "{}", "max_density_error": {}}},
     "planes": [{{"point": [0,0,0], "normal": [0,1,0]}}, {{"point": [0,0,0], "normal": [1,0,0]}},
                {{"point": [{},0,0], "normal": [-1,0,0]}}, {{"point": [0,0,0], "normal": [0,0,1]}},
                {{"point": [0,0,{}], "normal": [0,0,-1]}}]}})",
                     dt, w, w, w, s, model, max_error, 2.0 * w, w);
}

void fluid_step(benchmark::State& st, const std::string& model, double max_error, BackendKind backend,
                Precision precision) {
  try {
    RunOptions o;
    o.backend = backend;
    o.precision = precision;
    Simulation sim(parse_scene(dam_break(st.range(0), model, max_error)), o);
    for (int k = 0; k < 25; ++k) sim.advance();
    sim.stats();  // iterations, errors and stage times counted from here on
    for (auto _ : st) sim.advance();
    const SimulationStats stats = sim.stats();
    const double steps = static_cast<double>(std::max<benchmark::IterationCount>(1, st.iterations()));
    st.counters["particles"] = static_cast<double>(stats.particles);
    st.counters["iterations/step"] = static_cast<double>(stats.pressure_iterations) / steps;
    st.counters["density_error"] = stats.density_error_average;
    for (const auto& [name, seconds] : stats.stage_seconds) {
      std::string counter = "us_" + name;
      std::replace(counter.begin(), counter.end(), ' ', '_');
      st.counters[counter] = 1e6 * seconds / steps;
    }
    st.counters["particle_steps/s"] =
        benchmark::Counter(static_cast<double>(stats.particles) * steps, benchmark::Counter::kIsRate);
    st.SetLabel(sim.device());
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
  }
}

void register_step(const std::string& model, BackendKind backend, Precision precision,
                   std::initializer_list<std::int64_t> counts) {
  const std::string label =
      "fluid_step/" + std::string(to_string(backend)) + "_" + std::string(to_string(precision)) + "/" + model;
  for (std::int64_t n : counts)
    benchmark::RegisterBenchmark(label.c_str(), [=](benchmark::State& st) { fluid_step(st, model, 1e-3, backend, precision); })
        ->Arg(n)
        ->Iterations(n > 10000 ? 5 : 20)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
}

int register_all() {
  for (const char* model : {"pbf", "dfsph", "wcsph"}) register_step(model, BackendKind::Cpu, Precision::Float64, {1000, 10000});
  register_step("pbf", BackendKind::Cpu, Precision::Float64, {100000});
  std::vector<BackendKind> devices;
#if DRAPE_BUILT_WITH_OPENCL
  devices.push_back(BackendKind::OpenCL);
#endif
#if DRAPE_BUILT_WITH_CUDA
  devices.push_back(BackendKind::Cuda);
#endif
  for (BackendKind d : devices)
    for (Precision p : {Precision::Float32, Precision::Float64}) {
      register_step("pbf", d, p, {10000, 100000});
      register_step("dfsph", d, p, {10000});
      register_step("wcsph", d, p, {10000});
    }
#if DRAPE_BUILT_WITH_CUDA
  // A GPU's sizes (issue 18: 10^4 to 10^6), float32, every model.
  for (const char* model : {"pbf", "dfsph", "wcsph"})
    register_step(model, BackendKind::Cuda, Precision::Float32, std::string(model) == "pbf" ? std::initializer_list<std::int64_t>{1000000}
                                                                                              : std::initializer_list<std::int64_t>{100000, 1000000});
#endif
  for (double tolerance : {1e-2, 1e-3, 1e-4}) {
    const std::string label = fmt::format("fluid_tolerance/cpu_float64/pbf_{:g}", tolerance);
    benchmark::RegisterBenchmark(label.c_str(), [tolerance](benchmark::State& st) {
      fluid_step(st, "pbf", tolerance, BackendKind::Cpu, Precision::Float64);
    })
        ->Arg(10000)
        ->Iterations(20)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  return 0;
}

const int registered = register_all();

}  // namespace
