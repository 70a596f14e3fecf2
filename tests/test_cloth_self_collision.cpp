// Cloth self-collision (issue 4, "Collisions"): vertex–vertex repulsion within the
// thickness through the cloth vertices' own grid, skipping pairs within two rings of the
// rest mesh. Every backend × precision; a backend without the feature skips with the
// refusal reason (and is checked to refuse such scenes cleanly).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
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

// A 20 × 20 sheet standing nearly upright, dropped onto the floor: it crumples and folds
// over itself. Thickness = spacing (vertex–vertex repulsion needs thickness above
// spacing/√2 to keep a vertex from slipping between the vertices of another layer).
Scene folding_scene(bool self_collision) {
  Scene s = empty_scene(4e-3, 150, Integrator::ImplicitEuler);
  s.time.cg_tolerance = 1e-6;
  s.time.cg_max_iterations = 200;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.0, 0.5});
  s.cloths.push_back(sheet(20, 20, 0.02, {-0.19, 0.45, 0}, {1, 0, 0}, {0, -1, 0.35}, 0.05, 0.02, self_collision));
  return s;
}

// Two parallel 12 × 12 sheets, the upper one offset by half a spacing in x and z (its
// vertices above the centres of the lower one's squares: the worst case for vertex–vertex
// repulsion), dropped onto each other on the floor.
Scene two_sheets_scene(bool self_collision) {
  Scene s = empty_scene(2e-3, 300, Integrator::ImplicitEuler);
  s.time.cg_tolerance = 1e-6;
  s.time.cg_max_iterations = 200;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.0, 0.5});
  s.cloths.push_back(sheet(12, 12, 0.01, {-0.055, 0.02, -0.055}, {1, 0, 0}, {0, 0, 1}, 0.02, 0.01, self_collision));
  s.cloths.push_back(sheet(12, 12, 0.01, {-0.05, 0.1, -0.05}, {1, 0, 0}, {0, 0, 1}, 0.02, 0.01, self_collision));
  return s;
}

// Per vertex id (cloths only, no declared particles) the ids it must not repel.
std::vector<std::vector<std::int64_t>> exclusions_of(Scene scene) {
  const ClothSurfaces surfaces = expand_cloths(scene);
  SystemLayout layout = build_system(scene, Precision::Float64);
  attach_cloth_self_collision(surfaces, layout.slot_of_id, layout.desc);
  std::vector<std::int64_t> id_of_slot(static_cast<std::size_t>(layout.capacity), -1);
  for (std::size_t id = 0; id < layout.slot_of_id.size(); ++id)
    id_of_slot[static_cast<std::size_t>(layout.slot_of_id[id])] = static_cast<std::int64_t>(id);
  std::vector<std::vector<std::int64_t>> out(static_cast<std::size_t>(surfaces.vertex_count));
  for (std::size_t k = 0; k < layout.desc.self_slots.size(); ++k) {
    auto& e = out[static_cast<std::size_t>(id_of_slot[static_cast<std::size_t>(layout.desc.self_slots[k])])];
    for (auto j = layout.desc.self_exclusion_offsets[k]; j < layout.desc.self_exclusion_offsets[k + 1]; ++j)
      e.push_back(id_of_slot[static_cast<std::size_t>(layout.desc.self_exclusions[static_cast<std::size_t>(j)])]);
    std::sort(e.begin(), e.end());
  }
  return out;
}

// The closest vertex pair outside the exclusion sets, and how many pairs are closer than `limit`.
struct ClosePairs {
  double closest = 1e30;
  std::int64_t below = 0;
};
ClosePairs close_pairs(const ParticleSnapshot& p, const std::vector<std::vector<std::int64_t>>& excl, double limit) {
  ClosePairs r;
  for (std::size_t a = 0; a < p.positions.size(); ++a)
    for (std::size_t b = a + 1; b < p.positions.size(); ++b) {
      const auto& e = excl[static_cast<std::size_t>(p.ids[a])];
      if (std::binary_search(e.begin(), e.end(), p.ids[b])) continue;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (p.positions[a][k] - p.positions[b][k]) * (p.positions[a][k] - p.positions[b][k]);
      const double d = std::sqrt(d2);
      r.closest = std::min(r.closest, d);
      if (d < limit) ++r.below;
    }
  return r;
}

std::string missing_self_collision(BackendKind kind, Precision p) {
  const auto backend = create_backend(kind, p);
  if (backend->supports(kFeatureClothSelfCollision)) return "";
  return std::string(to_string(kind)) + " does not support " + kFeatureClothSelfCollision + " yet";
}

class ClothSelfCollision : public BackendTest {
 protected:
  void SetUp() override {
    BackendTest::SetUp();
    if (IsSkipped()) return;
    const std::string why = missing_self_collision(GetParam().backend, precision());
    if (!why.empty()) GTEST_SKIP() << why;
  }
};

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

TEST_P(ClothSelfCollision, FoldingClothKeepsNonNeighboursHalfAThicknessApart) {
  const Scene s = folding_scene(true);
  const auto excl = exclusions_of(s);
  const double thickness = s.cloths[0].thickness;
  Simulation sim(s, options());
  bool listed = false;
  for (const auto& stage : sim.stage_list()) listed = listed || stage.rfind("self-collision", 0) == 0;
  EXPECT_TRUE(listed);
  const ParticleSnapshot p = testing::run_to_end(sim);
  const ClosePairs with = close_pairs(p, excl, 0.5 * thickness);
  EXPECT_EQ(with.below, 0) << "closest non-neighbour pair " << with.closest;
  double lowest = 1e9, highest = -1e9;
  for (const auto& x : p.positions) lowest = std::min(lowest, x[1]), highest = std::max(highest, x[1]);
  EXPECT_LT(highest, 0.4) << "the sheet fell";
  (void)lowest;

  // Recorded, not asserted: this small sheet crumples but does not (yet) bring distant
  // vertices together without self-collision either; the two-sheets test below is the
  // one that fails without it.
  Simulation off(folding_scene(false), options());
  const ClosePairs without = close_pairs(testing::run_to_end(off), excl, 0.5 * thickness);
  RecordProperty("closest_without_self_collision", std::to_string(without.closest));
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

INSTANTIATE_TEST_SUITE_P(AllBackends, ClothSelfCollision, ::testing::ValuesIn(all_backend_cases()), case_name);

// A backend without the feature refuses a self-colliding scene up front (exit 2).
class ClothSelfCollisionRefusal : public BackendTest {};
TEST_P(ClothSelfCollisionRefusal, BackendsWithoutTheFeatureRefuseCleanly) {
  const auto backend = create_backend(GetParam().backend, precision());
  const Scene s = two_sheets_scene(true);
  if (backend->supports(kFeatureClothSelfCollision)) {
    EXPECT_NO_THROW(Simulation(s, options()));
    return;
  }
  try {
    Simulation sim(s, options());
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_NE(std::string(e.what()).find("does not support cloth_self_collision"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(Simulation(two_sheets_scene(false), options())) << "off: nothing to refuse";
}
INSTANTIATE_TEST_SUITE_P(AllBackends, ClothSelfCollisionRefusal, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
}  // namespace drape
