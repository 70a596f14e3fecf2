// Google Benchmark: cloth (issue 4) at 10^3 .. 10^6 vertices (square grids 32², 100²,
// 316², 1000²; structural + shear + bend springs: 12 per interior vertex, 2 corner pins),
// per backend and precision:
//   cloth/gather/...         one force evaluation (Backend::derivative: the per-vertex
//                            spring gather)
//   cloth/substep/...        one explicit substep on the device: derivative + kick_drift
//                            (symplectic Euler), the target's "vertex-substep"
//   cloth/cg_iteration/...   one CG iteration's device work: implicit_matvec,
//                            implicit_precondition, 2 dots, 3 combines
//   cloth/explicit_step/...  Simulation::advance, symplectic Euler (includes the
//                            instability check)
//   cloth/implicit_step/...  Simulation::advance, implicit Euler (CG to 1e-6)
// items/s are vertex-(sub)steps (or vertex-CG-iterations) per second. Names end in the
// vertex count (then /real_time: wall clock, as the backends run threads), so
// --benchmark_filter='cloth/.*/1024/' runs the smallest size only (CI).
// Registered at static initialisation beside bench_step.cpp's main(); a backend not
// usable here reports the reason as an error row.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "backends/registry.hpp"
#include "drape/config.hpp"
#include "drape/simulation.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"
#include "bench/bench_scenes.hpp"

namespace {

using namespace drape;

using bench_scenes::cloth_scene;

struct DeviceCloth {
  std::unique_ptr<Backend> backend;
  SystemLayout layout;
  std::unique_ptr<DeviceVector> state, deriv, a, b, c;
};

// The cloth's system on a bare backend, for the operator-level benchmarks.
bool make_device_cloth(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side, DeviceCloth& out) {
  try {
    Scene s = cloth_scene(side, Integrator::SymplecticEuler);
    const ClothSurfaces surf = expand_cloths(s);
    out.layout = build_system(s, p);
    out.backend = create_backend(kind, p);
    out.backend->initialize(out.layout.desc);
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
    return false;
  }
  const std::int64_t n = out.layout.capacity;
  out.state = out.backend->allocate(2 * n);
  out.deriv = out.backend->allocate(2 * n);
  out.a = out.backend->allocate(n);
  out.b = out.backend->allocate(n);
  out.c = out.backend->allocate(n);
  std::vector<Real4> x = out.layout.initial_state;
  for (std::int64_t i = 0; i < n; ++i) x[static_cast<std::size_t>(i)][1] += 1e-3 * double(i % 7);  // strained
  out.backend->upload(*out.state, x);
  std::vector<Real4> ones(static_cast<std::size_t>(n), Real4{1, 0.5, 0.25, 0});
  out.backend->upload(*out.a, ones);
  out.backend->upload(*out.b, ones);
  return true;
}

void gather(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side) {
  DeviceCloth d;
  if (!make_device_cloth(st, kind, p, side, d)) return;
  d.backend->derivative(*d.state, *d.deriv);
  d.backend->synchronize();
  for (auto _ : st) {
    d.backend->derivative(*d.state, *d.deriv);
    d.backend->synchronize();
  }
  st.SetItemsProcessed(st.iterations() * side * side);
  st.SetLabel(d.backend->device());
}

void substep(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side) {
  DeviceCloth d;
  if (!make_device_cloth(st, kind, p, side, d)) return;
  const double h = 2e-5;
  for (auto _ : st) {
    d.backend->derivative(*d.state, *d.deriv);
    d.backend->kick_drift(*d.state, *d.deriv, h, h);
    d.backend->synchronize();
  }
  st.SetItemsProcessed(st.iterations() * side * side);
  st.SetLabel(d.backend->device());
}

void cg_iteration(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side) {
  DeviceCloth d;
  if (!make_device_cloth(st, kind, p, side, d)) return;
  const double h = 1.0 / 240;
  Backend& b = *d.backend;
  double sink = 0;
  for (auto _ : st) {
    b.implicit_matvec(*d.state, h, *d.a, *d.c);      // A p
    sink += b.dot(*d.a, *d.c);                       // p·Ap
    b.combine(*d.b, *d.b, {1e-9}, {d.a.get()});      // x += α p
    b.combine(*d.b, *d.b, {-1e-9}, {d.c.get()});     // r −= α Ap
    b.implicit_precondition(*d.state, h, *d.b, *d.c);  // z = P⁻¹ r
    sink += b.dot(*d.b, *d.c);                       // r·z
    b.combine(*d.a, *d.c, {1e-3}, {d.a.get()});      // p = z + β p
    b.synchronize();
  }
  benchmark::DoNotOptimize(sink);
  st.SetItemsProcessed(st.iterations() * side * side);
  st.SetLabel(b.device());
}

void whole_step(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side, Integrator integrator) {
  std::unique_ptr<Simulation> sim;
  try {
    RunOptions o;
    o.backend = kind;
    o.precision = p;
    sim = std::make_unique<Simulation>(cloth_scene(side, integrator), o);
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
    return;
  }
  sim->advance();
  for (auto _ : st) sim->advance();
  const SimulationStats s = sim->stats();
  if (integrator == Integrator::ImplicitEuler && st.iterations() > 0)
    st.counters["cg_iterations_per_step"] = double(s.cg_iterations) / double(st.iterations() + 1);
  st.SetItemsProcessed(st.iterations() * side * side);
  st.SetLabel(sim->device());
}

struct Registration {
  Registration() {
    std::vector<std::pair<std::string, BackendKind>> backends = {{"cpu", BackendKind::Cpu}};
#if DRAPE_BUILT_WITH_OPENCL
    backends.emplace_back("opencl", BackendKind::OpenCL);
#endif
#if DRAPE_BUILT_WITH_CUDA
    backends.emplace_back("cuda", BackendKind::Cuda);
#endif
    for (const auto& [name, kind] : backends)
      for (Precision p : {Precision::Float32, Precision::Float64})
        for (std::int64_t side : {32, 100, 316, 1000}) {
          const std::string tail = "/" + name + "/" + to_string(p) + "/" + std::to_string(side * side);
          benchmark::RegisterBenchmark(("cloth/gather" + tail).c_str(), gather, kind, p, side)
              ->Unit(benchmark::kMicrosecond)->UseRealTime();
          benchmark::RegisterBenchmark(("cloth/substep" + tail).c_str(), substep, kind, p, side)
              ->Unit(benchmark::kMicrosecond)->UseRealTime();
          benchmark::RegisterBenchmark(("cloth/cg_iteration" + tail).c_str(), cg_iteration, kind, p, side)
              ->Unit(benchmark::kMicrosecond)->UseRealTime();
          benchmark::RegisterBenchmark(("cloth/explicit_step" + tail).c_str(), whole_step, kind, p, side,
                                       Integrator::SymplecticEuler)
              ->Unit(benchmark::kMicrosecond)->UseRealTime();
          benchmark::RegisterBenchmark(("cloth/implicit_step" + tail).c_str(), whole_step, kind, p, side,
                                       Integrator::ImplicitEuler)
              ->Unit(benchmark::kMillisecond)->UseRealTime();
        }
  }
};
const Registration registration;

}  // namespace
