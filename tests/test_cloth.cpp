// Cloth (issue 4): the cloth builder, the spring terms and their Jacobians, the filtered
// implicit system, statics (discrete catenary, hanging cloth), stiffness, energy, pins,
// colliders (planes, spheres, boxes), aerodynamics, backend agreement, CG reporting, the
// scene keys and the feature flags. Every physics body runs on every backend × precision;
// a backend lacking a feature the scene needs skips with the reason.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "backend_matrix.hpp"
#include "backends/registry.hpp"
#include "cpu_reference/spring_terms.hpp"
#include "drape/error.hpp"
#include "drape/scene_io.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {
namespace {

using testing::BackendTest;
using testing::all_backend_cases;
using testing::case_name;
using testing::empty_scene;
using testing::particles_at;
namespace fs = std::filesystem;

// ---- helpers -------------------------------------------------------------------------

Cloth grid_cloth(std::int64_t rows, std::int64_t cols, double spacing, Vec3 origin, Vec3 u, Vec3 v, double total_mass,
                 ClothSprings structural, ClothSprings shear = {}, ClothSprings bend = {}) {
  Cloth c;
  c.rows = rows;
  c.cols = cols;
  c.spacing = spacing;
  c.origin = origin;
  c.u = u;
  c.v = v;
  c.total_mass = total_mass;
  c.structural = structural;
  c.shear = shear;
  c.bend = bend;
  return c;
}

// A vertical cloth hanging from its two top corners (rows go down).
Cloth hanging_cloth(std::int64_t n, double stiffness, double damping) {
  Cloth c = grid_cloth(n, n, 0.05, {0, 1, 0}, {1, 0, 0}, {0, -1, 0}, 0.1, {stiffness, damping},
                       {stiffness / 4, damping / 4}, {stiffness / 20, damping / 20});
  c.pins = {0, n - 1};
  return c;
}

double norm3(const Vec3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

// Whether the backend of this case has every feature `features` names; else the reason.
std::string missing_feature(BackendKind kind, Precision p, const std::vector<const char*>& features) {
  const auto backend = create_backend(kind, p);
  for (const char* f : features)
    if (!backend->supports(f)) return std::string(to_string(kind)) + " does not support " + f + " yet";
  return "";
}

#define SKIP_WITHOUT(...)                                                                  \
  do {                                                                                     \
    const std::string why_ = missing_feature(GetParam().backend, precision(), {__VA_ARGS__}); \
    if (!why_.empty()) GTEST_SKIP() << why_;                                               \
  } while (0)

// A backend initialised with a scene's system (cloths expanded), for operator-level tests.
struct BuiltSystem {
  Scene scene;
  ClothSurfaces surfaces;
  SystemLayout layout;
  std::unique_ptr<Backend> backend;
};

BuiltSystem build_on(BackendKind kind, Precision p, Scene scene) {
  BuiltSystem b;
  b.scene = std::move(scene);
  b.surfaces = expand_cloths(b.scene);
  b.layout = build_system(b.scene, p);
  attach_cloth_aerodynamics(b.surfaces, b.layout.slot_of_id, b.layout.desc);
  b.backend = create_backend(kind, p);
  b.backend->initialize(b.layout.desc);
  return b;
}

// The net force on each declared particle of a scene (springs with rest lengths from the
// initial positions, gravity), evaluated on the host in double.
std::vector<Vec3> host_residual_forces(const Scene& scene, const std::vector<Vec3>& x) {
  std::vector<Vec3> x0, f(x.size(), Vec3{0, 0, 0});
  std::vector<double> mass;
  for (const auto& g : scene.particles)
    for (const auto& p : g.positions) {
      x0.push_back(p);
      mass.push_back(g.mass);
    }
  using V = Eigen::Vector3d;
  auto ev = [](const Vec3& a) { return V(a[0], a[1], a[2]); };
  for (const Spring& s : scene.springs) {
    const double rest = s.rest_length ? *s.rest_length : norm3(sub(x0[s.a], x0[s.b]));
    SpringLink link{0, rest, s.stiffness, 0.0};
    const V fa = reference::spring_force<double>(ev(x[s.a]), V::Zero(), ev(x[s.b]), V::Zero(), link);
    for (int k = 0; k < 3; ++k) {
      f[s.a][k] += fa[k];
      f[s.b][k] -= fa[k];
    }
  }
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int k = 0; k < 3; ++k) f[i][k] += mass[i] * scene.gravity[k];
  return f;
}

// ---- the cloth builder -----------------------------------------------------------------

TEST(ClothBuilder, GridSpringsTrianglesIdsAndMass) {
  Scene s = empty_scene(0.01, 1, Integrator::SymplecticEuler);
  s.particles.push_back(particles_at({{5, 5, 5}, {6, 6, 6}}, {}, 1.0));  // ids 0, 1
  const std::int64_t R = 5, C = 7;
  Cloth c = grid_cloth(R, C, 0.1, {1, 2, 3}, {1, 0, 0}, {0, 0, 1}, 3.5, {100, 1}, {50, 0.5}, {10, 0.1});
  c.bend_diagonal = true;
  c.pins = {0, C - 1};
  c.thickness = 0.01;
  s.cloths.push_back(c);
  const ClothSurfaces surf = expand_cloths(s);
  EXPECT_TRUE(s.cloths.empty());
  EXPECT_EQ(surf.first_id, 2);
  EXPECT_EQ(surf.vertex_count, R * C);
  EXPECT_EQ(s.declared_particle_count(), 2 + R * C);
  // Positions row-major: vertex (r, c) at origin + c·spacing·u + r·spacing·v.
  std::vector<Vec3> x;
  std::vector<bool> pinned;
  for (const auto& g : s.particles)
    for (const auto& p : g.positions) {
      x.push_back(p);
      pinned.push_back(g.pinned);
      if (&g != &s.particles.front()) {
        EXPECT_DOUBLE_EQ(g.mass, 3.5 / double(R * C));
        EXPECT_DOUBLE_EQ(g.radius, 0.01);
      }
    }
  for (std::int64_t r = 0; r < R; ++r)
    for (std::int64_t col = 0; col < C; ++col) {
      const Vec3& p = x[static_cast<std::size_t>(2 + r * C + col)];
      EXPECT_NEAR(p[0], 1 + 0.1 * col, 1e-12);
      EXPECT_NEAR(p[1], 2, 1e-12);
      EXPECT_NEAR(p[2], 3 + 0.1 * r, 1e-12);
      EXPECT_EQ(pinned[static_cast<std::size_t>(2 + r * C + col)], r == 0 && (col == 0 || col == C - 1));
    }
  std::int64_t structural = 0, shear = 0, bend = 0;
  for (const Spring& sp : s.springs) {
    if (sp.stiffness == 100) ++structural;
    if (sp.stiffness == 50) ++shear;
    if (sp.stiffness == 10) ++bend;
    EXPECT_GE(sp.a, 2);
    EXPECT_GE(sp.b, 2);
  }
  EXPECT_EQ(structural, R * (C - 1) + C * (R - 1));
  EXPECT_EQ(shear, 2 * (R - 1) * (C - 1));
  EXPECT_EQ(bend, R * (C - 2) + C * (R - 2) + 2 * (R - 2) * (C - 2));
  EXPECT_EQ(static_cast<std::int64_t>(surf.triangles.size()), 2 * (R - 1) * (C - 1));
  // An interior vertex gathers 4 + 4 + 8 springs (structural, shear, bend with diagonals).
  const SystemLayout layout = build_system(s, Precision::Float64);
  const std::size_t mid = static_cast<std::size_t>(2 + 2 * C + 3);
  EXPECT_EQ(layout.desc.link_offsets[mid + 1] - layout.desc.link_offsets[mid], 16);
}

TEST(ClothBuilder, ObjMeshEdgesAndBendsAcrossInteriorEdges) {
  const fs::path dir = fs::temp_directory_path() / ("drape_cloth_obj_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "quad.obj");
    out << "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nv 2 0 0\nf 1 2 3\nf 1 3 4\nf 2 5 3\n";
  }
  const std::string text = R"({"time": {"dt": 0.01, "steps": 1},
    "cloth": [{"mesh": "quad.obj", "total_mass": 1, "structural": {"stiffness": 10}, "bend": {"stiffness": 1},
               "pins": [0]}]})";
  Scene s = parse_scene(text, "mesh", dir);
  fs::remove_all(dir);
  ASSERT_EQ(s.cloths.size(), 1u);
  EXPECT_EQ(s.cloths[0].mesh_vertices.size(), 5u);
  EXPECT_EQ(s.cloths[0].mesh_triangles.size(), 3u);
  const ClothSurfaces surf = expand_cloths(s);
  std::int64_t edges = 0, bends = 0;
  for (const Spring& sp : s.springs) (sp.stiffness == 10 ? edges : bends) += 1;
  EXPECT_EQ(edges, 7);  // 01 12 20 23 30 14 42
  EXPECT_EQ(bends, 2);  // across 0-2 (1-3) and across 1-2 (0-4)
  EXPECT_EQ(surf.triangles.size(), 3u);
}

// ---- spring terms: exact Jacobians against finite differences (float64) ---------------

TEST(ClothSpringTerms, ExactJacobiansMatchFiniteDifferences) {
  using V = Eigen::Vector3d;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const V xi(u(rng), u(rng), u(rng)), xj(u(rng), u(rng), u(rng)), vi(u(rng), u(rng), u(rng)),
        vj(u(rng), u(rng), u(rng));
    const double l = (xi - xj).norm();
    SpringLink link{0, l * (trial % 2 ? 0.7 : 1.4), 100.0 + trial, 0.3};  // stretched and compressed
    const Eigen::Matrix3d k_exact = reference::spring_stiffness_block<double>(xi, xj, link, false);
    Eigen::Matrix3d jx, jv;
    const double h = 1e-6;
    for (int d = 0; d < 3; ++d) {
      V e = V::Zero();
      e[d] = h;
      // ∂f/∂x at the relative velocity zero (the damping term's x-derivative is dropped).
      jx.col(d) = (reference::spring_force<double>(xi + e, V::Zero(), xj, V::Zero(), link) -
                   reference::spring_force<double>(xi - e, V::Zero(), xj, V::Zero(), link)) / (2 * h);
      jv.col(d) = (reference::spring_force<double>(xi, vi + e, xj, vj, link) -
                   reference::spring_force<double>(xi, vi - e, xj, vj, link)) / (2 * h);
    }
    const double scale = k_exact.norm();
    EXPECT_LT((k_exact + jx).norm(), 1e-6 * scale) << "trial " << trial;
    const V n = (xi - xj) / l;
    EXPECT_LT((jv + link.damping * n * n.transpose()).norm(), 1e-6 * link.damping) << "trial " << trial;
    // ∂f_i/∂x_j = −∂f_i/∂x_i (the force depends on xi − xj only).
    Eigen::Matrix3d jxj;
    for (int d = 0; d < 3; ++d) {
      V e = V::Zero();
      e[d] = h;
      jxj.col(d) = (reference::spring_force<double>(xi, V::Zero(), xj + e, V::Zero(), link) -
                    reference::spring_force<double>(xi, V::Zero(), xj - e, V::Zero(), link)) / (2 * h);
    }
    EXPECT_LT((jxj - k_exact).norm(), 1e-6 * scale);
    // The filtered block is the exact one for a stretched spring, and PSD always.
    const Eigen::Matrix3d k_filtered = reference::spring_stiffness_block<double>(xi, xj, link, true);
    if (l >= link.rest_length) {
      EXPECT_LT((k_filtered - k_exact).norm(), 1e-12 * scale);
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(k_filtered);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12 * scale);
  }
}

// ---- the backends' implicit system ----------------------------------------------------

class ClothBackend : public BackendTest {};

// A 3×3 cloth with a pin, in a random state; `stretch` scales the rest grid.
std::vector<Real4> random_cloth_state(const SystemLayout& layout, double stretch, double velocity, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Real4> s = layout.initial_state;
  const auto n = static_cast<std::size_t>(layout.capacity);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) s[i][k] = s[i][k] * stretch + 0.004 * u(rng);
    if (s[i][3] != 0.0)
      for (int k = 0; k < 3; ++k) s[n + i][k] = velocity * u(rng);
  }
  return s;
}

Scene small_cloth_scene(double drag = 0.0) {
  Scene s = empty_scene(0.01, 1, Integrator::ImplicitEuler);
  s.gravity = {0, 0, 0};
  s.drag = drag;
  Cloth c = grid_cloth(3, 3, 0.1, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}, 0.9, {200, 0.7}, {80, 0.3}, {20, 0.1});
  c.bend_diagonal = true;
  c.pins = {0};
  s.cloths.push_back(c);
  return s;
}

// A (dense) from implicit_matvec on basis vectors.
Eigen::MatrixXd system_matrix(Backend& b, const DeviceVector& state, double h, std::int64_t n) {
  Eigen::MatrixXd a(3 * n, 3 * n);
  auto in = b.allocate(n), out = b.allocate(n);
  std::vector<Real4> e(static_cast<std::size_t>(n)), r;
  for (std::int64_t j = 0; j < 3 * n; ++j) {
    std::fill(e.begin(), e.end(), Real4{0, 0, 0, 0});
    e[static_cast<std::size_t>(j / 3)][j % 3] = 1.0;
    b.upload(*in, e);
    b.implicit_matvec(state, h, *in, *out);
    b.download(*out, r);
    for (std::int64_t i = 0; i < 3 * n; ++i) a(i, j) = r[static_cast<std::size_t>(i / 3)][i % 3];
  }
  return a;
}

// Stretched springs and zero velocity: the filtered matrix is the exact one, and it must
// equal M − h ∂f/∂v − h² ∂f/∂x from finite differences of the backend's derivative().
TEST_P(ClothBackend, ImplicitMatrixMatchesFiniteDifferencesOfTheForce) {
  BuiltSystem sys = build_on(GetParam().backend, precision(), small_cloth_scene(0.5));
  Backend& b = *sys.backend;
  const std::int64_t n = sys.layout.capacity;
  const double h = 0.01;
  std::vector<Real4> s0 = random_cloth_state(sys.layout, 1.3, 0.0, 3);
  auto state = b.allocate(2 * n), deriv = b.allocate(2 * n);
  b.upload(*state, s0);
  const Eigen::MatrixXd a = system_matrix(b, *state, h, n);

  const double eps = is_float32() ? 1e-3 : 1e-6;
  auto force = [&](const std::vector<Real4>& s) {  // m (a − g) = m a (g = 0)
    std::vector<Real4> d;
    b.upload(*state, s);
    b.derivative(*state, *deriv);
    b.download(*deriv, d);
    Eigen::VectorXd f(3 * n);
    for (std::int64_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k)
        f[3 * i + k] = s[i][3] == 0.0 ? 0.0 : d[static_cast<std::size_t>(n + i)][k] / s[static_cast<std::size_t>(i)][3];
    return f;
  };
  Eigen::MatrixXd fd(3 * n, 3 * n);
  for (std::int64_t j = 0; j < 3 * n; ++j) {
    const auto slot = static_cast<std::size_t>(j / 3);
    const int k = static_cast<int>(j % 3);
    auto sp = s0, sm = s0;
    sp[slot][k] += eps;
    sm[slot][k] -= eps;
    const Eigen::VectorXd jx = (force(sp) - force(sm)) / (2 * eps);
    sp = s0;
    sm = s0;
    sp[static_cast<std::size_t>(n) + slot][k] += eps;
    sm[static_cast<std::size_t>(n) + slot][k] -= eps;
    const Eigen::VectorXd jv = (force(sp) - force(sm)) / (2 * eps);
    for (std::int64_t i = 0; i < 3 * n; ++i) {
      const double m = s0[static_cast<std::size_t>(i / 3)][3] == 0.0 ? 0.0 : 1.0 / s0[static_cast<std::size_t>(i / 3)][3];
      fd(i, j) = (i == j ? m : 0.0) - h * jv[i] - h * h * jx[i];
    }
  }
  const double scale = a.cwiseAbs().maxCoeff();
  const double tol = is_float32() ? 2e-3 : 1e-6;
  for (std::int64_t i = 0; i < 3 * n; ++i) {
    const bool pinned_row = s0[static_cast<std::size_t>(i / 3)][3] == 0.0;
    for (std::int64_t j = 0; j < 3 * n; ++j) {
      const bool pinned_col = s0[static_cast<std::size_t>(j / 3)][3] == 0.0;
      if (pinned_row) {
        EXPECT_EQ(a(i, j), i == j ? 1.0 : 0.0) << "pinned rows act as the identity";
      } else if (!pinned_col) {
        EXPECT_NEAR(a(i, j), fd(i, j), tol * scale) << "entry " << i << ", " << j;
      }
    }
  }
}

// Random states with compressed and stretched springs and random velocities: the
// filtered system matrix is symmetric positive definite.
TEST_P(ClothBackend, FilteredSystemMatrixIsSymmetricPositiveDefinite) {
  BuiltSystem sys = build_on(GetParam().backend, precision(), small_cloth_scene(0.2));
  Backend& b = *sys.backend;
  const std::int64_t n = sys.layout.capacity;
  auto state = b.allocate(2 * n);
  for (unsigned seed = 0; seed < 6; ++seed) {
    b.upload(*state, random_cloth_state(sys.layout, seed % 2 ? 0.6 : 1.2, 1.0, seed));
    for (double h : {1e-3, 1.0 / 60, 0.1}) {
      const Eigen::MatrixXd a = system_matrix(b, *state, h, n);
      const double scale = a.cwiseAbs().maxCoeff();
      EXPECT_LE((a - a.transpose()).cwiseAbs().maxCoeff(), (is_float32() ? 1e-6 : 1e-13) * scale);
      const Eigen::MatrixXd sym = 0.5 * (a + a.transpose());
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sym);
      EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << "seed " << seed << ", h " << h;
    }
  }
}

// ---- statics ---------------------------------------------------------------------------

// A chain of N nodes pinned at both ends settles where the discrete catenary is: the
// equilibrium of the spring and gravity forces, found here independently by Newton.
TEST_P(ClothBackend, HangingChainMatchesTheDiscreteCatenary) {
  const int N = 16;
  const double k = 500, rest = 0.1, mass = 0.01;
  std::vector<Vec3> x(N);
  for (int i = 0; i < N; ++i) {
    const double t = double(i) / (N - 1);
    x[i] = {t, -1.6 * t * (1 - t), 0};
  }
  Scene s = empty_scene(0.05, 600, Integrator::ImplicitEuler);
  s.drag = 2.0;
  s.time.cg_tolerance = 1e-12;
  s.time.cg_max_iterations = 2000;
  s.particles.push_back(particles_at({x[0]}, {}, mass, 0, true));
  s.particles.push_back(particles_at(std::vector<Vec3>(x.begin() + 1, x.end() - 1), {}, mass));
  s.particles.push_back(particles_at({x[N - 1]}, {}, mass, 0, true));
  for (int i = 0; i + 1 < N; ++i) {
    Spring sp;
    sp.a = i;
    sp.b = i + 1;
    sp.stiffness = k;
    sp.damping = 0.5;
    sp.rest_length = rest;
    s.springs.push_back(sp);
  }
  // Newton on the free nodes: F(x) = Σ spring forces + m g = 0, exact Jacobian.
  using V = Eigen::Vector3d;
  const int F = N - 2;
  Eigen::VectorXd q(3 * F);
  for (int i = 0; i < F; ++i)
    for (int d = 0; d < 3; ++d) q[3 * i + d] = x[i + 1][d];
  auto node = [&](const Eigen::VectorXd& qq, int i) -> V {
    if (i == 0 || i == N - 1) return V(x[i][0], x[i][1], x[i][2]);
    return qq.segment<3>(3 * (i - 1));
  };
  const SpringLink link{0, rest, k, 0};
  auto residual = [&](const Eigen::VectorXd& qq) {
    Eigen::VectorXd r(3 * F);
    for (int i = 1; i < N - 1; ++i) {
      V f = mass * V(s.gravity[0], s.gravity[1], s.gravity[2]);
      for (int j : {i - 1, i + 1}) f += reference::spring_force<double>(node(qq, i), V::Zero(), node(qq, j), V::Zero(), link);
      r.segment<3>(3 * (i - 1)) = f;
    }
    return r;
  };
  for (int it = 0; it < 100; ++it) {
    const Eigen::VectorXd r = residual(q);
    if (r.norm() < 1e-13) break;
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(3 * F, 3 * F);  // ∂F/∂q = −K
    for (int i = 1; i < N - 1; ++i)
      for (int o : {i - 1, i + 1}) {
        const Eigen::Matrix3d kb = reference::spring_stiffness_block<double>(node(q, i), node(q, o), link, false);
        j.block<3, 3>(3 * (i - 1), 3 * (i - 1)) -= kb;
        if (o >= 1 && o <= N - 2) j.block<3, 3>(3 * (i - 1), 3 * (o - 1)) += kb;
      }
    const Eigen::VectorXd step = j.fullPivLu().solve(-r);
    double t = 1.0;
    while (t > 1e-4 && residual(q + t * step).norm() > (1 - 1e-4 * t) * r.norm()) t *= 0.5;
    q += t * step;
  }
  ASSERT_LT(residual(q).norm(), 1e-9) << "Newton did not converge: the reference is not valid";

  Simulation sim(s, options());
  const ParticleSnapshot p = testing::run_to_end(sim);
  const double tol = is_float32() ? 2e-3 : 1e-6;
  double worst = 0;
  for (int i = 1; i < N - 1; ++i)
    for (int d = 0; d < 3; ++d) worst = std::max(worst, std::abs(p.positions[i][d] - q[3 * (i - 1) + d]));
  EXPECT_LT(worst, tol) << "largest distance from the discrete catenary, m";
  EXPECT_LT(q[3 * (F / 2) + 1], -0.3);  // it does hang
}

TEST_P(ClothBackend, HangingClothComesToRest) {
  Scene s = empty_scene(0.02, 500, Integrator::ImplicitEuler);
  s.drag = 2.0;
  s.time.cg_tolerance = 1e-10;
  s.cloths.push_back(hanging_cloth(8, 400, 0.2));
  Simulation sim(s, options());
  const ParticleSnapshot p = testing::run_to_end(sim);
  const std::vector<Vec3> f = host_residual_forces(sim.scene(), p.positions);
  const double weight = 0.1 / 64 * 9.81;
  double worst = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    if (i != 0 && i != 7) worst = std::max(worst, norm3(f[i]));
  EXPECT_LT(worst, (is_float32() ? 2e-2 : 1e-3) * weight) << "largest net force on a free vertex, N";
  EXPECT_LT(p.positions[60][1], 1 - 7 * 0.05) << "the cloth hangs below its rest height";
}

// ---- stiffness, energy, pins -----------------------------------------------------------

Scene stiff_scene(Integrator integrator, std::int64_t steps) {
  Scene s = empty_scene(1.0 / 60, steps, integrator);
  s.cloths.push_back(hanging_cloth(6, 1e6, 10.0));
  return s;
}

TEST_P(ClothBackend, ImplicitStaysBoundedWhereExplicitDiverges) {
  {
    Simulation explicit_sim(stiff_scene(Integrator::SymplecticEuler, 120), options());
    EXPECT_THROW(testing::run_to_end(explicit_sim), UnstableError);
  }
  Simulation sim(stiff_scene(Integrator::ImplicitEuler, 120), options());
  double max_speed = 0;
  while (!sim.done()) {
    sim.advance();
    max_speed = std::max(max_speed, sim.stats().max_speed);
  }
  const ParticleSnapshot p = sim.particles();
  EXPECT_LT(max_speed, 5.0);
  for (const Vec3& x : p.positions) {
    EXPECT_TRUE(std::isfinite(x[0]) && std::isfinite(x[1]) && std::isfinite(x[2]));
    EXPECT_LT(norm3(sub(x, {0.125, 0.875, 0})), 1.0);
  }
}

TEST_P(ClothBackend, UndampedSymplecticKeepsEnergyAndImplicitDampsIt) {
  auto scene = [](Integrator integrator, double dt, std::int64_t steps) {
    Scene s = empty_scene(dt, steps, integrator);
    Cloth c = hanging_cloth(6, 200, 0.0);
    c.pins = {0};  // swings
    s.cloths.push_back(c);
    return s;
  };
  Simulation sym(scene(Integrator::SymplecticEuler, 2e-4, 5000), options());
  const SimulationStats s0 = sym.stats();
  const double e0 = s0.kinetic_energy + s0.potential_energy;
  double lo = e0, hi = e0, swing = 0;
  while (!sym.done()) {
    sym.advance();
    if (sym.step_index() % 50 == 0) {
      const SimulationStats st = sym.stats();
      const double e = st.kinetic_energy + st.potential_energy;
      lo = std::min(lo, e);
      hi = std::max(hi, e);
      swing = std::max(swing, st.kinetic_energy);
    }
  }
  EXPECT_GT(swing, 0.01) << "the cloth swings";
  EXPECT_LT((hi - lo) / swing, 0.02) << "energy range relative to the largest kinetic energy";

  Simulation imp(scene(Integrator::ImplicitEuler, 1e-2, 100), options());
  double prev = e0, last = e0;
  while (!imp.done()) {
    imp.advance();
    const SimulationStats st = imp.stats();
    last = st.kinetic_energy + st.potential_energy;
    EXPECT_LE(last, prev + 1e-3 * swing) << "implicit Euler never adds energy (step " << imp.step_index() << ")";
    prev = last;
  }
  EXPECT_LT(last, e0 - 0.3 * swing) << "implicit Euler damps the swing";
}

TEST_P(ClothBackend, PinnedVerticesNeverMove) {
  Scene s = empty_scene(2e-4, 400, Integrator::SymplecticEuler);
  Cloth c = hanging_cloth(8, 300, 0.1);
  c.pins = {0, 3, 7, 20};
  s.cloths.push_back(c);
  Simulation sim(s, options());
  const ParticleSnapshot before = sim.particles();
  const ParticleSnapshot after = testing::run_to_end(sim);
  for (auto pin : c.pins) {
    EXPECT_EQ(after.positions[pin], before.positions[pin]) << "pin " << pin;
    EXPECT_EQ(after.velocities[pin], (Vec3{0, 0, 0}));
  }
  EXPECT_GT(norm3(sub(after.positions[63], before.positions[63])), 1e-3);
}

// ---- colliders -------------------------------------------------------------------------

void expect_outside_colliders(const Scene& s, const ParticleSnapshot& p, double tol, const std::string& when) {
  for (std::size_t i = 0; i < p.positions.size(); ++i) {
    const Vec3& x = p.positions[i];
    const double r = p.radii[i];
    for (const Plane& pl : s.planes) {
      const double d = (x[0] - pl.point[0]) * pl.normal[0] + (x[1] - pl.point[1]) * pl.normal[1] +
                       (x[2] - pl.point[2]) * pl.normal[2];
      ASSERT_GE(d, r - tol) << "vertex " << i << " crossed a plane " << when;
    }
    for (const Sphere& sp : s.spheres)
      ASSERT_GE(norm3(sub(x, sp.center)), sp.radius + r - tol) << "vertex " << i << " entered a sphere " << when;
    for (const Box& b : s.boxes) {
      double depth = 1e300;  // how far inside the inflated box (negative: outside)
      for (int k = 0; k < 3; ++k) depth = std::min(depth, b.half_extents[k] + r - std::abs(x[k] - b.center[k]));
      ASSERT_LE(depth, tol) << "vertex " << i << " entered a box " << when;
    }
  }
}

Scene draped_scene(bool with_box) {
  Scene s = empty_scene(5e-3, 160, Integrator::ImplicitEuler);
  s.time.cg_tolerance = 1e-6;
  s.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.0, 0.4});
  s.spheres.push_back({{0, 0.3, 0}, 0.2, 0.0, 0.3, {}});
  if (with_box) s.boxes.push_back({{0.35, 0.1, 0.0}, {0.1, 0.1, 0.3}, 0.0, 0.3, {1, 0, 0, 0}, {}});
  Cloth c = grid_cloth(12, 12, 0.06, {-0.33, 0.55, -0.33}, {1, 0, 0}, {0, 0, 1}, 0.2, {800, 0.1}, {200, 0.05}, {20, 0.01});
  c.thickness = 0.01;
  s.cloths.push_back(c);
  return s;
}

TEST_P(ClothBackend, NoVertexCrossesAPlaneOrSphere) {
  const Scene s = draped_scene(false);
  Simulation sim(s, options());
  const double tol = is_float32() ? 1e-5 : 1e-9;
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() % 4 == 0) expect_outside_colliders(s, sim.particles(), tol, "at step " + std::to_string(sim.step_index()));
  }
  const ParticleSnapshot p = sim.particles();
  double lowest = 1e9;
  for (const auto& x : p.positions) lowest = std::min(lowest, x[1]);
  EXPECT_LT(lowest, 0.3) << "the cloth drapes below the top of the sphere";
}

TEST_P(ClothBackend, NoVertexEntersABox) {
  SKIP_WITHOUT(kFeatureBoxes);
  const Scene s = draped_scene(true);
  Simulation sim(s, options());
  const double tol = is_float32() ? 1e-5 : 1e-9;
  while (!sim.done()) {
    sim.advance();
    if (sim.step_index() % 4 == 0) expect_outside_colliders(s, sim.particles(), tol, "at step " + std::to_string(sim.step_index()));
  }
}

// A fast particle never tunnels through a thin box; a slow one comes to rest on top.
TEST_P(ClothBackend, BoxesStopParticlesAtAnySpeed) {
  SKIP_WITHOUT(kFeatureBoxes);
  Scene s = empty_scene(1e-3, 200, Integrator::SymplecticEuler);
  s.boxes.push_back({{0, 0, 0}, {1, 0.01, 1}, 0.5, 0.0, {1, 0, 0, 0}, {}});
  s.time.steps = 600;
  s.particles.push_back(particles_at({{0, 0.5, 0}, {0.2, 0.05, 0}, {-0.9, 0.1, 0.5}}, {{0, -1e5, 0}, {0, 0, 0}, {3e3, -1e3, 0}},
                                     0.1, 0.005));
  Simulation sim(s, options());
  while (!sim.done()) {
    sim.advance();
    const ParticleSnapshot p = sim.particles();
    for (std::size_t i = 0; i < p.positions.size(); ++i) {
      const Vec3& x = p.positions[i];
      if (std::abs(x[0]) < 1.005 && std::abs(x[2]) < 1.005) {
        ASSERT_GT(x[1], 0.0) << "particle " << i << " tunnelled";
      }
    }
  }
  EXPECT_NEAR(sim.particles().positions[1][1], 0.015, 1e-3) << "rests on the top face";
}

// ---- aerodynamics ----------------------------------------------------------------------

TEST_P(ClothBackend, TriangleAeroMatchesTheModel) {
  SKIP_WITHOUT(kFeatureTriangleAero);
  // One free right triangle in the xz-plane (normal ±y), area 0.5·a², no gravity.
  const double a = 0.2, drag = 1.5;
  Scene s = empty_scene(1e-3, 1, Integrator::SymplecticEuler);
  s.gravity = {0, 0, 0};
  Cloth c;
  c.mesh_path = "in code";
  c.mesh_vertices = {{0, 0, 0}, {a, 0, 0}, {0, 0, a}};
  c.mesh_triangles = {{0, 1, 2}};
  c.total_mass = 0.3;
  c.drag = drag;
  c.wind = {1.0, 4.0, 0.0};  // in the plane: no force from the x part
  s.cloths.push_back(c);
  BuiltSystem sys = build_on(GetParam().backend, precision(), s);
  const std::int64_t n = sys.layout.capacity;
  auto state = sys.backend->allocate(2 * n), deriv = sys.backend->allocate(2 * n);
  std::vector<Real4> st = sys.layout.initial_state, d;
  for (int i = 0; i < 3; ++i) st[static_cast<std::size_t>(n + i)] = {0.5, -1.0, 2.0, 1.0};  // moving
  sys.backend->upload(*state, st);
  sys.backend->derivative(*state, *deriv);
  sys.backend->download(*deriv, d);
  // v_rel = (0.5, −1, 2) − (1, 4, 0): normal part −5 along y; f = −drag·area·(−5)·ŷ.
  const double total = -drag * 0.5 * a * a * (-5.0);
  const double m = 0.1;
  const double tol = is_float32() ? 1e-5 : 1e-12;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(d[static_cast<std::size_t>(n + i)][0], 0.0, tol);
    EXPECT_NEAR(d[static_cast<std::size_t>(n + i)][1], total / 3 / m, tol * 10);
    EXPECT_NEAR(d[static_cast<std::size_t>(n + i)][2], 0.0, tol);
  }
}

TEST_P(ClothBackend, FlagInTheWindStreamsDownwindAndKeepsItsPins) {
  SKIP_WITHOUT(kFeatureTriangleAero);
  Scene s = empty_scene(2e-4, 2500, Integrator::SymplecticEuler);
  Cloth c = grid_cloth(8, 12, 0.05, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, 0.05, {300, 0.05}, {80, 0.02}, {10, 0.01});
  c.pins = {0, 7 * 12};
  c.wind = {3, 0, 8};  // the x part is normal to the flag: the model's only push
  c.drag = 1.0;
  s.cloths.push_back(c);
  Simulation sim(s, options());
  const ParticleSnapshot before = sim.particles();
  const ParticleSnapshot after = testing::run_to_end(sim);
  EXPECT_EQ(after.positions[0], before.positions[0]);
  EXPECT_EQ(after.positions[84], before.positions[84]);
  // Without wind the flag stays in its plane (x = 0); with it, it swings downwind.
  Scene calm = s;
  calm.cloths[0].wind = {0, 0, 0};
  Simulation still(calm, options());
  const ParticleSnapshot no_wind = testing::run_to_end(still);
  EXPECT_NEAR(no_wind.positions[95][0], 0.0, 1e-6);
  EXPECT_GT(after.positions[95][0], 0.02) << "the free corner moved downwind, m";
  EXPECT_GT(after.positions[11][0], 0.02);
}

// ---- agreement, CG -----------------------------------------------------------------------

// A hanging cloth swinging from one pin is not chaotic: 100 steps agree closely. A cloth
// draping over a sphere buckles, and buckling amplifies rounding differences (measured
// on opencl float64: 1e-16 until the first contact, 1e-12 at step 40, 3e-4 m at step
// 100), so that scene is compared through its first contacts only.
TEST_P(ClothBackend, AgreesWithCpuOver100Steps) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "cpu is the reference";
  struct Case {
    const char* what;
    Scene scene;
  };
  std::vector<Case> cases;
  for (Integrator integrator : {Integrator::SymplecticEuler, Integrator::Verlet, Integrator::Rk4, Integrator::ImplicitEuler}) {
    Scene s = empty_scene(integrator == Integrator::ImplicitEuler ? 1e-2 : 5e-4, 100, integrator);
    s.drag = 0.1;
    Cloth c = hanging_cloth(8, 500, 0.2);
    c.pins = {0};
    s.cloths.push_back(c);
    s.planes.push_back({{0, 0.6, 0}, {0, 1, 0}, 0.2, 0.3});  // reached by the swinging corner
    cases.push_back({to_string(integrator), s});
  }
  Scene draped = draped_scene(false);
  draped.time.steps = 40;
  cases.push_back({"implicit_euler draped on a sphere, 40 steps", draped});
  for (Case& c : cases) {
    c.scene.time.cg_tolerance = 1e-10;
    RunOptions ref_opts;
    ref_opts.backend = BackendKind::Cpu;
    ref_opts.precision = Precision::Float64;
    Simulation ref(c.scene, ref_opts);
    if (is_float32()) c.scene.time.cg_tolerance = 1e-5;  // what float32 can reach
    Simulation sim(c.scene, options());
    const ParticleSnapshot a = testing::run_to_end(sim), b = testing::run_to_end(ref);
    ASSERT_EQ(a.positions.size(), b.positions.size());
    double worst = 0;
    for (std::size_t i = 0; i < a.positions.size(); ++i) worst = std::max(worst, norm3(sub(a.positions[i], b.positions[i])));
    EXPECT_LT(worst, is_float32() ? 1e-3 : 1e-8) << c.what << ": largest position difference, m";
  }
}

TEST_P(ClothBackend, ConjugateGradientsReachTheToleranceOrSaySo) {
  Scene s = empty_scene(1.0 / 60, 20, Integrator::ImplicitEuler);
  s.time.cg_tolerance = is_float32() ? 1e-4 : 1e-8;
  s.cloths.push_back(hanging_cloth(8, 1e4, 1.0));
  {
    Simulation sim(s, options());
    testing::run_to_end(sim);
    const SimulationStats st = sim.stats();
    EXPECT_EQ(st.cg_failures, 0);
    EXPECT_LE(st.cg_residual, s.time.cg_tolerance);
    EXPECT_GT(st.cg_iterations, 20);
  }
  s.time.cg_max_iterations = 2;
  Simulation starved(s, options());
  testing::run_to_end(starved);
  const SimulationStats st = starved.stats();
  EXPECT_EQ(st.cg_failures, 20);
  EXPECT_GT(st.cg_residual, s.time.cg_tolerance);
  EXPECT_EQ(st.cg_iterations, 40);
}

// A backend without a feature refuses the scene up front, naming it.
TEST_P(ClothBackend, UnsupportedFeaturesAreRefusedCleanly) {
  Scene s = draped_scene(true);
  s.cloths[0].drag = 0.5;
  const auto backend = create_backend(GetParam().backend, precision());
  for (const auto& f : Backend::foundation_features()) EXPECT_TRUE(backend->supports(f)) << f;
  EXPECT_FALSE(backend->supports("no_such_feature"));
  const bool all = backend->supports(kFeatureBoxes) && backend->supports(kFeatureTriangleAero);
  if (all) {
    EXPECT_NO_THROW(Simulation(s, options()));
    return;
  }
  try {
    Simulation sim(s, options());
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::BadInput);
    EXPECT_NE(std::string(e.what()).find("does not support"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("use --backend cpu"), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ClothBackend, ::testing::ValuesIn(all_backend_cases()), case_name);

// ---- frames carry the surfaces -----------------------------------------------------------

TEST(ClothFrames, SnapshotTrianglesIndexTheVertexArrays) {
  Scene s = empty_scene(1e-3, 2, Integrator::SymplecticEuler);
  s.particles.push_back(particles_at({{0, 5, 0}}, {}, 1.0));
  s.cloths.push_back(grid_cloth(3, 4, 0.1, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, 1.0, {10, 0}));
  Emitter e;
  e.rate = 1000;
  e.max_particles = 5;
  e.mass = 1;
  e.lifetime = 1;
  s.emitters.push_back(e);
  RunOptions o;
  o.backend = BackendKind::Cpu;
  Simulation sim(s, o);
  testing::run_to_end(sim);
  const ParticleSnapshot p = sim.particles();
  ASSERT_EQ(p.triangles.size(), 12u);
  for (const auto& t : p.triangles)
    for (auto i : t) {
      ASSERT_LT(i, static_cast<std::int64_t>(p.ids.size()));
      EXPECT_GE(p.ids[static_cast<std::size_t>(i)], 1);
      EXPECT_LE(p.ids[static_cast<std::size_t>(i)], 12);
    }
  EXPECT_EQ(p.ids[static_cast<std::size_t>(p.triangles[0][0])], 1);  // vertex (0, 0) is particle 1
}

// ---- the CLI -------------------------------------------------------------------------------

struct CliRun {
  int code = -1;
  std::string err;
};

CliRun run_cli(const fs::path& dir, const std::string& scene_text, const std::string& args) {
  fs::create_directories(dir);
  { std::ofstream(dir / "scene.json") << scene_text; }
  const std::string cmd = std::string(DRAPE_CLI_PATH) + " run '" + (dir / "scene.json").string() + "' --out '" +
                          (dir / "out").string() + "' --quiet " + args + " 2>'" + (dir / "err.txt").string() + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(dir / "err.txt");
  r.err.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

fs::path temp_dir(const std::string& tag) {
  static std::atomic<int> k{0};
  return fs::temp_directory_path() / ("drape_cloth_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(k++));
}

const char* kStiffScene = R"({
  "time": { "dt": 0.016666666666666666, "steps": 60, "output_every": 5, "integrator": "%s" },
  "cloth": [ { "grid": { "rows": 6, "cols": 6, "spacing": 0.05, "origin": [0, 1, 0], "u": [1, 0, 0], "v": [0, -1, 0] },
               "total_mass": 0.1, "structural": { "stiffness": 1e6, "damping": 10 }, "pins": [[0, 0], [0, 5]] } ] })";

std::string stiff_json(const char* integrator) {
  std::string s = kStiffScene;
  s.replace(s.find("%s"), 2, integrator);
  return s;
}

TEST(ClothCli, StiffExplicitRunEndsWithExit3AndReadableOutput) {
  const fs::path dir = temp_dir("stiff");
  const CliRun r = run_cli(dir, stiff_json("symplectic_euler"), "--backend cpu --format ply");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.err.find("unstable"), std::string::npos) << r.err;
  std::ifstream in(dir / "out" / "stats.json");
  const nlohmann::json stats = nlohmann::json::parse(in);  // complete JSON, not a torn file
  ASSERT_GE(stats["frames"].size(), 1u);
  for (const auto& f : stats["frames"]) EXPECT_TRUE(f["kinetic_energy"].is_number()) << f.dump();
  const fs::path ok_dir = temp_dir("stiff_ok");
  const CliRun ok = run_cli(ok_dir, stiff_json("implicit_euler"), "--backend cpu --format none");
  EXPECT_EQ(ok.code, 0) << ok.err;
  fs::remove_all(dir);
  fs::remove_all(ok_dir);
}

TEST(ClothCli, StatsCarryCgCountersAndStarvedCgWarns) {
  std::string text = stiff_json("implicit_euler");
  text.replace(text.find("\"steps\": 60"), 11, "\"steps\": 10, \"cg_max_iterations\": 1");
  const fs::path dir = temp_dir("cg");
  const CliRun r = run_cli(dir, text, "--backend cpu --format none");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("conjugate gradients did not reach"), std::string::npos) << r.err;
  std::ifstream in(dir / "out" / "stats.json");
  const nlohmann::json stats = nlohmann::json::parse(in);
  const auto& last = stats["frames"].back();
  EXPECT_TRUE(last["cg_iterations"].is_number_integer());
  EXPECT_GT(last["cg_residual"].get<double>(), 1e-8);
  EXPECT_GT(last["cg_failures"].get<int>(), 0);
  fs::remove_all(dir);
}

// ---- scene keys ------------------------------------------------------------------------------

std::string cloth_scene(const std::string& cloth) {
  return R"({"time": {"dt": 0.01, "steps": 1}, "cloth": [)" + cloth + "]}";
}
const std::string kGrid = R"("grid": {"rows": 4, "cols": 5, "spacing": 0.1})";
const std::string kOk = kGrid + R"(, "total_mass": 1, "structural": {"stiffness": 10})";

std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "t", fs::temp_directory_path());
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ClothScene, ParsesTheIssueExample) {
  const Scene s = parse_scene(R"({"time": {"dt": 0.01, "steps": 1},
    "boxes": [{"center": [0, 0.5, 0], "half_extents": [0.5, 0.5, 0.5], "restitution": 0.2, "friction": 0.3}],
    "cloth": [{"grid": {"rows": 64, "cols": 64, "spacing": 0.02, "origin": [0, 1, 0], "u": [1, 0, 0], "v": [0, 0, 1]},
      "total_mass": 0.2, "structural": {"stiffness": 5000, "damping": 1}, "shear": {"stiffness": 500},
      "bend": {"stiffness": 50, "damping": 0.1, "diagonal": true}, "pins": [[0, 0], [0, 63], 100],
      "thickness": 0.005, "wind": [1, 0, 0], "drag": 0.5}]})", "t");
  ASSERT_EQ(s.cloths.size(), 1u);
  const Cloth& c = s.cloths[0];
  EXPECT_EQ(c.rows, 64);
  EXPECT_EQ(c.pins, (std::vector<std::int64_t>{0, 63, 100}));
  EXPECT_TRUE(c.bend_diagonal);
  EXPECT_EQ(c.bend.damping, 0.1);
  EXPECT_EQ(c.wind, (Vec3{1, 0, 0}));
  ASSERT_EQ(s.boxes.size(), 1u);
  EXPECT_EQ(s.boxes[0].friction, 0.3);
}

TEST(ClothScene, MalformedClothAndBoxesNameTheKey) {
  struct Row {
    const char* label;
    std::string text;
    std::string path, shown;
  };
  const std::vector<Row> rows = {
      {"cloth not an array", R"({"time": {"dt": 0.01, "steps": 1}, "cloth": {}})", "cloth", "must be an array"},
      {"no grid or mesh", cloth_scene(R"({"total_mass": 1})"), "cloth[0]", "needs one of \"grid\", \"mesh\""},
      {"both grid and mesh", cloth_scene("{" + kOk + R"(, "mesh": "a.obj"})"), "cloth[0].mesh", "cannot be given together"},
      {"unknown key", cloth_scene("{" + kOk + R"(, "stiffness": 3})"), "cloth[0].stiffness", "unknown key"},
      {"typo", cloth_scene("{" + kOk + R"(, "thicknes": 3})"), "cloth[0].thicknes", "did you mean \"thickness\""},
      {"rows 1", cloth_scene(R"({"grid": {"rows": 1, "cols": 5, "spacing": 0.1}, "total_mass": 1, "structural": {"stiffness": 1}})"),
       "cloth[0].grid.rows", "got 1"},
      {"spacing 0", cloth_scene(R"({"grid": {"rows": 3, "cols": 5, "spacing": 0}, "total_mass": 1, "structural": {"stiffness": 1}})"),
       "cloth[0].grid.spacing", "must be > 0"},
      {"u parallel to v", cloth_scene(R"({"grid": {"rows": 3, "cols": 5, "spacing": 1, "u": [1, 0, 0], "v": [2, 0, 0]},
        "total_mass": 1, "structural": {"stiffness": 1}})"), "cloth[0].grid.v", "parallel"},
      {"too many vertices", cloth_scene(R"({"grid": {"rows": 100000, "cols": 100000, "spacing": 1}, "total_mass": 1,
        "structural": {"stiffness": 1}})"), "cloth[0].grid", "over the limit"},
      {"mass missing", cloth_scene("{" + kGrid + R"(, "structural": {"stiffness": 10}})"), "cloth[0].total_mass", "required"},
      {"mass negative", cloth_scene("{" + kGrid + R"(, "total_mass": -1, "structural": {"stiffness": 10}})"),
       "cloth[0].total_mass", "got -1"},
      {"structural missing", cloth_scene("{" + kGrid + R"(, "total_mass": 1})"), "cloth[0].structural", "required"},
      {"stiffness negative", cloth_scene("{" + kGrid + R"(, "total_mass": 1, "structural": {"stiffness": -5}})"),
       "cloth[0].structural.stiffness", "got -5"},
      {"shear damping string", cloth_scene("{" + kOk + R"(, "shear": {"stiffness": 1, "damping": "x"}})"),
       "cloth[0].shear.damping", "must be a number"},
      {"diagonal on shear", cloth_scene("{" + kOk + R"(, "shear": {"stiffness": 1, "diagonal": true}})"),
       "cloth[0].shear.diagonal", "unknown key"},
      {"pin row out of range", cloth_scene("{" + kOk + R"(, "pins": [[4, 0]]})"), "cloth[0].pins[0][0]", "[0, 3]"},
      {"pin col out of range", cloth_scene("{" + kOk + R"(, "pins": [[0, 5]]})"), "cloth[0].pins[0][1]", "[0, 4]"},
      {"pin index out of range", cloth_scene("{" + kOk + R"(, "pins": [20]})"), "cloth[0].pins[0]", "no vertex 20"},
      {"pin triple", cloth_scene("{" + kOk + R"(, "pins": [[0, 1, 2]]})"), "cloth[0].pins[0]", "[row, col] pair"},
      {"pin twice", cloth_scene("{" + kOk + R"(, "pins": [[0, 1], 1]})"), "cloth[0].pins[1]", "pinned twice"},
      {"pins not an array", cloth_scene("{" + kOk + R"(, "pins": 3})"), "cloth[0].pins", "must be an array"},
      {"thickness negative", cloth_scene("{" + kOk + R"(, "thickness": -0.1})"), "cloth[0].thickness", "got -0.1"},
      {"wind of 2", cloth_scene("{" + kOk + R"(, "wind": [1, 2]})"), "cloth[0].wind", "3 numbers"},
      {"drag negative", cloth_scene("{" + kOk + R"(, "drag": -1})"), "cloth[0].drag", "got -1"},
      {"mesh missing file", cloth_scene(R"({"mesh": "no_such.obj", "total_mass": 1, "structural": {"stiffness": 1}})"),
       "cloth[0].mesh", "cannot open mesh file"},
      {"mesh empty name", cloth_scene(R"({"mesh": "", "total_mass": 1, "structural": {"stiffness": 1}})"), "cloth[0].mesh",
       "must name an OBJ file"},
      {"second cloth", cloth_scene("{" + kOk + "}, {" + kGrid + "}"), "cloth[1].total_mass", "required"},
      {"box half extents zero", R"({"time": {"dt": 0.01, "steps": 1}, "particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0}],
        "boxes": [{"half_extents": [1, 0, 1]}]})", "boxes[0].half_extents", "must be > 0"},
      {"box half extents missing", R"({"time": {"dt": 0.01, "steps": 1}, "particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0}],
        "boxes": [{"center": [1, 0, 1]}]})", "boxes[0].half_extents", "required"},
      {"box restitution", R"({"time": {"dt": 0.01, "steps": 1}, "particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0}],
        "boxes": [{"half_extents": [1, 1, 1], "restitution": 2}]})", "boxes[0].restitution", "got 2"},
      {"box typo", R"({"time": {"dt": 0.01, "steps": 1}, "particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0}],
        "boxes": [{"half_extent": [1, 1, 1]}]})", "boxes[0].half_extent", "did you mean \"half_extents\""},
      // No close name (a min/max box): the message lists the keys a box takes.
      {"box min max", R"({"time": {"dt": 0.01, "steps": 1}, "particles": [{"positions": [[0, 0, 0]], "mass": 1, "radius": 0}],
        "boxes": [{"max": [1, 1, 1]}]})", "boxes[0].max", "unknown key; this object takes center, half_extents"},
  };
  for (const Row& row : rows) {
    SCOPED_TRACE(row.label);
    const std::string message = error_of(row.text);
    EXPECT_EQ(message.rfind(row.path + ": ", 0), 0u) << "message: " << message << "\nexpected path: " << row.path;
    EXPECT_NE(message.find(row.shown), std::string::npos) << "message: " << message << "\nexpected: " << row.shown;
  }
}

TEST(ClothScene, MeshErrorsNameTheFile) {
  const fs::path dir = temp_dir("objerr");
  fs::create_directories(dir);
  { std::ofstream(dir / "points.obj") << "v 0 0 0\nv 1 0 0\n"; }
  { std::ofstream(dir / "bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n"; }
  auto err = [&](const std::string& file) {
    try {
      parse_scene(cloth_scene(R"({"mesh": ")" + file + R"(", "total_mass": 1, "structural": {"stiffness": 1}})"), "t", dir);
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err("points.obj").find("has no faces"), std::string::npos) << err("points.obj");
  const std::string bad = err("bad.obj");
  EXPECT_EQ(bad.rfind("cloth[0].mesh: ", 0), 0u) << bad;
  fs::remove_all(dir);
}

TEST(ClothScene, ExampleScenesParse) {
  for (const char* name : {"flag", "drape_sphere", "fold", "sheet_1000"}) {
    SCOPED_TRACE(name);
    const Scene s = load_scene_file(fs::path(DRAPE_SOURCE_DIR) / "scenes" / (std::string(name) + ".json"));
    EXPECT_EQ(s.cloths.size(), 1u);
  }
}

}  // namespace
}  // namespace drape
