// Google Benchmark: one collide pass (Backend::collide) of 10^3 .. 10^5 particles against
// a triangle-mesh floor (a 64 x 64 height field, 8192 triangles, bumps of ±5 cm), every
// particle's step ending across the floor (so every one walks the tree and meets a
// triangle), per backend and precision:
//   mesh_collide/<backend>/<precision>/<particles>          a static mesh
//   mesh_collide_moving/<backend>/<precision>/<particles>   the same mesh keyframed
//                                                            (body-frame walk, posed records)
// Each iteration restores the stepped state first (a device copy of 2n entries, a small
// part of the time) and then collides. items/s are particle-collides per second.
//   garment_step/<backend>/<precision>                       Simulation::advance of the
//                                                            shipped scenes/garment_drape.json
//                                                            during the body's turn: the
//                                                            1152-vertex poncho draped over the
//                                                            moving 5440-triangle body (implicit
//                                                            Euler and its CG, then the posed
//                                                            mesh's contacts); items/s are
//                                                            vertex-steps per second
// The garment rows run the scene untimed to the turn's start (0.8 s, 160 steps) and then
// time a fixed 40 steps (0.2 s of the turn): a step's cost depends on the state, so the
// rows measure one stretch of the run, and fixed iterations keep Google Benchmark from
// repeating the untimed start.
// Registered at static initialisation beside bench_step.cpp's main().
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "backends/registry.hpp"
#include "drape/config.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

namespace {

using namespace drape;

constexpr int kCells = 64;
constexpr double kHalf = 0.5, kDt = 1e-2;

double height(double x, double z) { return 0.05 * std::sin(6 * x) * std::cos(6 * z); }

CollisionMesh bumpy_floor() {
  CollisionMesh m;
  const double h = 2 * kHalf / kCells;
  const auto at = [&](int i, int k) {
    const double x = -kHalf + h * i, z = -kHalf + h * k;
    return Vec3{x, height(x, z), z};
  };
  for (int i = 0; i < kCells; ++i)
    for (int k = 0; k < kCells; ++k) {
      m.triangles.push_back({at(i, k), at(i + 1, k + 1), at(i + 1, k)});
      m.triangles.push_back({at(i, k), at(i, k + 1), at(i + 1, k + 1)});
    }
  m.thickness = 2e-3;
  m.friction = 0.3;
  m.restitution = 0.2;
  return m;
}

void mesh_collide(benchmark::State& st, BackendKind kind, Precision p, std::int64_t n, bool moving) {
  std::unique_ptr<Backend> b;
  SystemDesc d;
  d.precision = p;
  d.capacity = n;
  d.radius.assign(static_cast<std::size_t>(n), 5e-3);
  d.link_offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  d.meshes.push_back(bumpy_floor());
  if (moving) d.meshes[0].motion = {{0.0, {0, 0, 0}, {1, 0, 0, 0}}, {100.0, {1, 0, 0}, {1, 0, 0, 0}}};
  try {
    b = create_backend(kind, p);
    b->initialize(d);
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
    return;
  }
  // Particles on a square lattice 2 cm above the floor, falling at 4 m/s: 4 cm a step.
  std::vector<Real4> before(static_cast<std::size_t>(2 * n)), after(static_cast<std::size_t>(2 * n));
  const auto side = static_cast<std::int64_t>(std::ceil(std::sqrt(static_cast<double>(n))));
  for (std::int64_t i = 0; i < n; ++i) {
    const double x = -0.45 + 0.9 * static_cast<double>(i % side) / static_cast<double>(side);
    const double z = -0.45 + 0.9 * static_cast<double>(i / side) / static_cast<double>(side);
    const double y = height(x, z) + 0.02;
    before[static_cast<std::size_t>(i)] = {x, y, z, 1.0};
    before[static_cast<std::size_t>(n + i)] = {0.0, -4.0, 0.0, 1.0};
    after[static_cast<std::size_t>(i)] = {x, y - 4.0 * kDt, z, 1.0};
    after[static_cast<std::size_t>(n + i)] = {0.0, -4.0, 0.0, 1.0};
  }
  auto u0 = b->allocate(2 * n), u1 = b->allocate(2 * n), stepped = b->allocate(2 * n);
  b->upload(*u0, before);
  b->upload(*stepped, after);
  b->set_collider_time(0.0);
  b->copy(*u1, *stepped);
  b->collide(*u0, *u1, kDt);  // warm-up: kernels built
  b->synchronize();
  for (auto _ : st) {
    b->copy(*u1, *stepped);
    b->collide(*u0, *u1, kDt);
    b->synchronize();
  }
  st.SetItemsProcessed(st.iterations() * n);
  st.SetLabel(b->device());
}

constexpr std::int64_t kGarmentSteps = 40;

void garment_step(benchmark::State& st, BackendKind kind, Precision p) {
  std::unique_ptr<Simulation> sim;
  double turn_start = 0.0;
  try {
    const Scene scene = load_scene_file(std::string(DRAPE_SOURCE_DIR) + "/scenes/garment_drape.json");
    turn_start = scene.meshes.at(0).motion.at(0).time;
    RunOptions o;
    o.backend = kind;
    o.precision = p;
    sim = std::make_unique<Simulation>(scene, o);
    while (sim->time() < turn_start - 1e-9) sim->advance();
  } catch (const std::exception& e) {
    st.SkipWithError(e.what());
    return;
  }
  sim->stats();  // restarts the CG counter
  const std::int64_t vertices = static_cast<std::int64_t>(sim->particles().ids.size());
  for (auto _ : st) sim->advance();
  const SimulationStats s = sim->stats();
  if (st.iterations() > 0) st.counters["cg_iterations_per_step"] = double(s.cg_iterations) / double(st.iterations());
  st.SetItemsProcessed(st.iterations() * vertices);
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
      for (Precision p : {Precision::Float64, Precision::Float32})
        for (std::int64_t n : {1'000, 10'000, 100'000})
          for (bool moving : {false, true}) {
            const std::string row = std::string(moving ? "mesh_collide_moving/" : "mesh_collide/") + name + "/" +
                                    to_string(p) + "/" + std::to_string(n);
            benchmark::RegisterBenchmark(row.c_str(), mesh_collide, kind, p, n, moving)
                ->Unit(benchmark::kMicrosecond)
                ->UseRealTime();
          }
    for (const auto& [name, kind] : backends)
      for (Precision p : {Precision::Float64, Precision::Float32})
        benchmark::RegisterBenchmark(("garment_step/" + name + "/" + to_string(p)).c_str(), garment_step, kind, p)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime()
            ->Iterations(kGarmentSteps);
  }
};
const Registration registration;

}  // namespace
