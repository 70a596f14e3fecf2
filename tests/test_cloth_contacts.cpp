// Cloth against free particles (issue 4, Collisions; ContactDesc::cloth_begin/cloth_end)
// on every backend × precision: the grid finds exactly the brute-force cloth–particle
// pairs and counts them; DEM forces obey Newton's third law; a sphere dropped on a
// pinned cloth stops on it (dem with symplectic and implicit Euler, impulse), deflects
// it, gains no energy, and at rest the contact force carries its weight (m g); backends
// agree with cpu over a short horizon; the scene key and the stage list.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "backends/registry.hpp"
#include "contact_helpers.hpp"
#include "drape/scene_io.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

class ClothContactTest : public BackendTest {};

constexpr double kThickness = 0.01;  // contact radius of a vertex: half of it

// An n × n horizontal cloth at height y (rows along z), pinned at its four corners
// (pinned = false: free), spacing h.
Cloth flat_cloth(std::int64_t n, double h, double y, bool pinned) {
  Cloth c;
  c.rows = c.cols = n;
  c.spacing = h;
  const double half = 0.5 * h * double(n - 1);
  c.origin = {-half, y, -half};
  c.u = {1, 0, 0};
  c.v = {0, 0, 1};
  c.total_mass = 0.1;
  c.structural = {2000, 0.5};
  c.shear = {500, 0.1};
  c.bend = {50, 0.01};
  c.thickness = kThickness;
  if (pinned) c.pins = {0, n - 1, n * (n - 1), n * n - 1};
  return c;
}

// A backend initialised with a scene's system (cloths expanded, cloth contacts on), for
// operator-level tests.
struct Built {
  Scene scene;
  ClothSurfaces surfaces;
  SystemLayout layout;
  std::unique_ptr<Backend> backend;
};

Built build(BackendKind kind, Precision p, Scene scene) {
  Built b;
  b.scene = std::move(scene);
  b.surfaces = expand_cloths(b.scene);
  b.layout = build_system(b.scene, p);
  attach_cloth_contacts(b.surfaces, b.layout.slot_of_id, b.scene.contacts.cloth, b.layout.desc);
  b.backend = create_backend(kind, p);
  b.backend->initialize(b.layout.desc);
  return b;
}

// Per particle id: the force from derivative() (m (a − g)) at `state` (slot order of the
// layout), after the broad phase; pinned particles are left out.
struct Forces {
  std::map<std::int64_t, Vec3> by_id;
  std::int64_t contacts = 0;
  std::vector<std::array<std::int64_t, 2>> pairs;
};
Forces forces_at(Built& b, const std::vector<Real4>& state) {
  Backend& be = *b.backend;
  const std::int64_t n = b.layout.capacity;
  auto s = be.allocate(2 * n), d = be.allocate(2 * n);
  be.upload(*s, state);
  be.broad_phase(*s);
  Forces out;
  out.contacts = be.count_contacts(*s, &out.pairs);
  be.derivative(*s, *d);
  std::vector<Real4> x, a;
  std::vector<std::int64_t> ids;
  be.download(*s, x);
  be.download(*d, a);
  be.download_ids(ids);
  for (std::int64_t i = 0; i < n; ++i) {
    const double w = x[static_cast<std::size_t>(i)][3];
    if (ids[static_cast<std::size_t>(i)] < 0 || w == 0.0) continue;
    Vec3 f;
    for (int k = 0; k < 3; ++k)
      f[k] = (a[static_cast<std::size_t>(n + i)][k] - b.scene.gravity[k]) / w;
    out.by_id[ids[static_cast<std::size_t>(i)]] = f;
  }
  return out;
}

// A free cloth at rest (springs at their rest lengths: no spring force), no gravity, and
// spheres sunk into it at different depths with different velocities, none touching
// another sphere: every force is a cloth–particle contact force.
Scene third_law_scene(BroadPhase bp) {
  Scene s = contact_scene(ContactModel::Dem, 1e-4, 1);
  s.contacts.broad_phase = bp;
  s.contacts.friction = 0.3;
  s.cloths.push_back(flat_cloth(8, 0.03, 0.0, false));
  const double r = 0.02;
  s.particles.push_back(particles_at({{0.0, 0.008, 0.0}}, {{0.1, -0.3, 0.0}}, 0.05, r));  // on 4 vertices
  s.particles.push_back(particles_at({{0.051, -0.017, 0.032}}, {{0.0, 0.2, -0.1}}, 0.02, r));  // from below
  s.particles.push_back(particles_at({{-0.06, r + 0.5 * kThickness + 0.001, -0.06}}, {{0, 0, 0}}, 0.03, r));  // clear
  s.particles.push_back(particles_at({{-0.082, 0.004, 0.075}}, {{0.05, 0.0, 0.0}}, 0.01, 0.008));
  return s;
}

TEST_P(ClothContactTest, GridFindsTheBruteForcePairsAndForcesObeyNewtonsThirdLaw) {
  Forces grid, brute;
  Built g, bf;
  DRAPE_OR_SKIP(g = build(GetParam().backend, precision(), third_law_scene(BroadPhase::HashedGrid)));
  DRAPE_OR_SKIP(grid = forces_at(g, g.layout.initial_state));
  bf = build(GetParam().backend, precision(), third_law_scene(BroadPhase::BruteForce));
  brute = forces_at(bf, bf.layout.initial_state);

  // Pairs by host brute force: cloth vertex (ids 4..67) against each sphere (ids 0..3).
  std::vector<std::array<std::int64_t, 2>> expected;
  std::vector<Vec3> x;
  std::vector<double> r;
  for (const auto& grp : g.scene.particles)
    for (const auto& p : grp.positions) x.push_back(p), r.push_back(grp.radius);
  const std::int64_t spheres = 4;
  for (std::int64_t c = spheres; c < static_cast<std::int64_t>(x.size()); ++c)
    for (std::int64_t j = 0; j < spheres; ++j) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (x[c][k] - x[j][k]) * (x[c][k] - x[j][k]);
      const double rr = r[j] + 0.5 * r[c];
      if (d2 < rr * rr) expected.push_back({j, c});
    }
  std::sort(expected.begin(), expected.end());
  ASSERT_GE(expected.size(), 6u) << "the scene must have several cloth contacts";
  for (const auto& pr : expected) ASSERT_NE(pr[0], 2) << "sphere 2 must stay clear of the cloth";
  EXPECT_EQ(grid.pairs, expected);
  EXPECT_EQ(brute.pairs, expected);
  EXPECT_EQ(grid.contacts, static_cast<std::int64_t>(expected.size()));

  // Newton's third law: the forces on cloth and spheres cancel (each pair exactly; the
  // sums differ by the summation order's rounding only).
  Vec3 on_cloth{0, 0, 0}, on_spheres{0, 0, 0};
  double scale = 0;
  for (const auto& [id, f] : grid.by_id)
    for (int k = 0; k < 3; ++k) {
      (id < spheres ? on_spheres : on_cloth)[k] += f[k];
      scale += std::abs(f[k]);
    }
  const double tol = (is_float32() ? 1e-5 : 1e-12) * scale;
  ASSERT_GT(std::abs(on_spheres[1]), 1.0) << "the spheres are pushed";
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(on_cloth[k], -on_spheres[k], tol) << "axis " << k;
  // The sphere just clear of the cloth feels nothing; grid and brute force agree.
  EXPECT_EQ(grid.by_id.at(2), (Vec3{0, 0, 0}));
  for (const auto& [id, f] : grid.by_id)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f[k], brute.by_id.at(id)[k], tol) << "id " << id;
}

// A sphere dropped from just above the middle of a pinned cloth (11 × 11, 0.3 m wide).
Scene drop_scene(ContactModel model, Integrator integ, double dt, std::int64_t steps, double mass) {
  Scene s = contact_scene(model, dt, steps);
  s.time.integrator = integ;
  s.time.output_every = 50;
  s.gravity = {0, -9.81, 0};
  s.drag = 20.0;  // 1/s: damps the cloth's trampoline mode within the run (no force at rest)
  s.contacts.stiffness = 2e4;
  s.contacts.damping = 2;  // c dt / m_vertex = 0.5 at dt 2e-4: explicit damping stays well-behaved
  s.contacts.restitution = 0.1;
  s.contacts.iterations = 8;
  // Above the pocket between vertices (5, 5), (5, 6), (4, 5), (4, 6), where it comes to rest.
  s.particles.push_back(particles_at({{0.015, 0.08, -0.015}}, {{0, 0, 0}}, mass, 0.04));
  s.cloths.push_back(flat_cloth(11, 0.03, 0.0, true));
  return s;
}

struct DropCase {
  ContactModel model;
  Integrator integrator;
  double dt;
};

TEST_P(ClothContactTest, SphereDroppedOnAPinnedClothStopsOnItAndIsCarried) {
  const double m = 0.05, g = 9.81;
  // The cloth alone comes to rest sagging by its own weight; its centre vertex then sits at
  // sag_without_sphere.
  double sag_without_sphere = 0;
  {
    Scene alone = drop_scene(ContactModel::Dem, Integrator::SymplecticEuler, 2e-4, 2000, m);
    alone.particles[0].positions = {{0.5, 0.5, 0.5}};  // far away, pinned
    alone.particles[0].pinned = true;
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = std::make_unique<Simulation>(alone, options()));
    ParticleSnapshot q;
    DRAPE_OR_SKIP(q = run_to_end(*sim));
    for (std::size_t i = 0; i < q.ids.size(); ++i)
      if (q.ids[i] == 1 + 60) sag_without_sphere = q.positions[i][1];
  }
  for (const DropCase dc : {DropCase{ContactModel::Dem, Integrator::SymplecticEuler, 2e-4},
                            DropCase{ContactModel::Dem, Integrator::ImplicitEuler, 2e-4},
                            DropCase{ContactModel::Impulse, Integrator::SymplecticEuler, 2e-4}}) {
    SCOPED_TRACE(std::string(to_string(dc.model)) + " " + to_string(dc.integrator));
    const std::int64_t steps = static_cast<std::int64_t>(std::llround(0.6 / dc.dt));
    const Scene scene = drop_scene(dc.model, dc.integrator, dc.dt, steps, m);
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = std::make_unique<Simulation>(scene, options()));
    std::vector<double> mass{m};
    for (int k = 0; k < 121; ++k) mass.push_back(0.1 / 121);
    const ParticleSnapshot p0 = sim->particles();
    auto potential = [&](const ParticleSnapshot& p) {
      double e = 0;
      for (std::size_t i = 0; i < p.ids.size(); ++i) e += mass[static_cast<std::size_t>(p.ids[i])] * g * p.positions[i][1];
      return e;
    };
    const double e0 = potential(p0);
    ParticleSnapshot p;
    std::int64_t contacts = 0;
    while (!sim->done()) {
      DRAPE_OR_SKIP(sim->advance());
      if (!sim->frame_due()) continue;
      p = sim->particles();
      contacts = sim->stats().contacts;
      // Not through: the sphere's centre stays above every cloth vertex near it.
      double below = 1e9;
      for (std::size_t i = 0; i < p.ids.size(); ++i)
        if (p.ids[i] != 0 && std::hypot(p.positions[i][0], p.positions[i][2]) < 0.03)
          below = std::min(below, p.positions[i][1]);
      const Vec3& xs = p.positions[0];
      ASSERT_GT(xs[1], below) << "the sphere passed through the cloth at t = " << sim->time();
      // Energy: no more kinetic energy than the gravitational energy released.
      double ke = 0;
      for (std::size_t i = 0; i < p.ids.size(); ++i) {
        const auto& v = p.velocities[i];
        ke += 0.5 * mass[static_cast<std::size_t>(p.ids[i])] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      }
      ASSERT_LE(ke, e0 - potential(p) + 1e-2 * m * g * 0.04) << "energy from nowhere at t = " << sim->time();
    }
    // At rest on the cloth, near the middle (in the pocket between the vertices around
    // it), touching the vertices it rests on, and the cloth deflected under it.
    const auto& v = p.velocities[0];
    EXPECT_LT(std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 0.01) << "the sphere comes to rest (hit at ~0.5 m/s)";
    EXPECT_LT(std::abs(p.positions[0][0]), 0.03);
    EXPECT_LT(std::abs(p.positions[0][2]), 0.03);
    double nearest = 1e9, centre_y = 0;
    for (std::size_t i = 0; i < p.ids.size(); ++i) {
      if (p.ids[i] == 0) continue;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (p.positions[i][k] - p.positions[0][k]) * (p.positions[i][k] - p.positions[0][k]);
      nearest = std::min(nearest, std::sqrt(d2));
      if (p.ids[i] == 1 + 60) centre_y = p.positions[i][1];  // vertex (5, 5)
    }
    EXPECT_NEAR(nearest, 0.04 + 0.5 * kThickness, 5e-4) << "the sphere rests on the cloth's vertices";
    EXPECT_LT(centre_y, sag_without_sphere - 2e-3) << "the cloth sags under the sphere";
    EXPECT_EQ(contacts, 4) << "stats count the cloth–particle contacts: the 4 vertices of its pocket";
    if (dc.model != ContactModel::Dem) continue;
    // Closed form: at rest the cloth carries the sphere's weight, m g, through the
    // contact force; and the cloth takes exactly its opposite.
    Built b;
    b = build(GetParam().backend, precision(), scene);
    std::vector<Real4> state = b.layout.initial_state;
    const std::int64_t n = b.layout.capacity;
    for (std::size_t i = 0; i < p.ids.size(); ++i) {
      const auto slot = static_cast<std::size_t>(b.layout.slot_of_id[static_cast<std::size_t>(p.ids[i])]);
      for (int k = 0; k < 3; ++k) {
        state[slot][k] = p.positions[i][k];
        state[static_cast<std::size_t>(n) + slot][k] = p.velocities[i][k];
      }
    }
    const Forces f = forces_at(b, state);
    // The sphere's force is contact plus drag (m · drag · v, tiny at rest).
    const Vec3& fs = f.by_id.at(0);
    EXPECT_NEAR(fs[1], m * g, 0.03 * m * g) << "the contact force carries the weight";
    EXPECT_NEAR(fs[0], 0.0, 0.03 * m * g);
    EXPECT_NEAR(fs[2], 0.0, 0.03 * m * g);
  }
}

TEST_P(ClothContactTest, AgreesWithCpuOverAShortHorizon) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "the reference itself";
  for (ContactModel model : {ContactModel::Dem, ContactModel::Impulse}) {
    SCOPED_TRACE(to_string(model));
    Scene s = drop_scene(model, Integrator::SymplecticEuler, 1e-4, 400, 0.05);
    s.particles[0].velocities = {{0.1, -1.0, 0.05}};
    s.particles[0].positions = {{0.01, 0.05, -0.02}};  // touches after ~50 steps
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = std::make_unique<Simulation>(s, options()));
    ParticleSnapshot p;
    DRAPE_OR_SKIP(p = run_to_end(*sim));
    const ParticleSnapshot q = reference_run(s);
    ASSERT_EQ(p.ids, q.ids);
    EXPECT_GT(sim->stats().contacts, 0) << "the horizon includes the impact";
    const double tol = is_float32() ? 1e-4 : 1e-9;
    for (std::size_t i = 0; i < p.ids.size(); ++i)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(p.positions[i][k], q.positions[i][k], tol) << "id " << p.ids[i];
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ClothContactTest, ::testing::ValuesIn(all_backend_cases()), case_name);

// ---- the scene key ----------------------------------------------------------------------

const char* kClothContactScene = R"({
  "time": {"dt": 1e-4, "steps": 1},
  "particles": [{"positions": [[0, 0.05, 0]], "mass": 0.05, "radius": 0.04}],
  "cloth": [{"grid": {"rows": 3, "cols": 3, "spacing": 0.05, "origin": [0, 0, 0], "u": [1, 0, 0],
             "v": [0, 0, 1]}, "total_mass": 0.1, "structural": {"stiffness": 100, "damping": 0},
             "thickness": 0.01}],
  "contacts": {"model": "dem" CLOTH_KEY}
})";

std::string with_cloth_key(const std::string& key) {
  std::string s = kClothContactScene;
  s.replace(s.find(" CLOTH_KEY"), 10, key);
  return s;
}

bool has_cloth_stage(const Scene& scene) {
  RunOptions o;
  o.backend = BackendKind::Cpu;
  Simulation sim(scene, o);
  for (const auto& st : sim.stage_list())
    if (st.rfind("cloth contacts:", 0) == 0) return true;
  return false;
}

TEST(ClothContactScene, OnByDefaultOffWithFalseAndStrictAboutTheType) {
  EXPECT_TRUE(parse_scene(with_cloth_key("")).contacts.cloth);
  EXPECT_TRUE(has_cloth_stage(parse_scene(with_cloth_key(""))));
  const Scene off = parse_scene(with_cloth_key(R"(, "cloth": false)"));
  EXPECT_FALSE(off.contacts.cloth);
  EXPECT_FALSE(has_cloth_stage(off));
  try {
    parse_scene(with_cloth_key(R"(, "cloth": 1)"));
    FAIL() << "a number for contacts.cloth must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cloth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("true or false"), std::string::npos) << e.what();
  }
}

}  // namespace
