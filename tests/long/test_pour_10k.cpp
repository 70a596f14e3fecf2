// Issue 3's pile test at full size (a `long` test: about 75 s on 2 quiet CPU cores): 10^4
// spheres released from a loose lattice above a box of five planes fall in, pile up and
// come to rest. Checked at the end: at rest (over the last 0.1 s no sphere moved more than
// half a radius and fewer than 0.1% more than 0.2 r; the mean kinetic energy a sphere a
// tiny fraction of m g r; instantaneous speeds stay
// small but not zero: spheres in the pile vibrate at the contact frequency, ~2000 rad/s,
// with amplitudes of a few 1e-5 m, which reads as a few cm/s), none escaped (inside the walls, above the floor,
// within its radius), and no pair overlaps deeper than 1% of a radius (exact, over all
// pairs). The fast suite has the 216-sphere version (test_contacts.cpp).
//
// Why 4 s and "fewer than 0.1%": the dem model's friction is viscous (damping × slip
// speed, capped by Coulomb), with no tangential spring, so it holds nothing on a slope
// at rest: a sphere on the bed's surface creeps down at about m g sin(θ) / damping, ~1
// cm/s. The bed flattens and the creep dies out: measured (cpu float64, 2026-12-17) 8
// spheres over 0.2 r in the last 0.1 s at 3 s, 1 (0.29 r, 7 cm/s) at 4 s; at 2 s the
// whole bed was still compacting. More contact damping (6) settled it slower.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "backend_matrix.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

constexpr double kR = 0.01, kMass = 0.004, kHalf = 0.3, kG = 9.81;

Scene pour_scene() {
  Scene s = empty_scene(2.5e-4, 16000, Integrator::SymplecticEuler);  // 4 s
  s.contacts.enabled = true;
  s.contacts.model = ContactModel::Dem;
  // The deepest overlap at rest, about the weight of a column over k, stays under 1% of r
  // (k = 1e4 gave 1.5%); dt 2.5e-4 keeps ω dt = sqrt(2k/m) dt near 0.8.
  s.contacts.stiffness = 2e4;
  s.contacts.damping = 2.0;
  // Air drag (1/s) settles the spheres that roll on top of the pile (the contact friction
  // is viscous, capped by Coulomb: nothing resists rolling); without it, after 2 s a few
  // still moved at 8 cm/s. It exerts no force at rest.
  s.drag = 3.0;
  s.contacts.friction = 0.3;
  ParticleGroup g;
  g.mass = kMass;
  g.radius = kR;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  for (int k = 0; k < 16; ++k)
    for (int j = 0; j < 25; ++j)
      for (int i = 0; i < 25; ++i) {
        g.positions.push_back({-0.264 + 0.022 * i, 0.03 + 0.022 * k, -0.264 + 0.022 * j});
        g.velocities.push_back({jitter(rng), jitter(rng), jitter(rng)});  // break the lattice's symmetry
      }
  s.particles.push_back(g);
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.3, 0.3});
  s.planes.push_back({{-kHalf, 0, 0}, {1, 0, 0}, 0.3, 0.1});
  s.planes.push_back({{kHalf, 0, 0}, {-1, 0, 0}, 0.3, 0.1});
  s.planes.push_back({{0, 0, -kHalf}, {0, 0, 1}, 0.3, 0.1});
  s.planes.push_back({{0, 0, kHalf}, {0, 0, -1}, 0.3, 0.1});
  return s;
}

class Pour10k : public BackendTest {};

TEST_P(Pour10k, TenThousandSpheresPouredIntoABoxComeToRestInsideWithoutDeepOverlap) {
  const auto t0 = std::chrono::steady_clock::now();
  Simulation sim(pour_scene(), options());
  while (sim.step_index() < 15600) sim.advance();  // t = 3.9 s
  const ParticleSnapshot before = sim.particles();
  const ParticleSnapshot p = run_to_end(sim);
  ASSERT_EQ(before.ids, p.ids);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ pour 10k ] %s %s: %.1f s wall for %lld steps\n", to_string(GetParam().backend),
              to_string(GetParam().precision), wall, static_cast<long long>(sim.step_index()));
  ASSERT_EQ(p.ids.size(), 10000u) << "no sphere was lost";

  double max_speed = 0, ke = 0;
  for (std::size_t i = 0; i < p.ids.size(); ++i) {
    const auto& x = p.positions[i];
    // Inside the box: centres at least (almost) a radius from each wall and the floor.
    EXPECT_GE(x[1], 0.99 * kR) << "id " << p.ids[i] << " below the floor";
    EXPECT_LE(std::abs(x[0]), kHalf - 0.99 * kR) << "id " << p.ids[i] << " through a wall";
    EXPECT_LE(std::abs(x[2]), kHalf - 0.99 * kR) << "id " << p.ids[i] << " through a wall";
    EXPECT_LT(x[1], 0.3) << "id " << p.ids[i] << " above the pile: not at rest in the box";
    const auto& v = p.velocities[i];
    const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    max_speed = std::max(max_speed, std::sqrt(v2));
    ke += 0.5 * kMass * v2;
  }
  double max_move = 0;
  int movers = 0;
  for (std::size_t i = 0; i < p.ids.size(); ++i) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += (p.positions[i][k] - before.positions[i][k]) * (p.positions[i][k] - before.positions[i][k]);
    max_move = std::max(max_move, std::sqrt(d2));
    if (std::sqrt(d2) > 0.2 * kR) {
      ++movers;
      if (movers <= 5)
        std::printf("[ pour 10k ] moving: id %lld at (%.4f, %.4f, %.4f), v (%.3f, %.3f, %.3f), moved %.3g r\n",
                    static_cast<long long>(p.ids[i]), p.positions[i][0], p.positions[i][1], p.positions[i][2],
                    p.velocities[i][0], p.velocities[i][1], p.velocities[i][2], std::sqrt(d2) / kR);
    }
  }
  std::printf("[ pour 10k ] largest move over the last 0.1 s %.3g r (%d spheres over 0.2 r)\n", max_move / kR, movers);
  EXPECT_LT(max_move, 0.5 * kR) << "at rest: nothing still rolls or skids";
  EXPECT_LT(movers, 10) << "at rest: all but a few creeping surface spheres stay put";
  EXPECT_LT(max_speed, 0.2) << "no sphere still flies about";
  EXPECT_LT(ke / 1e4, 1e-3 * kMass * kG * kR) << "mean kinetic energy a sphere";

  // Deepest overlap over all pairs (sorted by x: only neighbours within 2r in x).
  std::vector<std::size_t> order(p.ids.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.positions[a][0] < p.positions[b][0]; });
  double deepest = 0;
  for (std::size_t a = 0; a < order.size(); ++a)
    for (std::size_t b = a + 1; b < order.size(); ++b) {
      const auto& xa = p.positions[order[a]];
      const auto& xb = p.positions[order[b]];
      if (xb[0] - xa[0] >= 2 * kR) break;
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (xa[k] - xb[k]) * (xa[k] - xb[k]);
      deepest = std::max(deepest, 2 * kR - std::sqrt(d2));
    }
  std::printf("[ pour 10k ] max speed %.3g m/s, mean KE %.3g J, deepest overlap %.3g r\n", max_speed, ke / 1e4,
              deepest / kR);
  EXPECT_LT(deepest, 0.01 * kR) << "deepest overlap at rest";
}

// The cpu reference in float64: 73 s wall on the 2 quiet cores (2026-12-17; 5.5 to 13 min
// for 2 s of it when other builds loaded the machine). OpenCL (PoCL) was not timed.
INSTANTIATE_TEST_SUITE_P(Backends, Pour10k, ::testing::Values(BackendCase{BackendKind::Cpu, Precision::Float64}),
                         case_name);

}  // namespace
