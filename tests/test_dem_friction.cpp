// The DEM contact's tangential force in closed form, on every backend: a sphere resting
// on a pinned one (normal force m g) and pushed sideways at v0 skids with the Coulomb
// cap's constant deceleration mu g until its speed falls to v_c = mu m g / c, where the
// viscous friction c |u_t| drops below the cap; from there it slows exponentially at c/m
// and stops v_c m / c further on.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_helpers.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

constexpr double kG = 9.81, kMu = 0.5, kMass = 1.0, kStiffness = 1e4, kDamping = 98.1, kV0 = 0.2, kRadius = 10.0;
constexpr double kDt = 1e-4;

class DemFriction : public BackendTest {};

// Radii of 10 m keep the contact normal within 2e-4 rad of vertical over the few
// millimetres of the skid, so gravity's tangential pull and the centripetal loss of
// normal force stay below 0.1% of mu g.
Scene skid_scene(std::int64_t steps) {
  Scene s = contact_scene(ContactModel::Dem, kDt, steps);
  s.gravity = {0, -kG, 0};
  s.contacts.stiffness = kStiffness;
  s.contacts.damping = kDamping;
  s.contacts.friction = kMu;
  const double overlap = kMass * kG / kStiffness;  // at rest on the normal spring
  s.particles.push_back(particles_at({{0, 0, 0}}, {}, 1.0, kRadius, true));
  s.particles.push_back(particles_at({{0, 2 * kRadius - overlap, 0}}, {{kV0, 0, 0}}, kMass, kRadius));
  return s;
}

TEST_P(DemFriction, CoulombCapThenViscousStop) {
  const double v_c = kMu * kMass * kG / kDamping;  // 0.05 m/s
  const double t1 = (kV0 - v_c) / (kMu * kG);      // end of the Coulomb phase, 30.6 ms
  const double rate = kDamping / kMass;
  auto exact_v = [&](double t) { return t < t1 ? kV0 - kMu * kG * t : v_c * std::exp(-rate * (t - t1)); };
  auto exact_x = [&](double t) {
    if (t < t1) return kV0 * t - 0.5 * kMu * kG * t * t;
    return kV0 * t1 - 0.5 * kMu * kG * t1 * t1 + v_c / rate * (1.0 - std::exp(-rate * (t - t1)));
  };
  const std::int64_t steps = 600;
  Simulation sim(skid_scene(steps), options());
  double checked_coulomb = 0, checked_viscous = 0;
  for (std::int64_t k = 1; k <= steps; ++k) {
    DRAPE_OR_SKIP(sim.advance());
    const double t = sim.time();
    const ParticleSnapshot p = sim.particles();
    const double v = p.velocities[1][0];
    if (t < t1 - 2e-3) {  // well inside the Coulomb phase: v falls linearly
      EXPECT_NEAR(v, exact_v(t), 0.005 * kV0) << "t = " << t;
      ++checked_coulomb;
    } else if (t > t1 + 2e-3) {  // viscous: exponential decay (symplectic Euler: 1% over 200 steps)
      EXPECT_NEAR(v, exact_v(t), 0.03 * exact_v(t) + 1e-5) << "t = " << t;
      ++checked_viscous;
    }
    if (HasFailure()) break;
  }
  EXPECT_GT(checked_coulomb, 250);
  EXPECT_GT(checked_viscous, 250);
  const ParticleSnapshot p = sim.particles();
  EXPECT_NEAR(p.positions[1][0], exact_x(sim.time()), 0.01 * exact_x(sim.time()));
  // Nearly stopped (what is left of the skid, v m / c, is under 1% of it), and held on top
  // of the pinned sphere.
  EXPECT_LT(std::abs(p.velocities[1][0]) / rate, 0.01 * exact_x(sim.time()));
  EXPECT_NEAR(p.positions[1][1], 2 * kRadius - kMass * kG / kStiffness, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, DemFriction, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
