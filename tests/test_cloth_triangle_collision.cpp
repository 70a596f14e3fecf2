// Cloth self-collision with "model": "triangles" (issue 15; docs/cloth_collision.md):
// the CCD primitives against brute-force sampling of the motion, a vertex shot at a thin
// triangle, two sheets dropped onto each other with no edge through a triangle of the
// other, momentum through the collision pass, the scene contract and the devices' refusal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "cloth_crossings.hpp"
#include "fold_check.hpp"
#include "backends/registry.hpp"
#include "cpu_reference/cloth_ccd.hpp"
#include "cpu_reference/cpu_backend.hpp"
#include "drape/error.hpp"
#include "drape/scene_io.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {
namespace {

using reference::FeatureClosest;
using reference::Impact;
using reference::Point3;
using reference::Quad;
using testing::empty_scene;

// ---- CCD primitives against sampling -------------------------------------------------

constexpr int kSamples = 4000;
constexpr double kTolerance = 1e-6;

double coplanarity(const Quad& x) { return (x[1] - x[0]).cross(x[2] - x[0]).dot(x[3] - x[0]); }

// What sampling t says about one configuration: a clear crossing (the coplanarity changes
// sign between two samples and there the features meet well inside both: weights away
// from 0 and 1 by `margin`), with the later sample's time; or a clear miss (no sample
// comes within `miss` of touching).
struct Sampled {
  bool crossing = false, miss = false;
  double by = 2.0;  // a crossing happens at or before this time
};

template <typename Closest>
Sampled sample(const Quad& x0, const Quad& x1, Closest closest, double margin) {
  Sampled out;
  double nearest = INFINITY, step_motion = 0;
  for (int k = 0; k < 4; ++k) step_motion = std::max(step_motion, (x1[k] - x0[k]).norm() / kSamples);
  double f_prev = coplanarity(x0);
  for (int s = 0; s <= kSamples; ++s) {
    const double t = double(s) / kSamples;
    const Quad x = reference::lerp_quad(x0, x1, t);
    const FeatureClosest near = closest(x);
    nearest = std::min(nearest, near.distance);
    const double f = coplanarity(x);
    if (s > 0 && !out.crossing && ((f_prev < 0 && f > 0) || (f_prev > 0 && f < 0))) {
      const double tc = t - (1.0 / kSamples) * f / (f - f_prev);  // linear in between
      const FeatureClosest at = closest(reference::lerp_quad(x0, x1, tc));
      bool inside = at.distance <= 1e-3 * step_motion + 1e-12;
      for (double c : at.c) inside = inside && std::fabs(c) >= margin;  // weights sum to 0: none near 0 means none near 1
      if (inside) {
        out.crossing = true;
        out.by = t;
      }
    }
    f_prev = f;
  }
  out.miss = nearest > 10 * kTolerance + 4 * step_motion;
  return out;
}

Point3 random_point(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

// Random moving quads: a third aimed to meet at a random time (a crossing), the rest free;
// `degenerate` makes the triangle (or edge pair) a sliver or the motion nearly coplanar.
struct Configs {
  std::vector<std::pair<Quad, Quad>> list;
};

Configs vertex_triangle_configs(int count, bool degenerate, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Configs out;
  for (int n = 0; n < count; ++n) {
    Quad x0, x1;
    for (int k = 0; k < 4; ++k) {
      x0[k] = random_point(rng, 1.0);
      x1[k] = x0[k] + random_point(rng, 1.0);
    }
    if (degenerate && n % 2 == 0) {  // a sliver: c almost on ab at both ends
      const double s = unit(rng);
      x0[3] = x0[1] + s * (x0[2] - x0[1]) + random_point(rng, 1e-7);
      x1[3] = x1[1] + s * (x1[2] - x1[1]) + random_point(rng, 1e-7);
    } else if (degenerate) {  // everything moving almost within one plane (z = 0)
      for (int k = 0; k < 4; ++k) {
        x0[k][2] = 1e-6 * unit(rng) - (k == 0 ? 1e-6 : 0);
        x1[k][2] = x0[k][2] + 1e-9 * unit(rng) + (k == 0 ? 2e-6 : 0);
      }
    }
    if (n % 3 == 0) {  // aim the vertex at a point of the triangle at time tc
      const double tc = unit(rng), a = unit(rng), b = unit(rng) * (1 - a);
      const Quad x = reference::lerp_quad(x0, x1, tc);
      const Point3 hit = x[1] + a * (x[2] - x[1]) + b * (x[3] - x[1]);
      const Point3 d = x1[0] - x0[0];
      x0[0] = hit - tc * d;
      x1[0] = x0[0] + d;
    }
    out.list.emplace_back(x0, x1);
  }
  return out;
}

Configs edge_edge_configs(int count, bool degenerate, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Configs out;
  for (int n = 0; n < count; ++n) {
    Quad x0, x1;
    for (int k = 0; k < 4; ++k) {
      x0[k] = random_point(rng, 1.0);
      x1[k] = x0[k] + random_point(rng, 1.0);
    }
    if (degenerate && n % 2 == 0) {  // nearly parallel edges
      const Point3 dir = x0[1] - x0[0];
      x0[3] = x0[2] + dir + random_point(rng, 1e-7);
      x1[3] = x1[2] + (x1[1] - x1[0]) + random_point(rng, 1e-7);
    } else if (degenerate) {  // nearly coplanar motion
      for (int k = 0; k < 4; ++k) {
        x0[k][2] = 1e-6 * unit(rng) - (k < 2 ? 1e-6 : 0);
        x1[k][2] = x0[k][2] + 1e-9 * unit(rng) + (k < 2 ? 2e-6 : 0);
      }
    }
    if (n % 3 == 0) {  // make the edges meet at tc: move the second edge onto the first's point
      const double tc = unit(rng), s = unit(rng), u = unit(rng);
      const Quad x = reference::lerp_quad(x0, x1, tc);
      const Point3 shift = (x[0] + s * (x[1] - x[0])) - (x[2] + u * (x[3] - x[2]));
      for (int k = 2; k < 4; ++k) {
        x0[k] += shift;
        x1[k] += shift;
      }
    }
    out.list.emplace_back(x0, x1);
  }
  return out;
}

template <typename Detect, typename Closest>
void check_against_sampling(const Configs& configs, Detect detect, Closest closest, int min_crossings, int min_misses) {
  int crossings = 0, misses = 0;
  for (std::size_t n = 0; n < configs.list.size(); ++n) {
    const auto& [x0, x1] = configs.list[n];
    const Impact im = detect(x0, x1, kTolerance);
    const Sampled s = sample(x0, x1, closest, 1e-3);
    if (im.t <= 1) {
      EXPECT_LE(closest(reference::lerp_quad(x0, x1, im.t)).distance, kTolerance * (1 + 1e-9)) << n;
      EXPECT_FALSE(s.miss) << "impact at " << im.t << " where sampling never comes close, config " << n;
      EXPECT_NEAR(im.normal.norm(), 1.0, 1e-12) << n;
    }
    if (s.crossing) {
      ++crossings;
      EXPECT_LE(im.t, s.by + 1e-9) << "sampling crosses by t = " << s.by << ", config " << n;
    }
    misses += s.miss;
  }
  EXPECT_GE(crossings, min_crossings) << "the generator should aim enough of them";
  EXPECT_GE(misses, min_misses);
}

TEST(ClothCcdPrimitives, VertexTriangleAgreesWithSampling) {
  check_against_sampling(vertex_triangle_configs(300, false, 11), reference::vertex_triangle_impact,
                         reference::vertex_triangle_closest, 80, 60);
}

TEST(ClothCcdPrimitives, VertexTriangleNearDegenerateAgreesWithSampling) {
  check_against_sampling(vertex_triangle_configs(300, true, 12), reference::vertex_triangle_impact,
                         reference::vertex_triangle_closest, 20, 30);
}

TEST(ClothCcdPrimitives, EdgeEdgeAgreesWithSampling) {
  check_against_sampling(edge_edge_configs(300, false, 13), reference::edge_edge_impact, reference::edge_edge_closest,
                         80, 60);
}

TEST(ClothCcdPrimitives, EdgeEdgeNearDegenerateAgreesWithSampling) {
  check_against_sampling(edge_edge_configs(300, true, 14), reference::edge_edge_impact, reference::edge_edge_closest,
                         20, 30);
}

// The impact normal points to the moving feature's starting side.
TEST(ClothCcdPrimitives, NormalFacesTheStartingSide) {
  const Quad x0 = {Point3(0.2, 0.2, 1), Point3(0, 0, 0), Point3(1, 0, 0), Point3(0, 1, 0)};
  Quad x1 = x0;
  x1[0] = Point3(0.2, 0.2, -1);
  const Impact im = reference::vertex_triangle_impact(x0, x1, kTolerance);
  ASSERT_LE(im.t, 1.0);
  EXPECT_NEAR(im.t, 0.5, 1e-12);
  EXPECT_NEAR(im.normal.z(), 1.0, 1e-12);
  EXPECT_NEAR(im.c[1], -0.6, 1e-12);  // barycentrics of (0.2, 0.2): 0.6, 0.2, 0.2
}

// ---- the model in a simulation -------------------------------------------------------

Cloth triangles_sheet(std::int64_t size, double spacing, Vec3 origin, double mass, bool triangles) {
  Cloth c;
  c.rows = c.cols = size;
  c.spacing = spacing;
  c.origin = origin;
  c.u = {1, 0, 0};
  c.v = {0, 0, 1};
  c.total_mass = mass;
  c.structural = {1500, 0.1};
  c.shear = {300, 0.05};
  c.bend = {5, 0.01};
  c.thickness = kTriangleThicknessFraction * spacing;  // the spheres model gets the triangles' default thickness
  c.self_collision = true;
  c.self_collision_model = triangles ? SelfCollisionModel::Triangles : SelfCollisionModel::Spheres;
  return c;
}

// Two 12 × 12 sheets of spacing 1 cm (thickness 2.5 mm), the upper one offset by half a
// spacing (its vertices over the lower one's square centres) and thrown down at 4 m/s:
// 8 mm a step, three thicknesses, so proximity alone cannot catch it.
Scene two_sheets(bool triangles) {
  Scene s = empty_scene(2e-3, 120, Integrator::ImplicitEuler);
  s.time.cg_tolerance = 1e-6;
  s.time.cg_max_iterations = 200;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.0, 0.5});
  s.cloths.push_back(triangles_sheet(12, 0.01, {-0.055, 0.003, -0.055}, 0.02, triangles));
  s.cloths.push_back(triangles_sheet(12, 0.01, {-0.05, 0.04, -0.05}, 0.02, triangles));
  return s;
}

struct SheetRun {
  std::int64_t worst_crossings = 0;  // most edge–triangle crossings between the sheets at one step
  double upper_top = 0;              // the upper sheet's highest point at the end
  double mean_gap = 0;               // mean height of the upper sheet over the lower one's, at the end
};

SheetRun drop_sheets(bool triangles, Precision precision) {
  const Scene scene = two_sheets(triangles);
  Scene expanded = scene;
  const ClothSurfaces surfaces = expand_cloths(expanded);
  std::vector<std::array<std::int64_t, 3>> lower, upper;
  for (std::size_t t = 0; t < surfaces.triangles.size(); ++t)
    (surfaces.cloth_of_triangle[t] == 0 ? lower : upper).push_back(surfaces.triangles[t]);
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.precision = precision;
  Simulation sim(scene, o);
  std::vector<std::int64_t> ids;
  std::vector<Vec3> v;
  const std::int64_t n = scene.cloths[0].vertex_count();
  for (std::int64_t id = n; id < 2 * n; ++id) {
    ids.push_back(id);
    v.push_back({0, -4, 0});
  }
  sim.set_velocities(ids, v);
  SheetRun run;
  std::vector<Vec3> x;
  while (!sim.done()) {
    sim.advance();
    const ParticleSnapshot p = sim.particles();
    x.assign(p.positions.begin(), p.positions.end());
    run.worst_crossings = std::max(run.worst_crossings, testing::count_crossings(x, lower, upper) +
                                                            testing::count_crossings(x, upper, lower));
  }
  run.upper_top = -1e9;
  for (std::int64_t id = 0; id < 2 * n; ++id) {
    const double y = x[static_cast<std::size_t>(id)][1];
    if (id >= n) run.upper_top = std::max(run.upper_top, y);
    run.mean_gap += (id >= n ? y : -y) / static_cast<double>(n);
  }
  return run;
}

class ClothTriangleCollision : public ::testing::TestWithParam<Precision> {};

TEST_P(ClothTriangleCollision, SheetsThrownOntoEachOtherNeverCrossAndRestApart) {
  const SheetRun tri = drop_sheets(true, GetParam());
  EXPECT_EQ(tri.worst_crossings, 0) << "an edge of one sheet went through a triangle of the other";
  EXPECT_LT(tri.upper_top, 0.02) << "the upper sheet came down onto the lower one";
  EXPECT_GT(tri.mean_gap, 0.5 * kTriangleThicknessFraction * 0.01) << "and rests on it";
  // The spheres model at the same thickness: the upper sheet's vertices fall between the
  // lower one's (8 mm a step against 2.5 mm spheres). Shown, not asserted.
  const SheetRun spheres = drop_sheets(false, GetParam());
  RecordProperty("spheres_worst_crossings", std::to_string(spheres.worst_crossings));
  RecordProperty("spheres_mean_gap_mm", std::to_string(1e3 * spheres.mean_gap));
  std::printf("worst step's edge-triangle crossings between the sheets / final mean gap: triangles %lld / %.2f mm, "
              "spheres %lld / %.2f mm\n",
              static_cast<long long>(tri.worst_crossings), 1e3 * tri.mean_gap,
              static_cast<long long>(spheres.worst_crossings), 1e3 * spheres.mean_gap);
}

// One sheet folded onto itself (tests/fold_check.hpp's half-closed book, 10 × 21, spacing
// 2 cm, triangles model at its default h = 5 mm): at no step does an edge of the sheet pass
// through one of its own triangles (pairs sharing a vertex aside), and it did fold.
TEST_P(ClothTriangleCollision, SheetFoldedOntoItselfNeverCrossesItself) {
  constexpr std::int64_t rows = 10, cols = 21, hinge = 11;
  Scene s = empty_scene(4e-3, 100, Integrator::ImplicitEuler);
  s.time.cg_tolerance = 1e-6;
  s.time.cg_max_iterations = 200;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.0, 0.5});
  Cloth c = testing::folded_sheet(rows, cols, hinge, 30, true);
  c.self_collision_model = SelfCollisionModel::Triangles;
  s.cloths.push_back(c);
  Scene expanded = s;
  const ClothSurfaces surfaces = expand_cloths(expanded);
  const double h = triangle_collision_thickness(c);
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.precision = GetParam();
  Simulation sim(s, o);
  std::int64_t worst = 0, most_landed = 0;
  std::vector<Vec3> x;
  while (!sim.done()) {
    sim.advance();
    const ParticleSnapshot p = sim.particles();
    x.assign(p.positions.begin(), p.positions.end());
    worst = std::max(worst, testing::count_crossings(x, surfaces.triangles, surfaces.triangles));
    most_landed = std::max(most_landed, testing::landed_on_the_other_half(p, cols, hinge, 4 * h));
  }
  EXPECT_EQ(worst, 0) << "an edge went through a triangle of the same sheet";
  const std::int64_t upper = rows * (cols - hinge - 3);
  EXPECT_GE(most_landed, upper * 9 / 10) << "of " << upper << ": the sheet did not fold onto itself";
}

// The sweep's start is the state a step begins from, so a state saved between steps and
// restored continues bit for bit (the checkpoint holds no extra positions).
TEST(ClothTriangleCollisionState, RestoredRunContinuesBitForBit) {
  RunOptions o;
  o.backend = BackendKind::Cpu;
  const Scene scene = two_sheets(true);
  auto thrown = [&](Simulation& sim) {
    std::vector<std::int64_t> ids;
    std::vector<Vec3> v;
    for (std::int64_t id = 144; id < 288; ++id) {
      ids.push_back(id);
      v.push_back({0, -4, 0});
    }
    sim.set_velocities(ids, v);
  };
  Simulation a(scene, o);
  thrown(a);
  for (int k = 0; k < 4; ++k) a.advance();  // just before the first contacts and impacts (steps 5 to 9)
  const std::string saved = a.save_state();
  Simulation b(scene, o);
  b.restore_state(saved);
  for (int k = 0; k < 10; ++k) {
    a.advance();
    b.advance();
    ASSERT_EQ(a.particles().positions, b.particles().positions) << "step " << a.step_index();
    ASSERT_EQ(a.particles().velocities, b.particles().velocities) << "step " << a.step_index();
  }
}

// A cloth of two loose triangles: one pinned (the target, 10 cm across), one flying at it
// at 100 m/s (10 cm a step): its leading vertex would cross the target in the first step.
Scene bullet_scene(bool collide) {
  Scene s = empty_scene(1e-3, 10, Integrator::SymplecticEuler);
  s.gravity = {0, 0, 0};
  Cloth c;
  c.mesh_path = "bullet (built in the test)";
  c.mesh_vertices = {{-0.05, -0.05, 0}, {0.1, -0.05, 0}, {-0.05, 0.1, 0},  // target, z = 0
                     {0.0, 0.0, 0.05}, {0.0, 0.01, 0.06}, {0.01, 0.0, 0.06}};  // bullet, tip 5 cm in front
  c.mesh_triangles = {{0, 1, 2}, {3, 4, 5}};
  c.pins = {0, 1, 2};
  c.total_mass = 6e-3;
  c.structural = {1, 0};
  c.thickness = 1e-3;
  c.self_collision = collide;
  c.self_collision_model = SelfCollisionModel::Triangles;
  c.self_collision_thickness = 1e-3;
  s.cloths.push_back(c);
  return s;
}

TEST_P(ClothTriangleCollision, VertexShotAtAThinTriangleStopsInTheStepItWouldCross) {
  RunOptions o;
  o.backend = BackendKind::Cpu;
  o.precision = GetParam();
  auto launch = [&](bool collide) {
    auto sim = std::make_unique<Simulation>(bullet_scene(collide), o);
    sim->set_velocities({3, 4, 5}, {{0, 0, -100}, {0, 0, -100}, {0, 0, -100}});
    return sim;
  };
  const auto free_flight = launch(false);
  free_flight->advance();
  ASSERT_LT(free_flight->particles().positions[3][2], 0.0) << "without collision the tip crosses in step 1";
  const auto sim = launch(true);
  sim->advance();
  const ParticleSnapshot p = sim->particles();
  EXPECT_GT(p.positions[3][2], 0.0) << "stopped in the step it would cross";
  EXPECT_GE(p.velocities[3][2], -1e-6) << "its approach removed";
  testing::run_to_end(*sim);
  for (int k = 3; k < 6; ++k) EXPECT_GT(sim->particles().positions[k][2], 0.0) << k;
}

// The collision pass alone (one call on a state full of contacts and impacts, no pins)
// conserves Σ m v: each impulse is J along n with weights summing to zero.
TEST_P(ClothTriangleCollision, CollisionPassConservesMomentum) {
  Scene scene = two_sheets(true);
  const ClothSurfaces surfaces = expand_cloths(scene);
  SystemLayout layout = build_system(scene, GetParam());
  attach_cloth_triangle_collision(surfaces, layout.slot_of_id, layout.desc);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Real4> start = layout.initial_state;
  const std::int64_t n = layout.capacity, per_sheet = scene.cloths[0].vertex_count();
  for (std::int64_t id = 0; id < 2 * per_sheet; ++id) {
    const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(id)]);
    if (id >= per_sheet) start[slot][1] = 0.006;  // 3 mm above the lower sheet: within the thickness
    for (int k = 0; k < 3; ++k) start[slot][static_cast<std::size_t>(k)] += 0.002 * u(rng);
    start[slot][3] = 1.0 / (1e-4 * (1.5 + u(rng)));  // unequal masses
    auto& v = start[static_cast<std::size_t>(n) + slot];
    v = {u(rng), (id >= per_sheet ? -3.0 : 1.0) + u(rng), u(rng), 1.0};
  }
  const auto backend = make_cpu_backend(GetParam());
  backend->initialize(layout.desc);
  auto state = backend->allocate(2 * n);
  backend->upload(*state, start);
  backend->resolve_cloth_triangle_collisions(*state, 2e-3);
  std::vector<Real4> end;
  backend->download(*state, end);
  double p0[3] = {0, 0, 0}, p1[3] = {0, 0, 0}, scale = 0, changed = 0;
  for (std::int64_t id = 0; id < 2 * per_sheet; ++id) {
    const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(id)]);
    const double m = 1.0 / start[slot][3];
    for (int k = 0; k < 3; ++k) {
      p0[k] += m * start[static_cast<std::size_t>(n) + slot][static_cast<std::size_t>(k)];
      p1[k] += m * end[static_cast<std::size_t>(n) + slot][static_cast<std::size_t>(k)];
      scale += m * std::fabs(start[static_cast<std::size_t>(n) + slot][static_cast<std::size_t>(k)]);
      changed += m * std::fabs(end[static_cast<std::size_t>(n) + slot][static_cast<std::size_t>(k)] -
                               start[static_cast<std::size_t>(n) + slot][static_cast<std::size_t>(k)]);
    }
  }
  EXPECT_GT(changed, 0.1 * scale) << "the pass should have changed the velocities a lot";
  const double tol = (GetParam() == Precision::Float32 ? 1e-5 : 1e-12) * scale;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(p1[k], p0[k], tol) << k;
}

// The impact zones alone (no impulse passes): the two flat layers' paths cross (the upper
// sheet ends 3 mm under the lower one, from 7 mm over it at x − dt v), and the zones leave
// every upper vertex over its lower neighbour, with Σ m v kept (a zone moves by its
// mass-weighted mean displacement).
TEST(ClothTriangleCollisionZones, ZonesAloneKeepTheLayersApart) {
  Scene scene = two_sheets(true);
  const ClothSurfaces surfaces = expand_cloths(scene);
  SystemLayout layout = build_system(scene, Precision::Float64);
  attach_cloth_triangle_collision(surfaces, layout.slot_of_id, layout.desc);
  layout.desc.cloth_triangles.ccd_passes = 0;
  const std::int64_t n = layout.capacity, vertices = 2 * scene.cloths[0].vertex_count();
  const double dt = 2e-3;
  std::vector<Real4> start = layout.initial_state;
  std::vector<Vec3> x0(static_cast<std::size_t>(vertices)), x1(x0.size());
  for (std::int64_t id = 0; id < vertices; ++id) {
    const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(id)]);
    const bool upper = id >= vertices / 2;
    start[slot][1] = upper ? 0.001 : 0.004;  // the upper sheet ends 3 mm under the lower
    start[static_cast<std::size_t>(n) + slot] = {0, upper ? -4.0 : 1.0, 0, 1};
    for (int k = 0; k < 3; ++k) {
      x1[static_cast<std::size_t>(id)][k] = start[slot][static_cast<std::size_t>(k)];
      x0[static_cast<std::size_t>(id)][k] = start[slot][static_cast<std::size_t>(k)] -
                                            dt * start[static_cast<std::size_t>(n) + slot][static_cast<std::size_t>(k)];
    }
  }
  ASSERT_EQ(testing::count_crossings(x0, surfaces.triangles, surfaces.triangles), 0) << "the start is clean";
  const auto backend = make_cpu_backend(Precision::Float64);
  backend->initialize(layout.desc);
  auto state = backend->allocate(2 * n);
  backend->upload(*state, start);
  backend->resolve_cloth_triangle_collisions(*state, dt);
  std::vector<Real4> end;
  backend->download(*state, end);
  const auto& report = dynamic_cast<const reference::CpuBackend<double>&>(*backend).triangle_collision_report();
  EXPECT_GT(report.zone_rounds, 0);
  EXPECT_EQ(report.unresolved, 0);
  double p0 = 0, p1 = 0;
  for (std::int64_t id = 0; id < vertices; ++id) {
    const auto slot = static_cast<std::size_t>(layout.slot_of_id[static_cast<std::size_t>(id)]);
    const bool upper = id >= vertices / 2;
    p0 += start[static_cast<std::size_t>(n) + slot][1] / start[slot][3];
    p1 += end[static_cast<std::size_t>(n) + slot][1] / start[slot][3];
    if (upper) {
      const std::size_t below = layout.slot_of_id[static_cast<std::size_t>(id - vertices / 2)];
      EXPECT_GT(end[slot][1], end[below][1] - 1e-12) << "upper vertex " << id << " ended under the lower sheet";
    }
  }
  EXPECT_NEAR(p1, p0, 1e-12 * std::fabs(p0));
}

INSTANTIATE_TEST_SUITE_P(Precisions, ClothTriangleCollision, ::testing::Values(Precision::Float64, Precision::Float32),
                         [](const ::testing::TestParamInfo<Precision>& p) { return std::string(to_string(p.param)); });

// ---- scene contract ------------------------------------------------------------------

const std::string kClothBase = R"({"name": "t", "time": {"dt": 0.001, "steps": 1},
  "cloth": [{"grid": {"rows": 3, "cols": 3, "spacing": 0.02}, "total_mass": 0.1,
             "structural": {"stiffness": 100})";

std::string scene_error(const std::string& text) {
  try {
    parse_scene(text);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

TEST(ClothTriangleCollisionScene, ModelsAndThickness) {
  const Cloth plain = parse_scene(kClothBase + R"(, "self_collision": true}]})").cloths[0];
  EXPECT_TRUE(plain.self_collision);
  EXPECT_EQ(plain.self_collision_model, SelfCollisionModel::Spheres) << "true keeps meaning spheres";
  const Cloth tri = parse_scene(kClothBase + R"(, "self_collision": {"model": "triangles"}}]})").cloths[0];
  EXPECT_TRUE(tri.self_collision);
  EXPECT_EQ(tri.self_collision_model, SelfCollisionModel::Triangles);
  EXPECT_DOUBLE_EQ(triangle_collision_thickness(tri), kTriangleThicknessFraction * 0.02);
  const Cloth thick =
      parse_scene(kClothBase + R"(, "self_collision": {"model": "triangles", "thickness": 0.003}}]})").cloths[0];
  EXPECT_DOUBLE_EQ(triangle_collision_thickness(thick), 0.003);
  EXPECT_EQ(parse_scene(kClothBase + R"(, "self_collision": {"model": "spheres"}}]})").cloths[0].self_collision_model,
            SelfCollisionModel::Spheres);
}

TEST(ClothTriangleCollisionScene, BadValuesNameTheirPath) {
  EXPECT_NE(scene_error(kClothBase + R"(, "self_collision": {"model": "cubes"}}]})").find("cloth[0].self_collision.model"),
            std::string::npos);
  EXPECT_NE(scene_error(kClothBase + R"(, "self_collision": {"model": "triangles", "thikness": 1}}]})")
                .find("cloth[0].self_collision"),
            std::string::npos);
  EXPECT_NE(scene_error(kClothBase + R"(, "self_collision": {"model": "triangles", "thickness": -1}}]})")
                .find("cloth[0].self_collision.thickness"),
            std::string::npos);
  EXPECT_NE(scene_error(kClothBase + R"(, "self_collision": {"model": "spheres", "thickness": 0.01}}]})")
                .find("is for \"model\": \"triangles\""),
            std::string::npos);
  EXPECT_NE(scene_error(kClothBase + R"(, "self_collision": {}}]})").find("cloth[0].self_collision.model"),
            std::string::npos);
  EXPECT_NE(scene_error(kClothBase + R"(, "self_collision": 1}]})").find("cloth[0].self_collision"), std::string::npos);
}

// The device backends do not have the triangles model: a clear refusal naming the cpu backend.
TEST(ClothTriangleCollisionScene, DevicesRefuseWithTheCpuBackendNamed) {
  for (BackendKind b : {BackendKind::OpenCL, BackendKind::Cuda}) {
    if (!testing::unavailable_reason(b).empty()) continue;
    RunOptions o;
    o.backend = b;
    try {
      Simulation sim(two_sheets(true), o);
      ADD_FAILURE() << to_string(b) << " accepted the triangles model";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::BadInput);
      EXPECT_NE(std::string(e.what()).find("--backend cpu"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace drape
