// contacts.skin: the broad phase keeps its grid over several steps and rebuilds it only
// when a particle may have moved half the margin by which the cells exceed the largest
// diameter (Verlet-list style). On every backend × precision:
//   - Backend::max_motion against the same maxima computed on the host (dead slots left
//     out, NaN as +infinity);
//   - a pile falling into a box, both contact models, the grid rebuilt in fewer than half
//     the steps: with dem, at every frame the contact count lies between the brute-force
//     counts of the snapshot (pairs surely and possibly closer than ri + rj, a rounding
//     band apart), so the kept grid misses no pair; with impulse (counted before the
//     projection, so not comparable with the snapshot) no pair of the snapshot overlaps
//     deeper than a fifth of a radius (a missed pair would not be pushed apart);
//   - the same pile with and without the skin agrees over a short horizon (the pair sets
//     are the same; only the order of the force sums differs).
// Bitwise resume of a skin run: test_checkpoint.cpp. The scene key's errors:
// test_scene_parse.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "backends/registry.hpp"
#include "contact_helpers.hpp"
#include "pipeline/system_builder.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

class GridSkinTest : public BackendTest {};

constexpr double kRadius = 0.01;

// 5 × 5 × side spheres of radius 1 cm, 2.3 cm apart and jittered, falling into a box of
// five planes onto the floor: contacts from the first layer's landing on, ever more.
Scene falling_pile(ContactModel model, double skin, std::int64_t steps, std::int64_t output_every) {
  Scene s = contact_scene(model, 2e-4, steps);
  s.gravity = {0, -9.81, 0};
  s.time.output_every = output_every;
  s.contacts.stiffness = 2e4;
  s.contacts.damping = 1.0;
  s.contacts.friction = 0.2;
  s.contacts.restitution = 0.4;
  s.contacts.skin = skin;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> jitter(-0.002, 0.002), vel(-0.3, 0.3);
  std::vector<Vec3> x, v;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 5; ++k) {
        x.push_back({-0.046 + 0.023 * i + jitter(rng), 0.0105 + 0.023 * j + jitter(rng), -0.046 + 0.023 * k + jitter(rng)});
        v.push_back({vel(rng), vel(rng) - 0.5, vel(rng)});
      }
  s.particles.push_back(particles_at(x, v, 0.004, kRadius));
  add_open_box(s, 0.065, 0.3, 0.2, 0.2);
  return s;
}

struct BruteForce {
  std::int64_t surely = 0, possibly = 0;  // pairs closer than (ri + rj)(1 ∓ band)
  double deepest = 0.0;                   // largest ri + rj − |xi − xj|
};

BruteForce brute_force(const ParticleSnapshot& p, double band) {
  BruteForce out;
  for (std::size_t i = 0; i < p.ids.size(); ++i)
    for (std::size_t j = i + 1; j < p.ids.size(); ++j) {
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (p.positions[i][k] - p.positions[j][k]) * (p.positions[i][k] - p.positions[j][k]);
      const double reach = p.radii[i] + p.radii[j];
      out.surely += d2 < reach * reach * (1 - band) * (1 - band);
      out.possibly += d2 < reach * reach * (1 + band) * (1 + band);
      out.deepest = std::max(out.deepest, reach - std::sqrt(d2));
    }
  return out;
}

// The frame's contact count lies inside the snapshot's brute-force band: no pair missed,
// none invented.
void expect_counted_within_band(const SimulationStats& st, const BruteForce& bf) {
  EXPECT_GE(st.contacts, bf.surely) << "a pair was missed at step " << st.step;
  EXPECT_LE(st.contacts, bf.possibly) << "at step " << st.step;
}

TEST_P(GridSkinTest, MaxMotionMatchesTheHostMaxima) {
  Scene s = contact_scene(ContactModel::Dem, 1e-3, 1);
  const int n = 3001;  // several reduction groups, a partial last one
  std::vector<Vec3> positions(n, Vec3{0, 0, 0});
  s.particles.push_back(particles_at(positions, {}, 1.0, 0.01));
  std::unique_ptr<Backend> b;
  DRAPE_OR_SKIP(b = create_backend(GetParam().backend, precision()));
  const SystemLayout layout = build_system(s, precision());
  DRAPE_OR_SKIP(b->initialize(layout.desc));
  const std::int64_t slots = layout.capacity;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Real4> state(static_cast<std::size_t>(2 * slots)), reference(state.size());
  double want_moved = 0.0, want_speed = 0.0;
  for (std::int64_t i = 0; i < slots; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool dead = i % 17 == 3;
    for (int d = 0; d < 3; ++d) {
      reference[k][d] = 10.0 * u(rng);
      state[k][d] = reference[k][d] + (dead ? 50.0 : 0.01 * u(rng));  // a dead slot's jump does not count
      state[static_cast<std::size_t>(slots) + k][d] = (dead ? 90.0 : 2.0) * u(rng);
      reference[static_cast<std::size_t>(slots) + k][d] = 7.0;  // the reference's velocities are not read
    }
    state[k][3] = reference[k][3] = 1.0;
    state[static_cast<std::size_t>(slots) + k][3] = dead ? 0.0 : 1.0;
  }
  // The values as the device holds them (float32 rounds them on upload).
  const auto rounded = [&](double x) { return is_float32() ? double(float(x)) : x; };
  for (std::int64_t i = 0; i < slots; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (i % 17 == 3) continue;
    double d2 = 0, v2 = 0;
    for (int d = 0; d < 3; ++d) {
      const double dx = rounded(state[k][d]) - rounded(reference[k][d]);
      const double vk = rounded(state[static_cast<std::size_t>(slots) + k][d]);
      d2 += dx * dx;
      v2 += vk * vk;
    }
    want_moved = std::max(want_moved, std::sqrt(d2));
    want_speed = std::max(want_speed, std::sqrt(v2));
  }
  auto dev_state = b->allocate(2 * slots), dev_ref = b->allocate(2 * slots);
  b->upload(*dev_state, state);
  b->upload(*dev_ref, reference);
  std::array<double, 2> got{};
  DRAPE_OR_SKIP(got = b->max_motion(*dev_state, *dev_ref));
  const double eps = 8 * epsilon_of(precision());
  EXPECT_NEAR(got[0], want_moved, eps * 20.0) << "largest displacement of a live slot";
  EXPECT_NEAR(got[1], want_speed, eps * want_speed) << "largest speed of a live slot";
  EXPECT_LT(got[0], 0.02) << "the dead slots' 50 m jumps are left out";

  // A non-finite position counts as an infinite displacement.
  state[7][1] = std::numeric_limits<double>::quiet_NaN();
  b->upload(*dev_state, state);
  DRAPE_OR_SKIP(got = b->max_motion(*dev_state, *dev_ref));
  EXPECT_EQ(got[0], std::numeric_limits<double>::infinity());
}

TEST_P(GridSkinTest, KeptGridMissesNoPairAndRebuildsRarely) {
  for (ContactModel model : {ContactModel::Dem, ContactModel::Impulse}) {
    SCOPED_TRACE(to_string(model));
    std::unique_ptr<Simulation> sim;
    DRAPE_OR_SKIP(sim = std::make_unique<Simulation>(falling_pile(model, 0.4 * kRadius, 600, 10), options()));
    std::int64_t frames = 0, builds = 0, touching_frames = 0;
    const double band = is_float32() ? 1e-5 : 1e-12;
    while (!sim->done()) {
      DRAPE_OR_SKIP(sim->advance());
      if (!sim->frame_due()) continue;
      const SimulationStats st = sim->stats();
      const BruteForce bf = brute_force(sim->particles(), band);
      if (model == ContactModel::Dem) {
        expect_counted_within_band(st, bf);
      } else {
        EXPECT_LT(bf.deepest, 0.2 * kRadius) << "at step " << st.step;
      }
      builds += st.broad_phase_builds;
      touching_frames += st.contacts > 0;
      ++frames;
    }
    EXPECT_EQ(frames, 60);
    EXPECT_GT(touching_frames, 40) << "the pile lands early and stays in contact";
    EXPECT_GT(builds, 1) << "the falling pile moves past the skin";
    EXPECT_LT(builds, 300) << "but the grid is kept over most steps";
  }
}

// Emitters add spheres to the falling pile: one sprays short-lived spheres into it, one
// sits inside it and drops small spheres that die within a few steps where they were
// born. Births into recycled slots, compactions included, must join the kept grid at
// once (the pipeline rebuilds after every emission).
TEST_P(GridSkinTest, EmittedParticlesJoinTheKeptGrid) {
  Scene s = falling_pile(ContactModel::Dem, 0.4 * kRadius, 500, 10);
  Emitter in_pile;
  in_pile.position = {0.0115, 0.045, 0.0115};  // the middle of a lattice cell
  in_pile.speed = 0.05;
  in_pile.rate = 5000.0;
  in_pile.lifetime = 0.002;
  in_pile.max_particles = 8;
  in_pile.mass = 0.001;
  in_pile.radius = 0.004;
  in_pile.seed = 4;
  s.emitters.push_back(in_pile);
  Emitter e;
  e.position = {0.0, 0.2, 0.0};
  e.direction = {0.0, -1.0, 0.0};
  e.speed = 1.5;
  e.spread_deg = 25.0;
  e.rate = 2000.0;
  e.lifetime = 0.03;
  e.max_particles = 40;
  e.mass = 0.004;
  e.radius = kRadius;
  e.seed = 9;
  s.emitters.push_back(e);
  std::unique_ptr<Simulation> sim;
  DRAPE_OR_SKIP(sim = std::make_unique<Simulation>(s, options()));
  const double band = is_float32() ? 1e-5 : 1e-12;
  std::int64_t touching = 0, builds = 0, steps = 0;
  while (!sim->done()) {
    DRAPE_OR_SKIP(sim->advance());
    ++steps;
    if (!sim->frame_due()) continue;
    const SimulationStats st = sim->stats();
    expect_counted_within_band(st, brute_force(sim->particles(), band));
    touching += st.contacts > 0;
    builds += st.broad_phase_builds;
  }
  EXPECT_GT(touching, 30);
  EXPECT_GT(builds, 50) << "every emission rebuilds the grid";
  EXPECT_LE(builds, 2 * steps + 1) << "at most a compaction for the births and the rebuild after them a step";
}

TEST_P(GridSkinTest, AgreesWithTheRunThatRebuildsEveryStep) {
  for (ContactModel model : {ContactModel::Dem, ContactModel::Impulse}) {
    SCOPED_TRACE(to_string(model));
    ParticleSnapshot with, without;
    std::unique_ptr<Simulation> a, b;
    DRAPE_OR_SKIP(a = std::make_unique<Simulation>(falling_pile(model, 0.4 * kRadius, 150, 150), options()));
    DRAPE_OR_SKIP(b = std::make_unique<Simulation>(falling_pile(model, 0.0, 150, 150), options()));
    DRAPE_OR_SKIP(with = run_to_end(*a));
    DRAPE_OR_SKIP(without = run_to_end(*b));
    ASSERT_EQ(with.ids, without.ids);
    EXPECT_LT(a->stats().broad_phase_builds, 150);
    const double tol = is_float32() ? 2e-4 : 1e-9;
    for (std::size_t i = 0; i < with.ids.size(); ++i)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(with.positions[i][k], without.positions[i][k], tol) << "id " << with.ids[i];
  }
}

TEST(GridSkin, CellsSmallerThanTheDiameterPlusTheSkinAreRefused) {
  Scene s = falling_pile(ContactModel::Dem, 0.01, 10, 10);
  s.contacts.cell_size = 0.025;  // diameter 0.02 + skin 0.01 > 0.025
  try {
    Simulation sim(s);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    const std::string what = e.what();
    EXPECT_NE(what.find("contacts.cell_size"), std::string::npos) << what;
    EXPECT_NE(what.find("contacts.skin 0.01"), std::string::npos) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, GridSkinTest, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
