// Broad phase and contacts (issue 3), per backend × precision, at 10^3 .. 10^6 spheres:
// hash (cell keys), sort, cell ranges, reorder, collide (one DEM force evaluation over
// the grid), and the whole step (Simulation::advance: integrate + broad phase, DEM,
// symplectic Euler), also with a skin of a fifth of a radius (step_skin: the grid rebuilt
// only when a particle may have moved half of it; its counter builds/step says how often
// that was), and step_skin_scan, the same with contacts.neighbour_list false (the device
// backends then scan the 27 cells in every step instead of reading the neighbour list
// kept between builds). Reports particles per second. grid/... uses the default hashed grid,
// grid_bounded/... the bounded grid (BroadPhase::Grid: the lattice is in a box). CI runs
// the 10^3 size only:
//   drape_bench --benchmark_filter='grid/.*/1000$'
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>

#include "backends/registry.hpp"
#include "drape/simulation.hpp"
#include "pipeline/system_builder.hpp"
#include "bench/bench_scenes.hpp"

namespace {

using namespace drape;

using bench_scenes::lattice_scene;

struct Rig {
  std::unique_ptr<Backend> backend;
  SystemLayout layout;
  std::unique_ptr<DeviceVector> state, deriv;
};

std::unique_ptr<Rig> make_rig(BackendKind kind, Precision p, std::int64_t n, BroadPhase broad) {
  auto rig = std::make_unique<Rig>();
  rig->backend = create_backend(kind, p);
  rig->layout = build_system(lattice_scene(n, broad), rig->backend->precision());
  rig->backend->initialize(rig->layout.desc);
  rig->state = rig->backend->allocate(2 * rig->layout.capacity);
  rig->deriv = rig->backend->allocate(2 * rig->layout.capacity);
  rig->backend->upload(*rig->state, rig->layout.initial_state);
  rig->backend->broad_phase(*rig->state);
  rig->backend->synchronize();
  return rig;
}

enum class Stage { Hash, Sort, Cells, Reorder, Collide, Step, StepSkin, StepSkinScan };

constexpr double kBenchSkin = 0.002;  // m: a fifth of the lattice spheres' radius

void run_stage(benchmark::State& st, BackendKind kind, Precision p, Stage stage, BroadPhase broad) {
  const std::int64_t n = st.range(0);
  try {
    if (stage == Stage::Step || stage == Stage::StepSkin || stage == Stage::StepSkinScan) {
      RunOptions o;
      o.backend = kind;
      o.precision = p;
      Scene scene = lattice_scene(n, broad, stage == Stage::Step ? 0.0 : kBenchSkin);
      scene.contacts.neighbour_list = stage != Stage::StepSkinScan;
      Simulation sim(scene, o);
      sim.advance();  // warm-up: PoCL compiles each kernel for a new launch shape on first use
      sim.stats();    // the builds counted from here on
      for (auto _ : st) sim.advance();
      const SimulationStats stats = sim.stats();
      const double steps = static_cast<double>(std::max<benchmark::IterationCount>(1, st.iterations()));
      st.counters["builds/step"] = static_cast<double>(stats.broad_phase_builds) / steps;
      // Where the step's time goes: µs a step per pipeline stage ("broad phase" as
      // us_broad_phase): device time between timestamps on cuda (which includes the device
      // waiting for launches inside a stage; wall minus their sum is the host time between
      // stages), host time with a synchronise per stage on cpu and opencl.
      for (const auto& [name, seconds] : stats.stage_seconds) {
        std::string counter = "us_" + name;
        std::replace(counter.begin(), counter.end(), ' ', '_');
        st.counters[counter] = 1e6 * seconds / steps;
      }
    } else {
      auto rig = make_rig(kind, p, n, broad);
      Backend& b = *rig->backend;
      for (auto _ : st) {
        switch (stage) {
          case Stage::Hash: b.grid_keys(*rig->state); break;
          case Stage::Sort: b.grid_keys(*rig->state); b.grid_sort(); break;  // keys again: sort needs unsorted input
          case Stage::Cells: b.grid_cells(); break;
          case Stage::Reorder: b.grid_reorder(*rig->state); break;
          case Stage::Collide: b.derivative(*rig->state, *rig->deriv); break;
          case Stage::Step:
          case Stage::StepSkin:
          case Stage::StepSkinScan: break;
        }
        b.synchronize();
      }
    }
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
    return;
  }
  st.counters["particles/s"] = benchmark::Counter(static_cast<double>(n) * static_cast<double>(st.iterations()),
                                                  benchmark::Counter::kIsRate);
}

int register_all() {
  const std::pair<const char*, Stage> stages[] = {{"hash", Stage::Hash},       {"sort", Stage::Sort},
                                                  {"cells", Stage::Cells},     {"reorder", Stage::Reorder},
                                                  {"collide", Stage::Collide}, {"step", Stage::Step},
                                                  {"step_skin", Stage::StepSkin},
                                                  {"step_skin_scan", Stage::StepSkinScan}};
  for (const auto& probe : probe_backends()) {
    if (!probe.available) continue;
    BackendKind kind = BackendKind::Cpu;
    if (probe.name == "opencl") kind = BackendKind::OpenCL;
    else if (probe.name == "cuda") kind = BackendKind::Cuda;
    else if (probe.name != "cpu") continue;
    for (const auto& [prefix, broad] :
         {std::pair{"grid/", BroadPhase::HashedGrid}, std::pair{"grid_bounded/", BroadPhase::Grid}})
      for (Precision p : {Precision::Float32, Precision::Float64})
        for (const auto& [name, stage] : stages) {
          const std::string label = std::string(prefix) + name + "/" + probe.name + "_" + to_string(p);
          auto* bm = benchmark::RegisterBenchmark(
              label.c_str(), [kind, p, stage = stage, broad = broad](benchmark::State& st) {
                run_stage(st, kind, p, stage, broad);
              });
          bm->Arg(1000)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMicrosecond)->UseRealTime();
          if (stage == Stage::Step || stage == Stage::StepSkin || stage == Stage::StepSkinScan) bm->MinTime(0.5);
        }
  }
  return 0;
}

const int registered = register_all();

}  // namespace
