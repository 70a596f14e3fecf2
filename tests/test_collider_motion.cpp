// Moving and turned colliders on every backend (docs/meshes.md, "Moving and turned
// colliders"): friction on a box (or mesh floor) moving at constant velocity brings a
// resting particle up to the box's speed at Coulomb's rate μ g, and on a turning mesh up
// to the surface velocity ω × r; a sphere sweeping through particles far
// faster than its diameter a step pushes every one (continuous detection against the
// moving surface); a turned box reflects about its analytic face normal at the closed-form
// time; a motion of one key is the static collider bit for bit; the shipped scene runs
// on every backend.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "backend_matrix.hpp"
#include "cpu_reference/collide.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

double norm(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

MeshCollider floor_square(double half, double thickness, double mu) {
  MeshCollider m;
  m.path = "floor";
  m.vertices = {{-half, 0, -half}, {half, 0, -half}, {half, 0, half}, {-half, 0, half}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}};
  m.thickness = thickness;
  m.friction = mu;
  return m;
}

// Moves by (speed, 0, 0) a second for 10 s.
std::vector<MotionKey> sliding_at(double speed) { return {{0.0, {0, 0, 0}, {1, 0, 0, 0}}, {10.0, {10 * speed, 0, 0}, {1, 0, 0, 0}}}; }

struct FrictionCase {
  bool mesh;
  BackendCase backend;
};

std::vector<FrictionCase> friction_cases() {
  std::vector<FrictionCase> out;
  for (const BackendCase& b : all_backend_cases())
    for (bool mesh : {false, true}) out.push_back({mesh, b});
  return out;
}

class MovingFloorTest : public ::testing::TestWithParam<FrictionCase> {
 protected:
  void SetUp() override {
    const std::string why = unavailable_reason(GetParam().backend.backend);
    if (!why.empty()) GTEST_SKIP() << to_string(GetParam().backend.backend) << " not available here: " << why;
  }
};

// The particle starts at rest on the top; the floor moves at V. The relative velocity
// loses μ g dt a step (the resting contact's impulse is the step's g dt), so the
// particle's speed is min(V, μ g t) and it reaches V at t* = V / (μ g), then rides along.
TEST_P(MovingFloorTest, FrictionBringsARestingParticleToTheFloorsSpeedAtMuG) {
  const double g = 9.81, mu = 0.5, dt = 1e-3, r = 0.01, speed = 1.0, thickness = 2e-3;
  const double top = GetParam().mesh ? r + thickness / 2 : r;
  Scene s = empty_scene(dt, 260, Integrator::SymplecticEuler);
  s.gravity = {0, -g, 0};
  s.particles.push_back(particles_at({{0.0, top, 0.0}}, {}, 0.1, r));
  if (GetParam().mesh) {
    s.meshes.push_back(floor_square(5, thickness, mu));
    s.meshes[0].motion = sliding_at(speed);
  } else {
    Box b;
    b.center = {0, -0.5, 0};
    b.half_extents = {5, 0.5, 5};
    b.friction = mu;
    b.motion = sliding_at(speed);
    s.boxes.push_back(b);
  }
  RunOptions o;
  o.backend = GetParam().backend.backend;
  o.precision = GetParam().backend.precision;
  Simulation sim(s, o);
  const double tol = o.precision == Precision::Float32 ? 2e-5 : 1e-9;
  std::int64_t reached = -1;
  while (!sim.done()) {
    sim.advance();
    const auto p = sim.particles();
    const auto n = sim.step_index();
    ASSERT_NEAR(p.positions[0][1], top, 1e-5) << "left the floor at step " << n;
    ASSERT_NEAR(p.velocities[0][1], 0.0, tol) << "at step " << n;
    ASSERT_NEAR(p.velocities[0][2], 0.0, tol) << "at step " << n;
    const double expected = std::min(speed, mu * g * dt * static_cast<double>(n));
    ASSERT_NEAR(p.velocities[0][0], expected, 50 * tol) << "at step " << n;
    if (reached < 0 && p.velocities[0][0] >= speed - 50 * tol) reached = n;
  }
  const double t_star = speed / (mu * g);
  EXPECT_NEAR(static_cast<double>(reached) * dt, t_star, 1.01 * dt);
  // Distance in the world: μ g t*² / 2 while catching up, then V t.
  const double t_end = static_cast<double>(sim.step_index()) * dt;
  const double travelled = 0.5 * mu * g * t_star * t_star + speed * (t_end - t_star);
  EXPECT_NEAR(sim.particles().positions[0][0], travelled, 2 * speed * dt);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, MovingFloorTest, ::testing::ValuesIn(friction_cases()),
                         [](const ::testing::TestParamInfo<FrictionCase>& p) {
                           return std::string(p.param.mesh ? "Mesh_" : "Box_") + to_string(p.param.backend.backend) +
                                  "_" + to_string(p.param.backend.precision);
                         });

// A mesh floor turning about the vertical axis at ω: a particle at rest on it at radius ρ
// is dragged at μ g up to the surface's speed ω ρ (reached after ω ρ / (μ g)) and then
// rides along the circle, friction supplying the centripetal ω² ρ ≪ μ g.
class TurningMesh : public BackendTest {};

TEST_P(TurningMesh, FrictionDragsARestingParticleWithTheSurfaceVelocity) {
  const double g = 9.81, mu = 1.0, dt = 1e-3, r = 0.01, thickness = 2e-3, omega = 1.0, rho = 0.5;
  const double top = r + thickness / 2;
  Scene s = empty_scene(dt, 500, Integrator::SymplecticEuler);
  s.gravity = {0, -g, 0};
  s.particles.push_back(particles_at({{rho, top, 0.0}}, {}, 0.1, r));
  s.meshes.push_back(floor_square(2, thickness, mu));
  const double turn = 2.0 * omega;  // 2 rad over 2 s (slerp takes the shorter arc: keep it below π)
  s.meshes[0].motion = {{0.0, {0, 0, 0}, {1, 0, 0, 0}}, {2.0, {0, 0, 0}, {std::cos(turn / 2), 0, std::sin(turn / 2), 0}}};
  Simulation sim(s, options());
  const auto p = run_to_end(sim);
  const double t = 500 * dt;
  // float32 rounds the surface's pose and the contact at ~1e-7 of a metre a step.
  const double loose = is_float32() ? 1e3 : 1.0;
  const Vec3& x = p.positions[0];
  const Vec3& v = p.velocities[0];
  EXPECT_NEAR(x[1], top, 1e-9 * loose);
  EXPECT_NEAR(std::hypot(x[0], x[2]), rho, 2e-3 * rho) << "drifted off its circle";
  // The surface velocity at x: ω ŷ × x = ω (x_z, 0, −x_x).
  const Vec3 surface{omega * x[2], 0, -omega * x[0]};
  EXPECT_LT(norm({v[0] - surface[0], v[1] - surface[1], v[2] - surface[2]}), 1e-6 * loose) << "not riding with the surface";
  // It lagged the surface only while catching up: its angle is ω t less the lost part
  // ω ρ / (2 μ g) · ω (the spin-up's mean lag), to a step's rounding.
  const double angle = std::atan2(-x[2], x[0]);
  const double spin_up = omega * rho / (mu * g);
  EXPECT_NEAR(angle, omega * (t - 0.5 * spin_up), 3 * omega * dt);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, TurningMesh, ::testing::ValuesIn(all_backend_cases()), case_name);

class MovingSphereTest : public BackendTest {};

// A sphere of radius 0.05 at 20 m/s with dt = 0.01 moves 0.2 m, twice its diameter, a
// step: an end-of-step overlap test misses every particle in its path. Swept in the
// sphere's frame each one is met and, with e = 0 and no friction, leaves with the
// sphere's velocity along the contact normal; none is ever inside it.
TEST_P(MovingSphereTest, ASphereSweepingThroughParticlesPushesEveryOne) {
  const double big_r = 0.05, r = 0.005, speed = 20.0, dt = 0.01;
  Scene s = empty_scene(dt, 14, Integrator::SymplecticEuler);
  s.gravity = {0, 0, 0};
  std::vector<Vec3> x;
  for (int i = 0; i < 10; ++i) x.push_back({0.1 * i + 0.013, (i % 3) * 0.02 - 0.02, 0.0});
  s.particles.push_back(particles_at(x, {}, 0.01, r));
  Sphere sp;
  sp.center = {-0.5, 0, 0};
  sp.radius = big_r;
  sp.motion = {{0.0, {0, 0, 0}, {1, 0, 0, 0}}, {0.1, {speed * 0.1, 0, 0}, {1, 0, 0, 0}}};
  s.spheres.push_back(sp);
  Simulation sim(s, options());
  const double slack = is_float32() ? 1e-5 : 1e-9;
  while (!sim.done()) {
    sim.advance();
    const double t = std::min(0.1, static_cast<double>(sim.step_index()) * dt);
    const Vec3 c{-0.5 + speed * t, 0, 0};
    const auto p = sim.particles();
    for (std::size_t i = 0; i < x.size(); ++i) {
      const Vec3 d{p.positions[i][0] - c[0], p.positions[i][1] - c[1], p.positions[i][2] - c[2]};
      ASSERT_GE(norm(d), big_r + r - slack) << "particle " << i << " inside the sphere at step " << sim.step_index();
    }
  }
  const auto p = sim.particles();
  for (std::size_t i = 0; i < x.size(); ++i) {
    // Pushed along the normal n at first contact: v = (V · n) n, so vx = V nx² > V / 2
    // for these offsets (|ny| ≤ 0.02 / 0.055).
    EXPECT_GT(p.velocities[i][0], 0.5 * speed) << "particle " << i << " was not pushed";
    EXPECT_GT(p.positions[i][0], 1.5 + big_r) << "particle " << i << " stayed behind the sphere";
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, MovingSphereTest, ::testing::ValuesIn(all_backend_cases()), case_name);

// A box turned 30° about z; a point particle falls straight down onto its top face with
// e = 1 and no friction or acceleration: it is reflected about n = R e_y = (−sin 30°,
// cos 30°, 0) at the time it reaches the face plane n · x = h_y, and flies on for the rest
// of the step.
TEST(TurnedBox, ReflectsAboutTheAnalyticNormalAtTheClosedFormTime) {
  using V = Eigen::Vector3d;
  const double angle = M_PI / 6, hy = 0.5, dt = 0.25;
  Box b;
  b.half_extents = {1, hy, 1};
  b.restitution = 1.0;
  b.rotation = {std::cos(angle / 2), 0, 0, std::sin(angle / 2)};
  std::vector<Sphere> spheres;
  std::vector<Box> boxes = {b};
  std::vector<CollisionMesh> meshes;
  reference::PosedColliders posed;
  posed.build(spheres, boxes, meshes);
  ASSERT_EQ(posed.size(), 1u);
  ASSERT_TRUE(boxes.empty());
  posed.prepare(0.0, dt);
  const V v(0, -10, 0), x0(0.1, 2, 0);
  reference::ParticleMotion<double> mo{x0, v, x0 + dt * v, v};
  reference::resolve_collider_impacts<double>(mo, 0.0, dt, {}, spheres, boxes, {}, &posed);
  const V n(-std::sin(angle), std::cos(angle), 0);
  const V reflected = v - 2 * v.dot(n) * n;
  EXPECT_LT((mo.v1 - reflected).norm(), 1e-12);
  const V got_n = (mo.v1 - v).normalized();  // the impulse is along the outward normal
  EXPECT_LT((got_n - n).norm(), 1e-12);
  // n · (x0 + s v) = hy at the impact.
  const double s_time = (hy - n.dot(x0)) / n.dot(v);
  const V expected = x0 + s_time * v + (dt - s_time) * reflected;
  EXPECT_LT((mo.x1 - expected).norm(), 1e-12);
}

// A collider whose motion has one key sits at that pose: the same bits as the collider
// written there (on every backend).
class FixedPoseMotion : public BackendTest {};

TEST_P(FixedPoseMotion, OneKeyIsTheStaticColliderBitForBit) {
  const auto run = [this](bool keyed) {
    Scene s = empty_scene(1e-3, 400, Integrator::SymplecticEuler);
    std::vector<Vec3> x;
    for (int i = 0; i < 12; ++i) x.push_back({0.03 * i - 0.15, 0.2 + 0.01 * i, 0.02 * (i % 4) - 0.03});
    s.particles.push_back(particles_at(x, {}, 0.01, 0.01));
    const Vec3 a{0.1, -0.05, 0.02}, t{-0.03, 0.01, 0.04};
    const std::array<double, 4> q{std::cos(0.2), std::sin(0.2) * 0.6, 0.0, std::sin(0.2) * 0.8};
    MeshCollider m = floor_square(1, 2e-3, 0.3);
    m.rotation = q;
    m.translation = keyed ? a : Vec3{a[0] + t[0], a[1] + t[1], a[2] + t[2]};
    if (keyed) m.motion = {{0.7, t, {1, 0, 0, 0}}};
    s.meshes.push_back(m);
    Box b;
    b.center = keyed ? Vec3{0.3, -0.1, 0} : Vec3{0.3 + t[0], -0.1 + t[1], 0 + t[2]};
    b.half_extents = {0.1, 0.1, 0.1};
    b.friction = 0.2;
    if (keyed) b.motion = {{0.0, t, {1, 0, 0, 0}}};
    s.boxes.push_back(b);
    Simulation sim(s, options());
    return run_to_end(sim);
  };
  const auto a = run(false), b = run(true);
  ASSERT_EQ(a.positions.size(), b.positions.size());
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    EXPECT_EQ(a.positions[i], b.positions[i]) << "particle " << i;
    EXPECT_EQ(a.velocities[i], b.velocities[i]) << "particle " << i;
  }
  // The particles did meet the colliders (in free fall every one would be below -0.45).
  for (std::size_t i = 0; i < a.positions.size(); ++i) EXPECT_GT(a.positions[i][1], -0.3) << "particle " << i;
}

INSTANTIATE_TEST_SUITE_P(AllBackends, FixedPoseMotion, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace

namespace {

// The shipped scene runs on every backend (its first 0.8 s, to stay quick) with every
// particle above the floor and outside the conveyor box at its pose then, and the
// particles on the conveyor's top carried along it by friction.
class MovingCollidersScene : public BackendTest {};

TEST_P(MovingCollidersScene, RunsWithNothingInsideTheConveyor) {
  Scene s = load_scene_file(std::string(DRAPE_SOURCE_DIR) + "/scenes/moving_colliders.json");
  ASSERT_EQ(s.boxes.size(), 2u);
  ASSERT_EQ(s.boxes[1].motion.size(), 2u);
  RunOptions o = options();
  o.steps = 800;
  o.stop_when_unstable = true;
  Simulation sim(s, o);
  const auto p = run_to_end(sim);
  ASSERT_GT(p.positions.size(), 100u);
  const Box& conveyor = s.boxes[1];
  const double u = 800 * s.time.dt / conveyor.motion[1].time;  // its keys run from t = 0, linearly
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    const Vec3& x = p.positions[i];
    EXPECT_GT(x[1], 0.01 - 1e-9) << "particle " << i << " below the floor";
    bool inside = true;
    for (int k = 0; k < 3; ++k) {
      const double c = conveyor.center[k] + u * conveyor.motion[1].translation[k];
      inside = inside && std::fabs(x[k] - c) < conveyor.half_extents[k] + 0.01 - 1e-6;
    }
    EXPECT_FALSE(inside) << "particle " << i << " inside the conveyor";
  }
  const double top = conveyor.center[1] + conveyor.half_extents[1] + 0.01;
  const double speed = conveyor.motion[1].translation[2] / conveyor.motion[1].time;
  double carried = 0;
  int on_top = 0;
  for (std::size_t i = 0; i < p.positions.size(); ++i)
    if (std::fabs(p.positions[i][1] - top) < 1e-6) {
      ++on_top;
      carried += p.velocities[i][2];
    }
  ASSERT_GE(on_top, 10);
  EXPECT_GT(carried / on_top, 0.6 * speed) << on_top << " on the conveyor";
}

INSTANTIATE_TEST_SUITE_P(AllBackends, MovingCollidersScene, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace

namespace {

// The fluid's boundary push-out knows only static axis-aligned colliders: a fluid scene
// with a moving or turned one is refused (exit 2) rather than run with it ignored.
TEST(MovingColliders, FluidScenesRefuseThem) {
  for (bool turned : {false, true}) {
    Scene s = parse_scene(R"({"time": {"dt": 0.001, "steps": 1},
        "fluids": [{"block": {"min": [0, 0, 0], "max": [0.08, 0.08, 0.08]}, "spacing": 0.04}]})",
                          "fluid", ".");
    Box b;
    b.center = {0, -1, 0};
    if (turned)
      b.rotation = {std::sqrt(0.5), 0, std::sqrt(0.5), 0};
    else
      b.motion = sliding_at(0.1);
    s.boxes.push_back(b);
    RunOptions o;
    o.backend = BackendKind::Cpu;
    try {
      Simulation sim(s, o);
      ADD_FAILURE() << "a fluid scene with a " << (turned ? "turned" : "moving") << " box was accepted";
    } catch (const Error& error) {
      EXPECT_EQ(error.code(), ExitCode::BadInput);
      EXPECT_NE(std::string(error.what()).find("fluids with moving colliders or rotated boxes are not supported yet"),
                std::string::npos)
          << error.what();
    }
  }
}

}  // namespace
