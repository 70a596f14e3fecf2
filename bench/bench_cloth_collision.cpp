// Google Benchmark: cloth self-collision, the two models side by side on one state, cpu
// backend (the triangles model exists there only):
//   cloth_collision/spheres/<p>/10000     one Backend::resolve_self_collisions (4 sweeps,
//                                          vertex–vertex within the thickness)
//   cloth_collision/triangles/<p>/10000   one Backend::resolve_cloth_triangle_collisions
//                                          (proximity, CCD passes, impact zones if needed)
// The state: a 100 × 100 sheet (spacing 1 cm, thickness 2.5 mm for both models) folded in
// half, the upper half landing on the lower at 2 m/s: 0.5 mm above it with ±1 mm of jitter
// (so parts are already through, which the CCD must undo), the lower half with ±0.5 mm.
// Each iteration starts from a fresh initialize (untimed), so the triangles model sweeps
// from x − dt v as on a first call. Counters: the triangles model's proximity pairs,
// first-pass impacts, passes with impacts and impact-zone rounds. Registered at static initialisation beside bench_step.cpp's main().
#include <benchmark/benchmark.h>

#include <random>
#include <string>
#include <vector>

#include "backends/registry.hpp"
#include "cpu_reference/cpu_backend.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace {

using namespace drape;

constexpr std::int64_t kSide = 100;
constexpr double kSpacing = 0.01, kDt = 2e-3;

Scene folded_scene(SelfCollisionModel model) {
  Scene s;
  s.name = "bench_cloth_collision";
  s.time.dt = kDt;
  s.time.steps = 1;
  s.time.output_every = 1;
  Cloth c;
  c.rows = c.cols = kSide;
  c.spacing = kSpacing;
  c.total_mass = 1.0;
  c.structural = {1000, 0.1};
  c.thickness = kTriangleThicknessFraction * kSpacing;
  c.self_collision = true;
  c.self_collision_model = model;
  s.cloths.push_back(c);
  return s;
}

// Rows past the middle folded back over the first half, 2 mm up, with jitter.
std::vector<Real4> folded_state(const SystemLayout& layout) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Real4> s = layout.initial_state;
  const std::int64_t n = layout.capacity;
  for (std::int64_t r = 0; r < kSide; ++r)
    for (std::int64_t col = 0; col < kSide; ++col) {
      const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(r * kSide + col)]);
      const bool upper = r >= kSide / 2;
      const double z = double(upper ? kSide - 1 - r : r) * kSpacing;
      s[slot][0] = double(col) * kSpacing + 5e-4 * u(rng);
      s[slot][1] = upper ? 5e-4 + 1e-3 * u(rng) : 5e-4 * u(rng);
      s[slot][2] = z + 5e-4 * u(rng);
      s[static_cast<std::size_t>(n) + slot] = {0, upper ? -2.0 : 0.0, 0, 1};
    }
  return s;
}

void collide(benchmark::State& st, SelfCollisionModel model, Precision p) {
  Scene scene = folded_scene(model);
  const ClothSurfaces surfaces = expand_cloths(scene);
  SystemLayout layout = build_system(scene, p);
  attach_cloth_self_collision(surfaces, layout.slot_of_id, layout.desc);
  attach_cloth_triangle_collision(surfaces, layout.slot_of_id, layout.desc);
  const auto backend = make_cpu_backend(p);
  const std::vector<Real4> start = folded_state(layout);
  backend->initialize(layout.desc);
  auto state = backend->allocate(2 * layout.capacity);
  const bool triangles = model == SelfCollisionModel::Triangles;
  for (auto _ : st) {
    st.PauseTiming();
    backend->initialize(layout.desc);
    backend->upload(*state, start);
    st.ResumeTiming();
    if (triangles)
      backend->resolve_cloth_triangle_collisions(*state, kDt);
    else
      backend->resolve_self_collisions(*state);
  }
  if (triangles) {
    const auto* cpu = dynamic_cast<const reference::CpuBackend<double>*>(backend.get());
    const auto* cpu32 = dynamic_cast<const reference::CpuBackend<float>*>(backend.get());
    const reference::TriangleCollisionReport r = cpu ? cpu->triangle_collision_report() : cpu32->triangle_collision_report();
    st.counters["proximity_pairs"] = static_cast<double>(r.proximity_pairs);
    st.counters["first_impacts"] = static_cast<double>(r.first_impacts);
    st.counters["ccd_passes"] = r.passes;
    st.counters["zone_rounds"] = r.zone_rounds;
  }
  st.SetItemsProcessed(st.iterations() * kSide * kSide);
  st.SetLabel(backend->device());
}

struct Registration {
  Registration() {
    for (Precision p : {Precision::Float64, Precision::Float32})
      for (auto [name, model] : {std::pair{"spheres", SelfCollisionModel::Spheres},
                                 std::pair{"triangles", SelfCollisionModel::Triangles}}) {
        const std::string row = std::string("cloth_collision/") + name + "/" + to_string(p) + "/" +
                                std::to_string(kSide * kSide);
        benchmark::RegisterBenchmark(row.c_str(), collide, model, p)->Unit(benchmark::kMillisecond)->UseRealTime();
      }
  }
};
const Registration registration;

}  // namespace
