// Emitters on every backend × precision: how many particles are alive, for how long,
// which ids they get, and that the random directions are the same on every backend
// for a seed (and lie in the cone, at the emitter's speed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "backend_matrix.hpp"
#include "drape/simulation.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

constexpr double kPi = 3.14159265358979323846;

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 normalized(const Vec3& a) {
  const double l = norm(a);
  return {a[0] / l, a[1] / l, a[2] / l};
}

Emitter make_emitter(double rate, double lifetime, std::int64_t max_particles, std::uint64_t seed = 1) {
  Emitter e;
  e.position = {0.5, 1.0, -0.25};
  e.direction = normalized({0.2, 1.0, 0.1});
  e.speed = 3.0;
  e.spread_deg = 20.0;
  e.rate = rate;
  e.lifetime = lifetime;
  e.max_particles = max_particles;
  e.mass = 0.01;
  e.radius = 0.005;
  e.seed = seed;
  return e;
}

// Free flight (no gravity, no drag) so that velocities stay what the emitter gave.
Scene emitter_scene(double dt, std::int64_t steps, std::vector<Emitter> emitters) {
  Scene s = empty_scene(dt, steps, Integrator::SymplecticEuler);
  s.time.output_every = 1;
  s.gravity = {0, 0, 0};
  s.emitters = std::move(emitters);
  return s;
}

class EmitterTest : public BackendTest {};

// ---- live count ------------------------------------------------------------------------

TEST_P(EmitterTest, LiveCountFollowsRateLifetimeAndCap) {
  struct Regime {
    const char* name;
    double rate, lifetime;
    std::int64_t max;
  };
  // Over 1.2 s at dt = 1e-3: still filling all along (300 < 400 slots) / capped by the lifetime after 0.5 s
  // / capped by max_particles after 0.3 s (with deaths from 0.51 s freeing slots).
  const std::vector<Regime> regimes = {{"filling", 250.0, 5.0, 400},
                                       {"lifetime-limited", 100.0, 0.5, 1000},
                                       {"max_particles-limited", 100.0, 0.5, 30}};
  const double dt = 1e-3;
  for (const Regime& r : regimes) {
    SCOPED_TRACE(r.name);
    Scene s = emitter_scene(dt, 1200, {make_emitter(r.rate, r.lifetime, r.max)});
    s.particles.push_back(particles_at({{0, 0, 0}, {1, 0, 0}}, {}, 1.0));  // declared: not counted
    Simulation sim(s, options());
    EXPECT_EQ(sim.particles().ids.size(), 2u) << "nothing is emitted at t = 0";
    std::int64_t checked = 0;
    while (!sim.done()) {
      sim.advance();
      const double t = sim.time();
      const double expected =
          std::min({std::floor(r.rate * t + 1e-9), r.rate * r.lifetime, static_cast<double>(r.max)});
      const auto live = static_cast<double>(sim.particles().ids.size()) - 2.0;
      ASSERT_LE(std::abs(live - expected), 1.0) << "at t = " << t << " (step " << sim.step_index() << ")";
      EXPECT_EQ(sim.stats().particles, static_cast<std::int64_t>(live) + 2);
      ++checked;
    }
    EXPECT_EQ(checked, 1200);
  }
}

// ---- lifetimes -------------------------------------------------------------------------

TEST_P(EmitterTest, EachIdLivesExactlyItsLifetime) {
  const double dt = 1e-3, lifetime = 0.137;
  for (double rate : {40.0, 333.0, 2500.0}) {  // fewer than, about, and several per step
    SCOPED_TRACE("rate=" + std::to_string(rate));
    Scene s = emitter_scene(dt, 500, {make_emitter(rate, lifetime, static_cast<std::int64_t>(rate * lifetime) + 10)});
    Simulation sim(s, options());
    std::map<std::int64_t, std::pair<double, double>> seen;  // id -> (first, last) step end time
    while (!sim.done()) {
      sim.advance();
      const auto p = sim.particles();
      for (auto id : p.ids) {
        auto it = seen.find(id);
        if (it == seen.end()) seen[id] = {sim.time(), sim.time()};
        else it->second.second = sim.time();
      }
    }
    const double t_end = sim.time();
    int completed = 0;
    for (const auto& [id, span] : seen) {
      // Born in (first - dt, first], dies in (last, last + dt]: the span it is seen for
      // is the lifetime to within one step.
      if (span.second + dt > t_end - 1e-12) continue;  // still alive at the end
      EXPECT_NEAR(span.second - span.first, lifetime, dt + 1e-9) << "id " << id;
      ++completed;
    }
    EXPECT_GT(completed, 0.8 * rate * (t_end - lifetime) - 2) << "too few particles lived a full life";
  }
}

// ---- ids -------------------------------------------------------------------------------

TEST_P(EmitterTest, IdsFollowDeclaredParticlesInEmissionOrderAndAreNeverReused) {
  // Two emitters at different places (to tell their particles apart) with rates whose
  // emission times interleave and sometimes tie (k/30 = j/70 at multiples of 0.1 s):
  // emission order is (time, then emitter index). dt = 0.02: several births per step.
  const double dt = 0.02;
  Emitter a = make_emitter(30.0, 0.25, 200, 5);
  Emitter b = make_emitter(70.0, 0.25, 200, 5);
  a.position = {-1, 0, 0};
  b.position = {+1, 0, 0};
  Scene s = emitter_scene(dt, 60, {a, b});
  s.particles.push_back(particles_at({{0, 5, 0}, {0, 6, 0}, {0, 7, 0}}, {}, 1.0));
  const std::int64_t declared = 3;

  // The expected emission sequence, in closed form: emission k of an emitter of rate r at
  // (k + 1) / r, ordered by (time, emitter), none lost (lifetime > dt, caps not reached).
  std::vector<std::pair<double, int>> births;
  const double t_end = dt * 60;
  for (int e = 0; e < 2; ++e) {
    const double rate = e == 0 ? a.rate : b.rate;
    for (int k = 0;; ++k) {
      const double t = (k + 1) / rate;
      if (t > t_end + 1e-12) break;
      births.emplace_back(t, e);
    }
  }
  std::sort(births.begin(), births.end());

  Simulation sim(s, options());
  std::map<std::int64_t, int> emitter_of;   // emitted id -> emitter seen at its first frame
  std::set<std::int64_t> gone;
  std::set<std::int64_t> alive_prev = {0, 1, 2};
  std::int64_t max_id_seen = declared - 1;
  while (!sim.done()) {
    sim.advance();
    const auto p = sim.particles();
    ASSERT_TRUE(std::is_sorted(p.ids.begin(), p.ids.end()));
    ASSERT_GE(p.ids.size(), 3u);
    for (std::int64_t i = 0; i < declared; ++i) ASSERT_EQ(p.ids[static_cast<std::size_t>(i)], i);
    std::set<std::int64_t> alive(p.ids.begin(), p.ids.end());
    for (auto id : alive_prev)
      if (!alive.count(id)) gone.insert(id);
    std::int64_t new_max = max_id_seen;
    for (std::size_t i = 0; i < p.ids.size(); ++i) {
      const std::int64_t id = p.ids[i];
      ASSERT_FALSE(gone.count(id)) << "id " << id << " reused at step " << sim.step_index();
      if (alive_prev.count(id)) continue;
      // A newcomer: its id is above every id seen before (ids ascend in emission order).
      ASSERT_GT(id, max_id_seen) << "new id " << id << " not above earlier ones at step " << sim.step_index();
      new_max = std::max(new_max, id);
      // Spawned at its emitter's position at the end of the step it was born in.
      const Vec3& x = p.positions[i];
      const int e = norm(sub(x, a.position)) < 1e-6 ? 0 : (norm(sub(x, b.position)) < 1e-6 ? 1 : -1);
      ASSERT_NE(e, -1) << "new id " << id << " not at an emitter";
      emitter_of[id] = e;
    }
    max_id_seen = new_max;
    alive_prev = std::move(alive);
  }
  ASSERT_FALSE(gone.empty()) << "the test needs deaths to check ids are not reused";
  // Every emission got an id, consecutive from `declared`, in emission order.
  ASSERT_EQ(emitter_of.size(), births.size());
  std::int64_t expected_id = declared;
  for (const auto& [id, e] : emitter_of) {
    ASSERT_EQ(id, expected_id) << "ids are not consecutive";
    const auto& birth = births[static_cast<std::size_t>(id - declared)];
    EXPECT_EQ(e, birth.second) << "id " << id << " (emission at t = " << birth.first << ") from the wrong emitter";
    ++expected_id;
  }
}

// ---- random directions -------------------------------------------------------------------

// The first frames of an emitting scene with gravity and drag.
std::vector<ParticleSnapshot> first_frames(const Scene& s, const RunOptions& o, int frames) {
  Simulation sim(s, o);
  std::vector<ParticleSnapshot> out;
  for (int f = 0; f < frames && !sim.done(); ++f) {
    sim.advance();
    out.push_back(sim.particles());
  }
  return out;
}

TEST_P(EmitterTest, SameSeedGivesTheSameParticlesAsTheCpuBackend) {
  Emitter e1 = make_emitter(3000.0, 1.0, 5000, 1234567);
  Emitter e2 = make_emitter(1000.0, 1.0, 5000, 1234567);  // same seed, other emitter index
  e2.direction = normalized({1, 0, -1});
  e2.spread_deg = 90.0;
  Scene s = emitter_scene(1e-3, 30, {e1, e2});
  s.gravity = {0, -9.81, 0};
  s.drag = 0.3;
  RunOptions ref_opts;
  ref_opts.backend = BackendKind::Cpu;
  ref_opts.precision = Precision::Float64;
  const auto ref = first_frames(s, ref_opts, 30);
  const auto got = first_frames(s, options(), 30);
  ASSERT_EQ(got.size(), ref.size());
  const double rel = is_float32() ? 1e-5 : 1e-12;
  std::size_t compared = 0;
  for (std::size_t f = 0; f < ref.size(); ++f) {
    ASSERT_EQ(got[f].ids, ref[f].ids) << "frame " << f;
    for (std::size_t i = 0; i < ref[f].ids.size(); ++i) {
      const Vec3& xr = ref[f].positions[i];
      const Vec3& vr = ref[f].velocities[i];
      ASSERT_LE(norm(sub(got[f].positions[i], xr)), rel * std::max(1.0, norm(xr)))
          << "frame " << f << " id " << ref[f].ids[i] << " position";
      ASSERT_LE(norm(sub(got[f].velocities[i], vr)), rel * std::max(1.0, norm(vr)))
          << "frame " << f << " id " << ref[f].ids[i] << " velocity";
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000u);
}

TEST_P(EmitterTest, DirectionsFillTheConeAtTheEmitterSpeed) {
  for (double spread : {0.0, 5.0, 35.0, 90.0, 180.0}) {
    SCOPED_TRACE("spread_deg=" + std::to_string(spread));
    Emitter e = make_emitter(20000.0, 10.0, 1100, 99);
    e.spread_deg = spread;
    e.speed = 2.5;
    e.direction = normalized({-0.3, 0.4, 0.85});
    Scene s = emitter_scene(1e-3, 50, {e});
    Simulation sim(s, options());
    const auto p = run_to_end(sim);
    ASSERT_GE(p.ids.size(), 900u);
    const double cos_spread = std::cos(spread * kPi / 180.0);
    const double tol = is_float32() ? 2e-6 : 1e-12;
    double sum_cos = 0.0, max_angle = 0.0;
    Vec3 sum_dir{0, 0, 0};
    for (const Vec3& v : p.velocities) {
      const double speed = norm(v);
      ASSERT_NEAR(speed, e.speed, tol * e.speed * 4) << "speed";
      const double c = std::clamp(dot(v, e.direction) / speed, -1.0, 1.0);
      // Angle to the axis (atan2: accurate near 0 and pi, unlike acos) within the
      // half-angle, plus the rounding of the cone's rim (cos spread) in the precision.
      const Vec3 w = {v[1] * e.direction[2] - v[2] * e.direction[1], v[2] * e.direction[0] - v[0] * e.direction[2],
                      v[0] * e.direction[1] - v[1] * e.direction[0]};
      const double angle = std::atan2(norm(w), dot(v, e.direction)) * 180.0 / kPi;
      ASSERT_LE(angle, spread + (is_float32() ? 1e-3 : 1e-8)) << "outside the cone";
      sum_cos += c;
      max_angle = std::max(max_angle, angle);
      for (int k = 0; k < 3; ++k) sum_dir[k] += v[k] / speed - c * e.direction[k];
    }
    const double n = static_cast<double>(p.velocities.size());
    if (spread == 0.0) continue;  // all along the axis: checked above
    // Uniform on the cap: cos(angle) uniform on [cos spread, 1]: mean (1 + cos s)/2,
    // standard deviation of the mean (1 - cos s)/sqrt(12 n). 5 sigma.
    const double sigma = (1 - cos_spread) / std::sqrt(12.0 * n);
    EXPECT_NEAR(sum_cos / n, 0.5 * (1 + cos_spread), 5 * sigma + 1e-9) << "not uniform over the cap";
    EXPECT_GT(max_angle, 0.9 * spread) << "does not reach the rim of the cone";
    // Azimuth uniform: the perpendicular parts average out (each at most 1: 5/sqrt(n)).
    EXPECT_LT(norm(sum_dir) / n, 5.0 / std::sqrt(n)) << "azimuth biased";
  }
}

TEST_P(EmitterTest, DifferentSeedsGiveDifferentParticles) {
  auto velocities_for = [&](std::uint64_t seed) {
    Scene s = emitter_scene(1e-3, 20, {make_emitter(2000.0, 1.0, 1000, seed)});
    Simulation sim(s, options());
    return run_to_end(sim).velocities;
  };
  const auto a = velocities_for(1), b = velocities_for(2), a2 = velocities_for(1);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GE(a.size(), 30u);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (norm(sub(a[i], b[i])) > 1e-3) ++differ;
  EXPECT_GT(differ, a.size() * 9 / 10) << "seeds 1 and 2 give (mostly) the same directions";
  EXPECT_EQ(a, a2) << "the same seed twice on one backend differs";
}

INSTANTIATE_TEST_SUITE_P(AllBackends, EmitterTest, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
