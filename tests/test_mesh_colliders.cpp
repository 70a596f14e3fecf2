// Particles against static triangle-mesh colliders on every backend, both precisions:
// continuous collision detection through a 1 mm shell at 100 m/s and beyond, a rain that
// never ends inside a closed icosphere, an icosphere that bounces like the analytic
// sphere within its tessellation error, and Coulomb friction on a mesh floor (the device
// backends walk the same tree, uploaded flat: kernels/common/dr_mesh.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "backend_matrix.hpp"
#include "drape/simulation.hpp"
#include "mesh_fixtures.hpp"
#include "scene/mesh_geometry.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

MeshCollider one_triangle(double thickness, double e, double mu) {
  MeshCollider m;
  m.path = "triangle";
  m.vertices = {{-1, 0, -1}, {1, 0, -1}, {0, 0, 2}};
  m.triangles = {{0, 1, 2}};
  m.thickness = thickness;
  m.restitution = e;
  m.friction = mu;
  return m;
}

MeshCollider floor_square(double half, double thickness, double mu) {
  MeshCollider m;
  m.path = "floor";
  m.vertices = {{-half, 0, -half}, {half, 0, -half}, {half, 0, half}, {-half, 0, half}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};  // split along the diagonal x = z
  m.thickness = thickness;
  m.restitution = 0.0;
  m.friction = mu;
  return m;
}

class MeshColliderTest : public BackendTest {
 protected:
  double eps() const { return epsilon_of(GetParam().precision); }
};

// Radius 0 against a shell 1 mm thick: contact at 0.5 mm, s = (0.03 - 0.0005) / 0.1 of
// the step; the rest of the step is flown at e · 100 m/s away.
TEST_P(MeshColliderTest, ThinTriangleStopsAFastParticleInTheStepItWouldCross) {
  const double dt = 1e-3, t = 1e-3, e = 0.5, y0 = 0.03;
  for (double speed : {100.0, 1e3, 1e5}) {
    SCOPED_TRACE(speed);
    Scene s = empty_scene(dt, 1, Integrator::SymplecticEuler);
    s.gravity = {0, 0, 0};
    s.particles.push_back(particles_at({{0.1, y0, 0.2}}, {{0, -speed, 0}}, 1.0, 0.0));
    s.meshes.push_back(one_triangle(t, e, 0.0));
    Simulation sim(s, options());
    sim.advance();
    const auto p = sim.particles();
    const double s_hit = (y0 - t / 2) / (speed * dt);
    const double y_expected = speed * dt > y0 - t / 2 ? t / 2 + (1 - s_hit) * dt * e * speed : y0 - speed * dt;
    EXPECT_GE(p.positions[0][1], t / 2 * (1 - 1e-4)) << "crossed the shell";
    EXPECT_NEAR(p.velocities[0][1], e * speed, 1e3 * eps() * speed);
    EXPECT_NEAR(p.positions[0][1], y_expected, 1e2 * eps() * speed * dt + 1e-12);
    EXPECT_NEAR(p.positions[0][0], 0.1, 1e-6);
  }
}

// 400 particles from all around at 15 .. 100 m/s (fast enough to arrive within the run) onto a closed icosphere of 1280
// triangles, 1 mm thick: the winding number of every particle stays 0 (outside).
TEST_P(MeshColliderTest, RainNeverEndsInsideAClosedMesh) {
  const double rho = 0.5, dt = 1e-3;
  MeshCollider sphere = icosphere(3, rho);
  sphere.thickness = 1e-3;
  sphere.restitution = 0.4;
  sphere.friction = 0.2;
  const auto world = world_triangles(sphere);
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> speed_of(15.0, 100.0), aim(-0.4, 0.4);
  std::vector<Vec3> x, v;
  for (int i = 0; i < 400; ++i) {
    Vec3 dir{gauss(rng), gauss(rng), gauss(rng)};
    const double len = norm(dir);
    const Vec3 start{dir[0] / len * 0.9, dir[1] / len * 0.9, dir[2] / len * 0.9};
    const Vec3 target{aim(rng), aim(rng), aim(rng)};
    const Vec3 to = sub(target, start);
    const double speed = speed_of(rng) / norm(to);
    x.push_back(start);
    v.push_back({to[0] * speed, to[1] * speed, to[2] * speed});
  }
  Scene s = empty_scene(dt, 40, Integrator::SymplecticEuler);
  s.particles.push_back(particles_at(x, v, 0.01, 0.004));
  s.meshes.push_back(sphere);
  Simulation sim(s, options());
  int bounced = 0;
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() % 4 != 0) continue;
    const auto p = sim.particles();
    for (std::size_t i = 0; i < p.positions.size(); ++i)
      ASSERT_LT(winding_number(world, p.positions[i]), 0.5) << "particle " << i << " inside at step " << sim.step_index();
    if (sim.step_index() == 40)
      for (std::size_t i = 0; i < p.positions.size(); ++i) bounced += dot(p.velocities[i], p.positions[i]) > 0;
  }
  EXPECT_GT(bounced, 300) << "most particles must have hit the sphere and turned back";
}

// The largest angle between a face's normal and the radius through any of its points
// (the corners bound it: a cone around the normal is convex).
double tessellation_angle(const MeshCollider& mesh) {
  double worst = 0;
  for (const auto& t : world_triangles(mesh)) {
    const Vec3 u = sub(t[1], t[0]), w = sub(t[2], t[0]);
    Vec3 n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (const Vec3& c : t) worst = std::max(worst, std::acos(std::min(1.0, dot(n, c) / (norm(n) * norm(c)))));
  }
  return worst;
}

// Bounce off an icosphere of 5120 triangles and off the analytic sphere whose surface
// passes through the shell's outer side at the vertices (radius rho + thickness / 2):
// the outgoing velocities differ only by the normals, at most the tessellation angle
// alpha apart, and v' = v - (1 + e)(v·n) n with Coulomb's tangential cut moves by at most
// 2 (1 + e)(1 + mu) |v| alpha when n turns by alpha.
TEST_P(MeshColliderTest, IcosphereBouncesLikeTheAnalyticSphere) {
  const double rho = 0.5, thickness = 2e-3, r = 0.01, speed = 2.0, dt = 1e-3;
  MeshCollider mesh = icosphere(4, rho);
  ASSERT_EQ(mesh.triangles.size(), 5120u);
  const double alpha = tessellation_angle(mesh);
  ASSERT_LT(alpha, 0.05);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> off(-0.25, 0.25);  // well inside the silhouette
  for (const auto& [e, mu] : {std::pair{1.0, 0.0}, std::pair{0.5, 0.3}}) {
    // Six shots each on cpu; two on a device (500 launches a shot), which walks the same tree.
    const int shots = GetParam().backend == BackendKind::Cpu ? 6 : 2;
    for (int k = 0; k < shots; ++k) {
      const Vec3 x0{off(rng), 0.8, off(rng)};
      const auto final_velocity = [&](bool as_mesh) {
        Scene s = empty_scene(dt, 500, Integrator::SymplecticEuler);
        s.gravity = {0, 0, 0};
        s.particles.push_back(particles_at({x0}, {{0, -speed, 0}}, 1.0, r));
        if (as_mesh) {
          mesh.thickness = thickness;
          mesh.restitution = e;
          mesh.friction = mu;
          s.meshes.push_back(mesh);
        } else {
          Sphere sp;
          sp.radius = rho + thickness / 2;
          sp.restitution = e;
          sp.friction = mu;
          s.spheres.push_back(sp);
        }
        Simulation sim(s, options());
        return run_to_end(sim).velocities[0];
      };
      const Vec3 vm = final_velocity(true), va = final_velocity(false);
      SCOPED_TRACE("e=" + std::to_string(e) + " x0=(" + std::to_string(x0[0]) + ", " + std::to_string(x0[2]) + ")");
      ASSERT_GT(va[1], 0) << "the analytic bounce must have happened within the run";
      EXPECT_LE(norm(sub(vm, va)), 2 * (1 + e) * (1 + mu) * speed * alpha + 1e-6);
      if (e == 1.0 && mu == 0.0) {
        EXPECT_NEAR(norm(vm), speed, 1e3 * eps());  // a mirror keeps the speed
      }
    }
  }
}

// Sliding on a flat two-triangle floor (across its diagonal edge) under gravity g: each
// step the contact takes the step's inward velocity g dt as the normal impulse, so the
// speed falls by mu g dt a step (Coulomb), the height stays at the contact distance, and
// the particle stops after v0 / (mu g), having slid v0² / (2 mu g) to within a step's travel.
TEST_P(MeshColliderTest, SlidingOnAMeshFloorDeceleratesAsCoulombSays) {
  const double g = 9.81, mu = 0.3, dt = 1e-3, r = 0.01, thickness = 2e-3;
  const Vec3 v0{2.0, 0.0, 0.5};
  const double speed0 = norm(v0), reach = r + thickness / 2;
  Scene s = empty_scene(dt, 1000, Integrator::SymplecticEuler);
  s.gravity = {0, -g, 0};
  s.particles.push_back(particles_at({{-1.0, reach, 0.0}}, {v0}, 0.1, r));
  s.meshes.push_back(floor_square(10, thickness, mu));
  Simulation sim(s, options());
  while (!sim.done()) {
    sim.advance();
    const auto p = sim.particles();
    ASSERT_NEAR(p.positions[0][1], reach, 1e-6) << "left the floor at step " << sim.step_index();
    const double expected = std::max(0.0, speed0 - mu * g * dt * static_cast<double>(sim.step_index()));
    const Vec3 vh{p.velocities[0][0], 0, p.velocities[0][2]};
    ASSERT_NEAR(norm(vh), expected, 1e-4 + mu * g * dt * (expected == 0)) << "at step " << sim.step_index();
  }
  const auto p = sim.particles();
  const double slid = norm(sub(p.positions[0], {-1.0, reach, 0.0}));
  EXPECT_NEAR(slid, speed0 * speed0 / (2 * mu * g), 2 * speed0 * dt);
  EXPECT_NEAR(p.positions[0][2] / (p.positions[0][0] + 1.0), 0.25, 1e-3) << "slid off its line";
}

// Cloth vertices are particles of radius the cloth's thickness: a sheet dropped flat onto
// a mesh floor ends at rest with every vertex at the contact distance above it.
TEST_P(MeshColliderTest, ClothComesToRestOnAMeshFloor) {
  const double thickness = 4e-3, cloth_thickness = 0.01, dt = 1e-3;
  Scene s = empty_scene(dt, 600, Integrator::SymplecticEuler);
  Cloth c;
  c.rows = c.cols = 6;
  c.spacing = 0.05;
  c.origin = {-0.125, 0.1, -0.125};
  c.u = {1, 0, 0};
  c.v = {0, 0, 1};
  c.total_mass = 0.05;
  c.structural = {200, 0.05};
  c.shear = {50, 0.01};
  c.thickness = cloth_thickness;
  s.cloths.push_back(c);
  s.meshes.push_back(floor_square(1, thickness, 0.5));
  Simulation sim(s, options());
  const auto p = run_to_end(sim);
  ASSERT_EQ(p.positions.size(), 36u);
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    EXPECT_NEAR(p.positions[i][1], cloth_thickness + thickness / 2, 1e-6) << "vertex " << i;
    EXPECT_LT(norm(p.velocities[i]), 1e-3) << "vertex " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, MeshColliderTest, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
