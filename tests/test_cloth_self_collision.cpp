// Cloth self-collision (issue 4, "Collisions"): vertex–vertex repulsion within the
// thickness through the cloth vertices' own grid, skipping pairs within two rings of the
// rest mesh. Every backend × precision (cuda skips where there is no GPU): the physics
// on each, and the device backends against the cpu reference (one call of the sweeps on
// a crumpled state: float64 1e-10, float32 1e-4 relative, the tolerances of
// test_backend_ops.cpp; and a whole run).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "fold_check.hpp"
#include "backends/registry.hpp"
#include "drape/error.hpp"
#include "drape/scene_io.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {
namespace {

using testing::BackendTest;
using testing::all_backend_cases;
using testing::case_name;
using testing::empty_scene;
using testing::exclusions_of;
using testing::close_pairs;
using testing::ClosePairs;
using testing::folded_sheet;

Cloth sheet(std::int64_t rows, std::int64_t cols, double spacing, Vec3 origin, Vec3 u, Vec3 v, double mass,
            double thickness, bool self_collision) {
  Cloth c;
  c.rows = rows;
  c.cols = cols;
  c.spacing = spacing;
  c.origin = origin;
  c.u = u;
  c.v = v;
  c.total_mass = mass;
  c.structural = {1500, 0.1};
  c.shear = {300, 0.05};
  c.bend = {5, 0.01};
  c.thickness = thickness;
  c.self_collision = self_collision;
  return c;
}

constexpr std::int64_t kFoldRows = 10, kFoldCols = 21, kFoldHinge = 11;

Scene fold_scene(bool self_collision) {
  Scene s = empty_scene(4e-3, 100, Integrator::ImplicitEuler);  // it lands within 40 steps
  s.time.cg_tolerance = 1e-6;
  s.time.cg_max_iterations = 200;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.0, 0.5});
  s.cloths.push_back(folded_sheet(kFoldRows, kFoldCols, kFoldHinge, 30, self_collision));
  return s;
}

// Two parallel 12 × 12 sheets, the upper one offset by half a spacing in x and z (its
// vertices above the centres of the lower one's squares: the worst case for vertex–vertex
// repulsion), dropped onto each other on the floor.
Scene two_sheets_scene(bool self_collision, std::int64_t size = 12) {
  Scene s = empty_scene(2e-3, 300, Integrator::ImplicitEuler);
  s.time.cg_tolerance = 1e-6;
  s.time.cg_max_iterations = 200;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.0, 0.5});
  s.cloths.push_back(sheet(size, size, 0.01, {-0.055, 0.02, -0.055}, {1, 0, 0}, {0, 0, 1}, 0.02, 0.01, self_collision));
  s.cloths.push_back(sheet(size, size, 0.01, {-0.05, 0.1, -0.05}, {1, 0, 0}, {0, 0, 1}, 0.02, 0.01, self_collision));
  return s;
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

class ClothSelfCollision : public BackendTest {};

TEST(ClothSelfCollisionBuilder, ExclusionsAreTwoRingsOfTheMeshAndSymmetric) {
  Scene s = empty_scene(1e-3, 1, Integrator::SymplecticEuler);
  s.cloths.push_back(sheet(6, 6, 0.1, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 1.0, 0.05, true));
  s.cloths.push_back(sheet(2, 2, 0.1, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, 1.0, 0.05, false));
  const auto excl = exclusions_of(s);
  ASSERT_EQ(excl.size(), 40u);
  for (std::size_t v = 36; v < 40; ++v) EXPECT_TRUE(excl[v].empty()) << "cloth 1 has self_collision off";
  // Interior vertex (2, 2): its 1-ring in the triangulated grid has 6 vertices, its 2-ring 12 more.
  const auto& e = excl[2 * 6 + 2];
  EXPECT_EQ(e.size(), 18u);
  EXPECT_TRUE(std::binary_search(e.begin(), e.end(), 2 * 6 + 4));   // two apart along a row
  EXPECT_FALSE(std::binary_search(e.begin(), e.end(), 2 * 6 + 5));  // three apart
  EXPECT_FALSE(std::binary_search(e.begin(), e.end(), 2 * 6 + 2));  // not itself
  for (std::size_t a = 0; a < 36; ++a)
    for (auto b : excl[a]) {
      const auto& eb = excl[static_cast<std::size_t>(b)];
      EXPECT_TRUE(std::binary_search(eb.begin(), eb.end(), static_cast<std::int64_t>(a))) << a << " " << b;
    }
}

TEST(ClothSelfCollisionScene, KeyParsesAndDefaultsToOff) {
  const std::string base = R"({"name": "t", "time": {"dt": 0.01, "steps": 1},
    "cloth": [{"grid": {"rows": 3, "cols": 3, "spacing": 0.1}, "total_mass": 1, "structural": {"stiffness": 10},
               "thickness": 0.05)";
  EXPECT_FALSE(parse_scene(base + "}]}").cloths[0].self_collision);
  EXPECT_TRUE(parse_scene(base + R"(, "self_collision": true}]})").cloths[0].self_collision);
  EXPECT_THROW(parse_scene(base + R"(, "self_collision": 1}]})"), SceneError);
}

TEST_P(ClothSelfCollision, EveryBackendHasIt) {
  EXPECT_TRUE(create_backend(GetParam().backend, precision())->supports(kFeatureClothSelfCollision));
  Simulation sim(two_sheets_scene(true), options());
  bool listed = false;
  for (const auto& stage : sim.stage_list()) listed = listed || stage.rfind("self-collision", 0) == 0;
  EXPECT_TRUE(listed);
}

// The fold really folds (tests/fold_check.hpp; the full scenes/fold.json: tests/long).
TEST_P(ClothSelfCollision, FoldedClothLandsOnItselfAndKeepsHalfAThicknessApart) {
  testing::check_fold(fold_scene(true), fold_scene(false), options(), kFoldCols, kFoldHinge);
}

TEST_P(ClothSelfCollision, ParallelSheetsDroppedOntoEachOtherDoNotInterpenetrate) {
  const Scene s = two_sheets_scene(true);
  Simulation sim(s, options());
  const auto n = static_cast<std::size_t>(s.cloths[0].vertex_count());
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() % 10 != 0 && !sim.done()) continue;
    const ParticleSnapshot p = sim.particles();
    double top_low = 1e9, bottom_high = -1e9;
    for (std::size_t k = 0; k < p.positions.size(); ++k)
      (k < n ? bottom_high : top_low) = k < n ? std::max(bottom_high, p.positions[k][1]) : std::min(top_low, p.positions[k][1]);
    ASSERT_GT(top_low, bottom_high) << "the upper sheet went into the lower one at step " << sim.step_index();
  }
  const ParticleSnapshot p = sim.particles();
  double top_high = -1e9;
  for (std::size_t k = n; k < p.positions.size(); ++k) top_high = std::max(top_high, p.positions[k][1]);
  EXPECT_LT(top_high, 0.04) << "the upper sheet came down onto the lower one";

  // Without self-collision it falls through.
  Simulation off(two_sheets_scene(false), options());
  const ParticleSnapshot q = testing::run_to_end(off);
  double top_low = 1e9, bottom_high = -1e9;
  for (std::size_t k = 0; k < q.positions.size(); ++k)
    (k < n ? bottom_high : top_low) = k < n ? std::max(bottom_high, q.positions[k][1]) : std::min(top_low, q.positions[k][1]);
  EXPECT_LE(top_low, bottom_high);
}

TEST_P(ClothSelfCollision, IsolatedCollidingPairConservesMomentum) {
  // Two 2 × 2 patches in the y–z plane, vertices aligned, flying at each other along x;
  // different masses and speeds, no gravity, no colliders.
  Scene s = empty_scene(1e-3, 120, Integrator::SymplecticEuler);
  s.gravity = {0, 0, 0};
  Cloth a = sheet(2, 2, 0.05, {0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0.2, 0.02, true);
  Cloth b = sheet(2, 2, 0.05, {0.06, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0.1, 0.02, true);
  a.bend = b.bend = {};
  s.cloths = {a, b};
  Simulation sim(s, options());
  std::vector<std::int64_t> ids;
  std::vector<Vec3> v;
  for (std::int64_t id = 0; id < 8; ++id) {
    ids.push_back(id);
    v.push_back(id < 4 ? Vec3{1.0, 0, 0} : Vec3{-0.5, 0, 0});
  }
  sim.set_velocities(ids, v);
  const SimulationStats before = sim.stats();
  testing::run_to_end(sim);
  const SimulationStats after = sim.stats();
  const double tol = is_float32() ? 1e-6 : 1e-13;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(after.momentum[k], before.momentum[k], tol) << k;
  EXPECT_NEAR(before.momentum[0], 0.2 * 1.0 - 0.1 * 0.5, 1e-6);
  EXPECT_LT(after.kinetic_energy, 0.5 * before.kinetic_energy) << "they collided (inelastically)";
  const ParticleSnapshot p = sim.particles();
  for (int k = 0; k < 4; ++k) EXPECT_LT(p.positions[k][0], p.positions[k + 4][0]) << "no pass-through, vertex " << k;
}

TEST_P(ClothSelfCollision, RerunIsBitwiseIdentical) {
  const Scene s = two_sheets_scene(true);
  Simulation a(s, options()), b(s, options());
  const ParticleSnapshot pa = testing::run_to_end(a), pb = testing::run_to_end(b);
  ASSERT_EQ(pa.positions.size(), pb.positions.size());
  for (std::size_t k = 0; k < pa.positions.size(); ++k)
    for (int d = 0; d < 3; ++d) {
      ASSERT_EQ(pa.positions[k][d], pb.positions[k][d]) << k;
      ASSERT_EQ(pa.velocities[k][d], pb.velocities[k][d]) << k;
    }
}

// A crumpled state of the two-sheets system: the upper sheet squeezed onto the lower
// one with jitter (many contacts, several per vertex), random velocities, a few pinned
// vertices, one pair of coincident vertices (the ±x normal by slot order).
std::vector<Real4> crumpled_state(const SystemLayout& layout, std::int64_t per_sheet) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Real4> s = layout.initial_state;
  const std::int64_t n = layout.capacity;
  for (std::int64_t id = 0; id < 2 * per_sheet; ++id) {
    const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(id)]);
    Real4& x = s[slot];
    if (id >= per_sheet) x[1] = 0.026;
    x[0] += 0.004 * u(rng);
    x[1] += 0.004 * u(rng);
    x[2] += 0.004 * u(rng);
    if (id % 37 == 5) x[3] = 0.0;  // pinned
    Real4& v = s[static_cast<std::size_t>(n) + slot];
    for (int k = 0; k < 3; ++k) v[static_cast<std::size_t>(k)] = u(rng);
  }
  const auto a = static_cast<std::size_t>(layout.slot_of_id[60]), b = static_cast<std::size_t>(layout.slot_of_id[per_sheet + 60]);
  for (int k = 0; k < 3; ++k) s[b][static_cast<std::size_t>(k)] = s[a][static_cast<std::size_t>(k)];
  return s;
}

// |a − b| / max(|a|, |b|, 1e-6 · max|reference|) over all components (test_backend_ops.cpp's measure).
double largest_relative_difference(const std::vector<Real4>& got, const std::vector<Real4>& ref) {
  double scale = 0.0;
  for (const Real4& r : ref)
    for (double c : r) scale = std::max(scale, std::abs(c));
  const double floor = std::max(1e-6 * scale, std::numeric_limits<double>::min());
  double worst = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i)
    for (int k = 0; k < 4; ++k) {
      const double a = got[i][static_cast<std::size_t>(k)], b = ref[i][static_cast<std::size_t>(k)];
      if (a != b) worst = std::max(worst, std::abs(a - b) / std::max({std::abs(a), std::abs(b), floor}));
    }
  return worst;
}

// One resolve_self_collisions call (4 sweeps) against the cpu reference of the same
// precision, and against itself (bitwise). Two sizes: 2 × 12² vertices (1024 hash keys:
// 3 radix passes, one radix block) and 2 × 40² (8192 keys: 4 passes, 4 blocks).
TEST_P(ClothSelfCollision, SweepsAgreeWithCpu) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "cpu is the reference";
  for (std::int64_t size : {12, 40}) {
    SCOPED_TRACE(size);
    Scene scene = two_sheets_scene(true, size);
    const std::int64_t per_sheet = scene.cloths[0].vertex_count();
    const ClothSurfaces surfaces = expand_cloths(scene);
    SystemLayout layout = build_system(scene, precision());
    attach_cloth_self_collision(surfaces, layout.slot_of_id, layout.desc);
    const std::vector<Real4> start = crumpled_state(layout, per_sheet);
    auto sweep = [&](Backend& b) {
      b.initialize(layout.desc);
      auto v = b.allocate(2 * layout.capacity);
      b.upload(*v, start);
      b.resolve_self_collisions(*v);
      std::vector<Real4> out;
      b.download(*v, out);
      return out;
    };
    const auto dev = create_backend(GetParam().backend, precision());
    const auto ref = make_cpu_backend(precision());
    const std::vector<Real4> got = sweep(*dev), want = sweep(*ref), again = sweep(*dev);
    ASSERT_EQ(got.size(), want.size());
    std::int64_t moved = 0;
    for (std::size_t i = 0; i < want.size(); ++i)
      for (std::size_t k = 0; k < 3; ++k) moved += want[i][k] != start[i][k];
    EXPECT_GT(moved, per_sheet) << "the state should be full of contacts";
    const double d = largest_relative_difference(got, want);
    RecordProperty("max_rel_diff_" + std::to_string(size), sci(d));
    EXPECT_LE(d, is_float32() ? 1e-4 : 1e-10);
    EXPECT_EQ(got, again) << "not bitwise reproducible";
  }
}

// A whole run with self-collision acting (the sheets land on each other) against the cpu
// (float64 reference; the cloth agreement tolerances of test_cloth.cpp).
TEST_P(ClothSelfCollision, RunAgreesWithCpu) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "cpu is the reference";
  Scene s = two_sheets_scene(true);
  s.time.steps = 120;
  s.time.cg_tolerance = 1e-10;
  RunOptions ref_opts;
  ref_opts.backend = BackendKind::Cpu;
  ref_opts.precision = Precision::Float64;
  Simulation ref(s, ref_opts);
  if (is_float32()) s.time.cg_tolerance = 1e-5;  // what float32 can reach
  Simulation sim(s, options());
  const ParticleSnapshot a = testing::run_to_end(sim), b = testing::run_to_end(ref);
  ASSERT_EQ(a.positions.size(), b.positions.size());
  double worst = 0;
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a.positions[i][k] - b.positions[i][k]));
  RecordProperty("largest_position_difference", sci(worst));
  EXPECT_LT(worst, is_float32() ? 1e-3 : 1e-8);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ClothSelfCollision, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape
