// Sphere–sphere contacts on every backend × precision: two-body impacts against closed
// forms (momentum, restitution, friction), Newton's cradle, pinned spheres, a small pile
// in a box, determinism, backends against cpu, and no grid without contacts.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_helpers.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

class ContactTest : public BackendTest {};

std::unique_ptr<Simulation> make(const Scene& s, const RunOptions& o) { return std::make_unique<Simulation>(s, o); }

// Two spheres overlapping slightly at t = 0 with given velocities; one tiny step, so the
// contact normal is exactly x and the impulse is the closed form.
Scene pair_scene(double e, double mu, Vec3 v1, Vec3 v2, double m1, double m2) {
  Scene s = contact_scene(ContactModel::Impulse, 1e-9, 1);
  s.contacts.restitution = e;
  s.contacts.friction = mu;
  s.particles.push_back(particles_at({{0, 0, 0}}, {v1}, m1, 0.1));
  s.particles.push_back(particles_at({{0.199, 0, 0}}, {v2}, m2, 0.1));
  return s;
}

TEST_P(ContactTest, HeadOnImpactConservesMomentumAndScalesNormalEnergyByESquared) {
  for (double e : {1.0, 0.5, 0.0}) {
    SCOPED_TRACE(e);
    const double m1 = 1.0, m2 = 3.0;
    const Vec3 v1{2.0, 0, 0}, v2{-0.5, 0, 0};
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = make(pair_scene(e, 0.0, v1, v2, m1, m2), options()));
    ParticleSnapshot p;
    DRAPE_OR_SKIP(p = run_to_end(*sim));
    const double tol = is_float32() ? 1e-5 : 1e-12;
    const double p0 = m1 * v1[0] + m2 * v2[0];
    EXPECT_NEAR(m1 * p.velocities[0][0] + m2 * p.velocities[1][0], p0, tol * 10);
    const double rel0 = v1[0] - v2[0], rel1 = p.velocities[0][0] - p.velocities[1][0];
    EXPECT_NEAR(rel1, -e * rel0, tol * 10);
    // Energy of the relative normal motion scales by e².
    const double mu = m1 * m2 / (m1 + m2);
    EXPECT_NEAR(0.5 * mu * rel1 * rel1, e * e * 0.5 * mu * rel0 * rel0, tol * 10);
    if (e == 1.0) {
      EXPECT_NEAR(kinetic(p, {m1, m2}), 0.5 * m1 * 4.0 + 0.5 * m2 * 0.25, tol * 10);
    }
    // The overlap was pushed apart.
    EXPECT_GE(p.positions[1][0] - p.positions[0][0], 0.2 * (1 - 1e-6));
  }
}

TEST_P(ContactTest, ObliqueImpactWithFrictionMatchesClosedForm) {
  const double e = 0.8, m1 = 1.0, m2 = 2.0, w = 1.0 / m1 + 1.0 / m2;
  const Vec3 v1{1.0, 0.6, 0.0}, v2{0, 0, 0};
  for (double mu : {0.1, 5.0}) {  // sliding, sticking
    SCOPED_TRACE(mu);
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = make(pair_scene(e, mu, v1, v2, m1, m2), options()));
    ParticleSnapshot p;
    DRAPE_OR_SKIP(p = run_to_end(*sim));
    const double jn = (1 + e) * 1.0 / w;
    const double jt = std::min(mu * jn, 0.6 / w);
    const double tol = is_float32() ? 1e-5 : 1e-7;  // the step moves them by 1e-9
    EXPECT_NEAR(p.velocities[0][0], 1.0 - jn / m1, tol);
    EXPECT_NEAR(p.velocities[0][1], 0.6 - jt / m1, tol);
    EXPECT_NEAR(p.velocities[1][0], jn / m2, tol);
    EXPECT_NEAR(p.velocities[1][1], jt / m2, tol);
  }
}

TEST_P(ContactTest, NewtonsCradlePassesMomentumDownTheLine) {
  Scene s = contact_scene(ContactModel::Impulse, 1e-4, 2000);
  s.contacts.restitution = 1.0;
  s.contacts.friction = 0.0;
  const double r = 0.05;
  for (int k = 0; k < 5; ++k)
    s.particles.push_back(particles_at({{k * (2 * r + 1e-4), 0, 0}}, {{k == 0 ? 1.0 : 0.0, 0, 0}}, 0.2, r));
  // Ball 0 starts moving towards the others.
  std::unique_ptr<Simulation> sim;
  DRAPE_OR_SKIP(sim = make(s, options()));
  ParticleSnapshot p;
  DRAPE_OR_SKIP(p = run_to_end(*sim));
  const double tol = is_float32() ? 1e-4 : 1e-9;
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(p.velocities[k][0], 0.0, tol) << "ball " << k;
  EXPECT_NEAR(p.velocities[4][0], 1.0, tol);
}

TEST_P(ContactTest, PinnedSphereDoesNotMoveAndReflects) {
  Scene s = contact_scene(ContactModel::Impulse, 1e-3, 200);
  s.contacts.restitution = 0.5;
  s.particles.push_back(particles_at({{0, 0, 0}}, {}, 1.0, 0.1, true));
  s.particles.push_back(particles_at({{0.3, 0, 0}}, {{-1.0, 0, 0}}, 1.0, 0.1));
  std::unique_ptr<Simulation> sim;
  DRAPE_OR_SKIP(sim = make(s, options()));
  ParticleSnapshot p;
  DRAPE_OR_SKIP(p = run_to_end(*sim));
  EXPECT_EQ(p.positions[0][0], 0.0);
  EXPECT_EQ(p.velocities[0][0], 0.0);
  EXPECT_NEAR(p.velocities[1][0], 0.5, is_float32() ? 1e-5 : 1e-12);
}

TEST_P(ContactTest, DemPairConservesMomentumAndNearlyEnergyWithoutDamping) {
  Scene s = contact_scene(ContactModel::Dem, 1e-5, 4000);
  s.contacts.stiffness = 1e5;
  s.contacts.damping = 0.0;
  s.contacts.friction = 0.0;
  s.particles.push_back(particles_at({{0, 0, 0}}, {{1.0, 0.1, 0}}, 1.0, 0.1));
  s.particles.push_back(particles_at({{0.25, 0.01, 0}}, {{-1.0, 0, 0}}, 2.0, 0.1));
  std::unique_ptr<Simulation> sim;
  DRAPE_OR_SKIP(sim = make(s, options()));
  ParticleSnapshot p;
  DRAPE_OR_SKIP(p = run_to_end(*sim));
  const double tol = is_float32() ? 1e-5 : 1e-12;
  EXPECT_NEAR(p.velocities[0][0] + 2.0 * p.velocities[1][0], 1.0 - 2.0, tol);
  EXPECT_NEAR(p.velocities[0][1] + 2.0 * p.velocities[1][1], 0.1, tol);
  const double k0 = 0.5 * (1.0 + 0.01) + 0.5 * 2.0;
  EXPECT_NEAR(kinetic(p, {1.0, 2.0}), k0, 0.01 * k0);
  EXPECT_GT(p.positions[1][0] - p.positions[0][0], 0.2) << "they bounced apart";
}

Scene pile_scene(ContactModel model, int n_side, std::int64_t steps) {
  Scene s = empty_scene(1e-3, steps, Integrator::SymplecticEuler);
  s.contacts.enabled = true;
  s.contacts.model = model;
  s.contacts.stiffness = 2e3;
  s.contacts.damping = 2.0;
  s.contacts.restitution = 0.3;
  s.contacts.friction = 0.2;
  const double r = 0.01;
  ParticleGroup g;
  g.mass = 0.005;
  g.radius = r;
  for (int i = 0; i < n_side; ++i)
    for (int j = 0; j < n_side; ++j)
      for (int k = 0; k < n_side; ++k)
        g.positions.push_back({-0.05 + 2.2 * r * i + 0.001 * (j % 2), 0.02 + 2.2 * r * k, -0.05 + 2.2 * r * j});
  s.particles.push_back(g);
  add_open_box(s, 0.08, 0.2, 0.3, 0.1);
  return s;
}

TEST_P(ContactTest, SmallPileInABoxSettlesWithoutEscapeOrDeepOverlap) {
  for (ContactModel model : {ContactModel::Dem, ContactModel::Impulse}) {
    SCOPED_TRACE(to_string(model));
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = make(pile_scene(model, 6, 1500), options()));
    ParticleSnapshot p;
    DRAPE_OR_SKIP(p = run_to_end(*sim));
    ASSERT_EQ(p.ids.size(), 216u);
    double max_speed = 0;
    for (std::size_t i = 0; i < p.ids.size(); ++i) {
      const auto& x = p.positions[i];
      EXPECT_GE(x[1], 0.01 * 0.9);
      EXPECT_LE(std::abs(x[0]), 0.08 - 0.009);
      EXPECT_LE(std::abs(x[2]), 0.08 - 0.009);
      const auto& v = p.velocities[i];
      max_speed = std::max(max_speed, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    }
    EXPECT_LT(max_speed, 0.2) << "the pile comes (nearly) to rest";
    double worst = 0;
    for (std::size_t i = 0; i < p.ids.size(); ++i)
      for (std::size_t j = i + 1; j < p.ids.size(); ++j) {
        double d2 = 0;
        for (int k = 0; k < 3; ++k) d2 += (p.positions[i][k] - p.positions[j][k]) * (p.positions[i][k] - p.positions[j][k]);
        worst = std::max(worst, 0.02 - std::sqrt(d2));
      }
    // DEM overlaps by m g / k per layer (~0.02 mm here); impulse pushes apart.
    EXPECT_LT(worst, 0.2 * 0.01) << "deepest overlap";
  }
}

TEST_P(ContactTest, RerunsAreBitwiseIdentical) {
  std::vector<ParticleSnapshot> runs;
  for (int k = 0; k < 2; ++k) {
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = make(pile_scene(ContactModel::Dem, 5, 300), options()));
    ParticleSnapshot p;
    DRAPE_OR_SKIP(p = run_to_end(*sim));
    runs.push_back(p);
  }
  EXPECT_EQ(runs[0].ids, runs[1].ids);
  EXPECT_EQ(runs[0].positions, runs[1].positions);
  EXPECT_EQ(runs[0].velocities, runs[1].velocities);
}

TEST_P(ContactTest, AgreesWithCpuOverAShortHorizon) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "the reference itself";
  for (ContactModel model : {ContactModel::Dem, ContactModel::Impulse}) {
    SCOPED_TRACE(to_string(model));
    const Scene s = pile_scene(model, 4, 50);
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = make(s, options()));
    ParticleSnapshot p;
    DRAPE_OR_SKIP(p = run_to_end(*sim));
    const ParticleSnapshot q = reference_run(s);
    ASSERT_EQ(p.ids, q.ids);
    const double tol = is_float32() ? 1e-4 : 1e-9;
    for (std::size_t i = 0; i < p.ids.size(); ++i)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(p.positions[i][k], q.positions[i][k], tol);
  }
}

TEST_P(ContactTest, ContactsCountedInStats) {
  std::unique_ptr<Simulation> sim;
  DRAPE_OR_SKIP(sim = make(pile_scene(ContactModel::Dem, 4, 400), options()));
  DRAPE_OR_SKIP(while (!sim->done()) sim->advance());
  EXPECT_GT(sim->stats().contacts, 20) << "a settled pile of 64 spheres touches";
}

TEST_P(ContactTest, EmittersKeepIdsAndLiveCountsWithContacts) {
  // The same emitters with and without contacts: the same ids live at every frame.
  auto scene = [](bool contacts) {
    Scene s = empty_scene(1e-3, 600, Integrator::SymplecticEuler);
    s.time.output_every = 1;
    Emitter e;
    e.position = {0, 0.5, 0};
    e.speed = 1.0;
    e.spread_deg = 30;
    e.rate = 200;
    e.lifetime = 0.4;
    e.max_particles = 50;
    e.mass = 0.01;
    e.radius = 0.005;
    e.seed = 3;
    s.emitters.push_back(e);
    e.rate = 120;
    e.lifetime = 0.25;
    e.max_particles = 40;
    e.seed = 4;
    s.emitters.push_back(e);
    s.particles.push_back(particles_at({{0, -1, 0}}, {}, 1.0, 0.01));
    s.contacts.enabled = contacts;
    return s;
  };
  Simulation plain(scene(false), options());
  std::unique_ptr<Simulation> with;
  DRAPE_OR_SKIP(with = make(scene(true), options()));
  while (!plain.done()) {
    plain.advance();
    DRAPE_OR_SKIP(with->advance());
    ParticleSnapshot a = plain.particles(), b;
    DRAPE_OR_SKIP(b = with->particles());
    ASSERT_EQ(a.ids, b.ids) << "step " << plain.step_index();
  }
}

TEST(ContactStages, NoContactsBuildsNoGrid) {
  Scene s = empty_scene(1e-3, 1, Integrator::SymplecticEuler);
  s.particles.push_back(particles_at({{0, 0, 0}, {0.01, 0, 0}}, {}, 1.0, 0.1));
  RunOptions o;
  o.backend = BackendKind::Cpu;
  auto has_broad = [](const Simulation& sim) {
    for (const auto& st : sim.stage_list())
      if (st.rfind("broad phase", 0) == 0) return true;
    return false;
  };
  Simulation without(s, o);
  EXPECT_FALSE(has_broad(without));
  s.contacts.enabled = true;
  Simulation with(s, o);
  EXPECT_TRUE(has_broad(with));
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ContactTest, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
