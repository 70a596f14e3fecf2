// Google Benchmark: cloth (issue 4) at 10^3 .. 10^6 vertices (square grids 32², 100²,
// 316², 1000²; structural + shear + bend springs: 12 per interior vertex, 2 corner pins),
// per backend and precision:
//   cloth/gather/...         one force evaluation (Backend::derivative: the per-vertex
//                            spring gather)
//   cloth/substep/...        one explicit substep on the device, as the stepper runs it:
//                            Backend::symplectic_euler_step (one fused pass on opencl and
//                            cuda), the target's "vertex-substep"
//   cloth/cg_iteration/...   one CG iteration's device work, as conjugate_gradient.cpp
//                            runs it: implicit_matvec_dot, implicit_cg_advance (x, r, the
//                            kept preconditioner, r·r, r·z) and the combine for p
//   cloth/cg_loop/...        8 iterations of Backend's CG loop (cg_iterate + cg_outcome), as
//                            conjugate_gradient.cpp runs a solve: on cuda and opencl the
//                            scalars stay on the device and the host waits once per 8;
//                            counter seconds_per_cg_iteration (tolerance 0: it never stops)
//   cloth/substep_composed/..., cloth/cg_iteration_composed/...  (opencl, cuda) the same
//                            through Backend's composed defaults (derivative, copy,
//                            kick_drift; matvec, 3 dots, 3 combines, precondition): the
//                            fused passes' gain, side by side in one run
//   cloth/explicit_step/...  Simulation::advance, symplectic Euler (includes the
//                            instability check)
//   cloth/implicit_step/...  Simulation::advance, implicit Euler (CG to 1e-6)
// items/s are vertex-(sub)steps (or vertex-CG-iterations) per second. Names end in the
// vertex count (then /real_time: wall clock, as the backends run threads), so
// --benchmark_filter='cloth/.*/1024/' runs the smallest size only (CI).
// Registered at static initialisation beside bench_step.cpp's main(); a backend not
// usable here reports the reason as an error row.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backends/registry.hpp"
#include "drape/config.hpp"
#include "drape/simulation.hpp"
#include "integrators/conjugate_gradient.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"
#include "bench/bench_scenes.hpp"

namespace {

using namespace drape;

using bench_scenes::cloth_scene;

struct DeviceCloth {
  std::unique_ptr<Backend> backend;
  SystemLayout layout;
  std::unique_ptr<DeviceVector> state, next, deriv, a, b, c, d, e;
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
  out.next = out.backend->allocate(2 * n);
  out.deriv = out.backend->allocate(2 * n);
  out.a = out.backend->allocate(n);
  out.b = out.backend->allocate(n);
  out.c = out.backend->allocate(n);
  out.d = out.backend->allocate(n);
  out.e = out.backend->allocate(n);
  std::vector<Real4> x = out.layout.initial_state;
  for (std::int64_t i = 0; i < n; ++i) x[static_cast<std::size_t>(i)][1] += 1e-3 * double(i % 7);  // strained
  out.backend->upload(*out.state, x);
  std::vector<Real4> ones(static_cast<std::size_t>(n), Real4{1, 0.5, 0.25, 0});
  out.backend->upload(*out.a, ones);
  out.backend->upload(*out.b, ones);
  out.backend->upload(*out.e, ones);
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

// composed: through Backend's default (the single ops) instead of the backend's override.
void substep(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side, bool composed) {
  DeviceCloth d;
  if (!make_device_cloth(st, kind, p, side, d)) return;
  const double h = 2e-5;
  Backend& b = *d.backend;
  b.symplectic_euler_step(*d.state, *d.next, *d.deriv, h);  // warm-up: opencl builds kernels on first use
  b.Backend::symplectic_euler_step(*d.state, *d.next, *d.deriv, h);
  b.synchronize();
  for (auto _ : st) {
    if (composed)
      b.Backend::symplectic_euler_step(*d.state, *d.next, *d.deriv, h);
    else
      b.symplectic_euler_step(*d.state, *d.next, *d.deriv, h);
    std::swap(d.state, d.next);
    b.synchronize();
  }
  st.SetItemsProcessed(st.iterations() * side * side);
  st.SetLabel(b.device());
}

void cg_iteration(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side, bool composed) {
  DeviceCloth d;
  if (!make_device_cloth(st, kind, p, side, d)) return;
  const double h = 1.0 / 240;
  Backend& b = *d.backend;
  DeviceVector &pv = *d.a, &ap = *d.c, &x = *d.b, &z = *d.d, &r = *d.e;
  double sink = b.implicit_matvec_dot(*d.state, h, pv, ap);  // warm-up: kernels built, blocks kept
  b.Backend::implicit_matvec_dot(*d.state, h, pv, ap);
  b.implicit_cg_advance(*d.state, h, 0.0, x, r, z, pv, ap);
  b.Backend::implicit_cg_advance(*d.state, h, 0.0, x, r, z, pv, ap);
  for (auto _ : st) {
    const double pap = composed ? b.Backend::implicit_matvec_dot(*d.state, h, pv, ap)  // A p, p·Ap
                                : b.implicit_matvec_dot(*d.state, h, pv, ap);
    const std::array<double, 2> sums =  // x += α p, r −= α Ap, z = P⁻¹ r, r·r, r·z
        composed ? b.Backend::implicit_cg_advance(*d.state, h, 1e-9, x, r, z, pv, ap)
                 : b.implicit_cg_advance(*d.state, h, 1e-9, x, r, z, pv, ap);
    b.combine(pv, z, {1e-3}, {&pv});  // p = z + β p
    b.synchronize();
    sink += pap + sums[0] + sums[1];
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

void cg_loop(benchmark::State& st, BackendKind kind, Precision p, std::int64_t side) {
  constexpr std::int64_t kBatch = kConjugateGradientIterationsPerWait;
  DeviceCloth d;
  if (!make_device_cloth(st, kind, p, side, d)) return;
  const double h = 1.0 / 240;
  Backend& b = *d.backend;
  DeviceVector &x = *d.b, &r = *d.c, &z = *d.d, &pv = *d.e;
  const auto ap = b.allocate(d.layout.capacity);
  const ConjugateGradientWorkspace ws{&x, d.a.get(), &r, &z, &pv, ap.get()};
  auto restart = [&] {  // a solve's start, with tolerance 0: the loop never converges
    b.cg_start(start_conjugate_gradient(b, *d.state, h, 0.0, std::numeric_limits<std::int64_t>::max(), ws));
  };
  restart();
  b.cg_iterate(*d.state, h, x, r, z, pv, *ap, kBatch);  // warm-up: kernels built, blocks kept
  b.cg_outcome();
  std::int64_t restarts = 0;
  for (auto _ : st) {
    b.cg_iterate(*d.state, h, x, r, z, pv, *ap, kBatch);
    if (b.cg_outcome().stop != CgStop::Running) {  // a breakdown in rounding: start again, untimed
      st.PauseTiming();
      restart();
      ++restarts;
      st.ResumeTiming();
    }
  }
  st.SetItemsProcessed(st.iterations() * kBatch * side * side);
  st.counters["seconds_per_cg_iteration"] = benchmark::Counter(
      static_cast<double>(kBatch * st.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  st.counters["restarts"] = static_cast<double>(restarts);
  st.SetLabel(b.device());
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
          for (const bool composed : {false, true}) {
            if (composed && kind == BackendKind::Cpu) continue;  // the cpu backend has only the composed ops
            const std::string suffix = composed ? "_composed" : "";
            benchmark::RegisterBenchmark(("cloth/substep" + suffix + tail).c_str(), substep, kind, p, side, composed)
                ->Unit(benchmark::kMicrosecond)->UseRealTime();
            benchmark::RegisterBenchmark(("cloth/cg_iteration" + suffix + tail).c_str(), cg_iteration, kind, p, side,
                                         composed)
                ->Unit(benchmark::kMicrosecond)->UseRealTime();
          }
          benchmark::RegisterBenchmark(("cloth/cg_loop" + tail).c_str(), cg_loop, kind, p, side)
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
