// Particle–collider response (planes and static spheres) on every backend × precision:
// bounce heights against e² h, energy with e = 1 (backtracking injects none, docs/numerics.md correction 6),
// oblique impacts with Coulomb friction against the closed form, no tunnelling at any
// speed, restitution on spheres, resting contact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "backend_matrix.hpp"
#include "drape/simulation.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 scale(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 normalized(const Vec3& a) { return scale(1.0 / norm(a), a); }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Plane make_plane(Vec3 point, Vec3 normal, double e, double mu) {
  Plane p;
  p.point = point;
  p.normal = normalized(normal);
  p.restitution = e;
  p.friction = mu;
  return p;
}

Sphere make_sphere(Vec3 center, double radius, double e, double mu) {
  Sphere s;
  s.center = center;
  s.radius = radius;
  s.restitution = e;
  s.friction = mu;
  return s;
}

// Signed distance of a particle surface to a plane (< 0: penetrating).
double plane_gap(const Plane& p, const Vec3& x, double r) { return dot(sub(x, p.point), p.normal) - r; }
double sphere_gap(const Sphere& s, const Vec3& x, double r) { return norm(sub(x, s.center)) - s.radius - r; }

class ColliderTest : public BackendTest {
 protected:
  // Rounding slack for "on the right side": a position of magnitude |x| is only known to
  // a few ulps after the projection onto the surface, in either precision.
  double side_slack(double magnitude) const { return 8.0 * epsilon_of(precision()) * std::max(1.0, magnitude); }
};

// ---- ball dropped onto a plane --------------------------------------------------------

TEST_P(ColliderTest, BounceApexIsRestitutionSquaredTimesHeight) {
  const double g = 9.81, h = 1.0, r = 0.05, dt = 1e-3;
  for (Integrator integ : {Integrator::Verlet, Integrator::Rk4}) {
    for (double e : {0.3, 0.5, 0.8}) {
      SCOPED_TRACE(std::string(to_string(integ)) + " e=" + std::to_string(e));
      const double fall = std::sqrt(2 * h / g);
      const auto steps = static_cast<std::int64_t>((fall * (1 + e) + 0.05) / dt);
      Scene s = empty_scene(dt, steps, integ);
      s.gravity = {0, -g, 0};
      s.particles.push_back(particles_at({{0.0, r + h, 0.0}}, {}, 1.0, r));
      s.planes.push_back(make_plane({0, 0, 0}, {0, 1, 0}, e, 0.0));
      Simulation sim(s, options());
      bool bounced = false;
      double apex = -1e300;
      while (!sim.done()) {
        sim.advance();
        const auto p = sim.particles();
        ASSERT_GE(p.positions[0][1] - r, -side_slack(1.0)) << "below the plane at step " << sim.step_index();
        if (p.velocities[0][1] > 0) bounced = true;
        if (bounced) apex = std::max(apex, p.positions[0][1] - r);
      }
      ASSERT_TRUE(bounced) << "the ball never bounced";
      // Free flight is exact for these schemes under constant gravity. What remains:
      //  - the apex is sampled at step ends: at most g dt²/8 below the true one;
      //  - the impact time comes from the chord of the step's parabola, off by at most
      //    (g dt²/8)/|vn|, which changes the rebound speed by g² dt²/(8|vn|) and the apex
      //    by about e² g dt²/8.
      // Both are under g dt² (≈ 1e-5 m). float32 adds the rounding of ~1000 steps of
      // v += g dt and x += v dt (relative ~1e-4 measured; 2e-3 h allowed).
      double tol = g * dt * dt;
      if (is_float32()) tol += 2e-3 * h;
      EXPECT_NEAR(apex, e * e * h, tol);
      // And it bounced: a ball stuck on the floor (or projected) would show a very
      // different apex, a ball going through would fail the check above.
    }
  }
}

TEST_P(ColliderTest, ElasticBouncesKeepEnergy) {
  const double g = 9.81, h = 1.0, dt = 1e-3;
  const int bounces = 5;
  const double period = 2 * std::sqrt(2 * h / g);
  const auto steps = static_cast<std::int64_t>((period * bounces) / dt);
  for (Integrator integ : {Integrator::Verlet, Integrator::Rk4}) {
    SCOPED_TRACE(to_string(integ));
    Scene s = empty_scene(dt, steps, integ);
    s.gravity = {0, -g, 0};
    // Horizontal velocity too: the tangential part must survive frictionless impacts.
    s.particles.push_back(particles_at({{0.0, h, 0.0}}, {{0.3, 0.0, -0.2}}, 2.0, 0.0));
    s.planes.push_back(make_plane({0, 0, 0}, {0, 1, 0}, 1.0, 0.0));
    Simulation sim(s, options());
    auto energy = [&](const ParticleSnapshot& p) {
      const Vec3& v = p.velocities[0];
      return 0.5 * dot(v, v) + g * p.positions[0][1];  // per unit mass
    };
    const double e0 = energy(sim.particles());
    int impacts = 0;
    double prev_vy = 0.0, max_err = 0.0;
    while (!sim.done()) {
      sim.advance();
      const auto p = sim.particles();
      if (prev_vy < 0 && p.velocities[0][1] > 0) ++impacts;
      prev_vy = p.velocities[0][1];
      max_err = std::max(max_err, std::abs(energy(p) - e0));
      ASSERT_GE(p.positions[0][1], -side_slack(1.0));
      EXPECT_NEAR(p.velocities[0][0], 0.3, 1e3 * epsilon_of(precision()));
      EXPECT_NEAR(p.velocities[0][2], -0.2, 1e3 * epsilon_of(precision()));
    }
    EXPECT_GE(impacts, bounces - 1);
    // Backtracking: each impact is off by the chord-vs-parabola gap of at most g dt²/8 in
    // height, i.e. g·g dt²/8 of energy per unit mass (1.2e-5 J/kg at dt = 1e-3, against
    // g h = 9.81). Projecting back onto the plane instead would inject up to g |v| dt
    // (≈ 0.04 J/kg) per impact. float32: rounding of E ≈ 10 over 2000 steps.
    double tol = impacts * g * g * dt * dt / 8 * 2;
    if (is_float32()) tol += 2e-3 * e0;
    EXPECT_LE(max_err, tol) << "energy drift over " << impacts << " elastic impacts";
    EXPECT_GT(sim.particles().positions[0][1], -1.0);
  }
}

// ---- oblique impact with friction: one step through the plane, gravity 0 --------------

TEST_P(ColliderTest, ObliqueImpactWithFrictionMatchesClosedForm) {
  struct Case {
    Vec3 normal;
    double e, mu, vt, vn;
  };
  const std::vector<Case> cases = {
      {{0, 1, 0}, 0.5, 0.3, 3.0, 2.0},   // sliding: vt' = 3 - 0.3*1.5*2 = 2.1
      {{0, 1, 0}, 0.5, 2.0, 3.0, 2.0},   // friction would reverse it: stops (vt' = 0)
      {{0, 1, 0}, 1.0, 0.0, 1.0, 5.0},   // mirror
      {{0, 1, 0}, 0.0, 0.1, 4.0, 2.0},   // perfectly inelastic: glides along
      {{1, 2, -0.5}, 0.7, 0.25, 2.5, 3.0},  // tilted plane
  };
  const double dt = 0.01;
  for (const Case& c : cases) {
    SCOPED_TRACE("e=" + std::to_string(c.e) + " mu=" + std::to_string(c.mu) + " vt=" + std::to_string(c.vt) +
                 " vn=" + std::to_string(c.vn));
    for (Integrator integ : {Integrator::SymplecticEuler, Integrator::Verlet, Integrator::Rk4,
                             Integrator::ExplicitEuler}) {
      SCOPED_TRACE(to_string(integ));
      const Vec3 n = normalized(c.normal);
      const Vec3 helper = std::abs(n[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
      const Vec3 t = normalized(cross(n, helper));
      const Vec3 p0 = {0.2, -0.1, 0.3};
      const double r = 0.02;
      // Starts 0.4 of a step's travel above the surface: impact at s = 0.4.
      const double s_hit = 0.4;
      const Vec3 x0 = add(p0, add(scale(r + s_hit * c.vn * dt, n), scale(0.1, t)));
      const Vec3 v0 = add(scale(c.vt, t), scale(-c.vn, n));
      Scene s = empty_scene(dt, 1, integ);
      s.gravity = {0, 0, 0};
      s.particles.push_back(particles_at({x0}, {v0}, 0.5, r));
      s.planes.push_back(make_plane(p0, c.normal, c.e, c.mu));
      Simulation sim(s, options());
      sim.advance();
      const auto p = sim.particles();
      const Vec3 v1 = p.velocities[0];
      const double vt_after = std::max(0.0, c.vt - c.mu * (1 + c.e) * c.vn);
      const double tol = 1e-9 + 50 * epsilon_of(precision()) * (c.vt + c.vn);
      EXPECT_NEAR(dot(v1, n), c.e * c.vn, tol) << "normal speed after";
      EXPECT_NEAR(dot(v1, t), vt_after, tol) << "tangential speed after";
      EXPECT_NEAR(norm(sub(v1, add(scale(dot(v1, n), n), scale(dot(v1, t), t)))), 0.0, tol)
          << "velocity left the plane of incidence";
      // Position: the rest of the step (1 - s) is flown with the reflected velocity.
      const Vec3 hit = add(x0, scale(s_hit * dt, v0));
      const Vec3 x1 = add(hit, scale((1 - s_hit) * dt, add(scale(vt_after, t), scale(c.e * c.vn, n))));
      EXPECT_NEAR(norm(sub(p.positions[0], x1)), 0.0, 1e-9 + 50 * epsilon_of(precision()))
          << "position after the step";
    }
  }
}

// ---- no tunnelling at any speed --------------------------------------------------------

TEST_P(ColliderTest, FastParticleNeverCrossesAPlane) {
  const double dt = 1e-3;
  for (double speed : {1e3, 1e5}) {
    for (const Vec3& normal : {Vec3{0, 1, 0}, Vec3{0.3, 1.0, 0.2}, Vec3{-1, 0.2, 0.7}}) {
      for (double e : {0.0, 0.6, 1.0}) {
        SCOPED_TRACE("speed=" + std::to_string(speed) + " e=" + std::to_string(e) + " normal=(" +
                     std::to_string(normal[0]) + "," + std::to_string(normal[1]) + "," + std::to_string(normal[2]) + ")");
        const Plane pl = make_plane({1, 2, 3}, normal, e, 0.2);
        const double r = 0.01;
        const Vec3 helper = std::abs(pl.normal[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
        const Vec3 t = normalized(cross(pl.normal, helper));
        // 0.5 m above the plane, heading into it at 80° from the surface.
        const Vec3 x0 = add(pl.point, scale(0.5 + r, pl.normal));
        const Vec3 dir = normalized(add(scale(-1.0, pl.normal), scale(0.18, t)));
        Scene s = empty_scene(dt, 20, Integrator::SymplecticEuler);
        s.particles.push_back(particles_at({x0}, {scale(speed, dir)}, 1.0, r));
        s.planes.push_back(pl);
        Simulation sim(s, options());
        bool hit = false;
        while (!sim.done()) {
          sim.advance();
          const auto p = sim.particles();
          const double gap = plane_gap(pl, p.positions[0], r);
          ASSERT_GE(gap, -side_slack(norm(p.positions[0]) + speed * dt))
              << "on the wrong side of the plane after step " << sim.step_index();
          if (dot(p.velocities[0], pl.normal) >= 0) hit = true;
        }
        EXPECT_TRUE(hit) << "never reached the plane";
      }
    }
  }
}

TEST_P(ColliderTest, FastParticleNeverEntersOrPassesASphere) {
  const double dt = 1e-3;
  const Sphere sp = make_sphere({0.5, -0.2, 0.1}, 0.5, 0.7, 0.1);
  for (double speed : {1e3, 1e5}) {
    for (double offset : {0.0, 0.1, 0.3}) {
      SCOPED_TRACE("speed=" + std::to_string(speed) + " offset=" + std::to_string(offset));
      const double r = 0.02;
      // 5 m to the right of the sphere, heading at it along -x; at 1e5 m/s the first step
      // ends 95 m past it, outside the sphere: only the segment test catches that.
      const Vec3 x0 = add(sp.center, {5.0, offset, 0.0});
      Scene s = empty_scene(dt, 20, Integrator::SymplecticEuler);
      s.particles.push_back(particles_at({x0}, {{-speed, 0, 0}}, 1.0, r));
      s.spheres.push_back(sp);
      Simulation sim(s, options());
      while (!sim.done()) {
        sim.advance();
        const auto p = sim.particles();
        const Vec3& x = p.positions[0];
        ASSERT_GE(sphere_gap(sp, x, r), -side_slack(norm(x) + speed * dt))
            << "inside the sphere after step " << sim.step_index();
        ASSERT_GT(x[0], sp.center[0]) << "passed through the sphere at step " << sim.step_index();
      }
      EXPECT_GT(sim.particles().velocities[0][0], 0.0) << "never bounced off the sphere";
    }
  }
}

TEST_P(ColliderTest, FastParticleStaysInsideABoxOfPlanes) {
  // At 1e5 m/s and dt = 1e-3 the particle would cross the 1 m box 100 times in one step;
  // whatever the collider does with that, the particle must end every step inside.
  const double dt = 1e-3, r = 0.01;
  std::vector<Plane> box;
  for (int axis = 0; axis < 3; ++axis)
    for (double sgn : {1.0, -1.0}) {
      Vec3 n{0, 0, 0}, p{0.5, 0.5, 0.5};
      n[axis] = sgn;
      p[axis] = sgn > 0 ? 0.0 : 1.0;
      box.push_back(make_plane(p, n, 1.0, 0.0));
    }
  for (double speed : {1e3, 1e5}) {
    SCOPED_TRACE("speed=" + std::to_string(speed));
    Scene s = empty_scene(dt, 50, Integrator::Verlet);
    s.particles.push_back(particles_at({{0.5, 0.5, 0.5}}, {scale(speed, normalized({0.8, -0.5, 0.33}))}, 1.0, r));
    s.planes = box;
    Simulation sim(s, options());
    while (!sim.done()) {
      sim.advance();
      const auto p = sim.particles();
      for (const Plane& pl : box)
        // The projection back inside subtracts the overshoot (up to speed·dt), so its
        // rounding scales with that, not with the box.
        ASSERT_GE(plane_gap(pl, p.positions[0], r), -side_slack(1.0 + speed * dt))
            << "left the box at step " << sim.step_index();
      ASSERT_TRUE(std::isfinite(norm(p.velocities[0])));
    }
  }
}

// ---- restitution on a static sphere -----------------------------------------------------

TEST_P(ColliderTest, HeadOnSphereImpactReversesNormalVelocityScaledByE) {
  const double dt = 0.02, speed = 10.0, r = 0.05;
  for (const Vec3& axis : {Vec3{1, 0, 0}, normalized({1, 1, 1}), normalized({-0.2, 0.5, -1})}) {
    for (double e : {0.0, 0.25, 0.6, 1.0}) {
      SCOPED_TRACE("e=" + std::to_string(e));
      const Sphere sp = make_sphere({0.3, -0.1, 0.7}, 1.0, e, 0.4);  // friction: no tangential part
      // Surface-to-surface gap 0.08: the impact at s = 0.4 of the first step.
      const double gap = 0.4 * speed * dt;
      const Vec3 x0 = add(sp.center, scale(sp.radius + r + gap, axis));
      Scene s = empty_scene(dt, 1, Integrator::SymplecticEuler);
      s.gravity = {0, 0, 0};
      s.particles.push_back(particles_at({x0}, {scale(-speed, axis)}, 1.0, r));
      s.spheres.push_back(sp);
      Simulation sim(s, options());
      sim.advance();
      const auto p = sim.particles();
      const double tol = 1e-9 + 100 * epsilon_of(precision()) * speed;
      EXPECT_NEAR(norm(sub(p.velocities[0], scale(e * speed, axis))), 0.0, tol);
      const Vec3 x1 = add(sp.center, scale(sp.radius + r + e * speed * 0.6 * dt, axis));
      EXPECT_NEAR(norm(sub(p.positions[0], x1)), 0.0, 1e-9 + 100 * epsilon_of(precision()));
    }
  }
}

TEST_P(ColliderTest, ObliqueSphereImpactKeepsTangentialPartWithoutFriction) {
  // Grazing impact on a sphere: the normal at contact is known in closed form.
  const double dt = 0.01, r = 0.0;
  const Sphere sp = make_sphere({0, 0, 0}, 1.0, 0.5, 0.0);
  const double b = 0.6;               // impact parameter
  const double xc = std::sqrt(1 - b * b);  // contact at (xc, b, 0)
  const double speed = 4.0;
  const Vec3 x0 = {xc + 0.3 * speed * dt, b, 0};  // impact at s = 0.3
  Scene s = empty_scene(dt, 1, Integrator::Verlet);
  s.gravity = {0, 0, 0};
  s.particles.push_back(particles_at({x0}, {{-speed, 0, 0}}, 1.0, r));
  s.spheres.push_back(sp);
  Simulation sim(s, options());
  sim.advance();
  const Vec3 n = {xc, b, 0};
  const Vec3 v0 = {-speed, 0, 0};
  const double vn = dot(v0, n);
  const Vec3 vt = sub(v0, scale(vn, n));
  const Vec3 expected = sub(vt, scale(sp.restitution * vn, n));
  const auto p = sim.particles();
  EXPECT_NEAR(norm(sub(p.velocities[0], expected)), 0.0, 1e-9 + 100 * epsilon_of(precision()) * speed);
}

// ---- resting contact ---------------------------------------------------------------------

TEST_P(ColliderTest, RestingParticleNeitherSinksNorJitters) {
  const double g = 9.81, dt = 1e-3, r = 0.1;
  for (Integrator integ : all_integrators()) {
    for (double e : {0.0, 0.5}) {
      SCOPED_TRACE(std::string(to_string(integ)) + " e=" + std::to_string(e));
      Scene s = empty_scene(dt, 1000, integ);
      s.gravity = {0, -g, 0};
      s.particles.push_back(particles_at({{0.3, r, -0.2}}, {}, 0.1, r));
      s.planes.push_back(make_plane({0, 0, 0}, {0, 1, 0}, e, 0.3));
      Simulation sim(s, options());
      double max_speed = 0.0, min_gap = 1e300, max_gap = -1e300;
      while (!sim.done()) {
        sim.advance();
        const auto p = sim.particles();
        const double gap = p.positions[0][1] - r;
        min_gap = std::min(min_gap, gap);
        max_gap = std::max(max_gap, gap);
        max_speed = std::max(max_speed, norm(p.velocities[0]));
      }
      // One step of gravity is the most it can pick up before the contact removes it;
      // a bounce of e g dt rises e² g dt²/2 at most.
      EXPECT_GE(min_gap, -side_slack(1.0)) << "sank into the floor";
      EXPECT_LE(max_gap, g * dt * dt + side_slack(1.0)) << "hops off the floor";
      EXPECT_LE(max_speed, 2 * g * dt) << "jitters";
      const auto p = sim.particles();
      EXPECT_NEAR(p.positions[0][0], 0.3, side_slack(1.0)) << "slid on a level floor";
      EXPECT_NEAR(p.positions[0][2], -0.2, side_slack(1.0));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ColliderTest, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
