// The fused device passes (Backend::symplectic_euler_step, implicit_matvec_dot,
// implicit_cg_advance; kernels/common/dr_cg.h) against Backend's composed defaults,
// called on the same backend object: the same bits in every output entry and every sum,
// on a strained, moving cloth with pins and wind (springs + triangle aerodynamics) and on
// a pile of DEM spheres with cloth. And the kept preconditioner blocks: rebuilt when the
// state's contents or h change (a stale cache would give the old state's answer).
// The cpu backend has a symplectic step of its own (no state copy) but composes the CG
// passes, so it runs the symplectic tests only.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "backend_matrix.hpp"
#include "backends/backend.hpp"
#include "backends/registry.hpp"
#include "integrators/conjugate_gradient.hpp"
#include "pipeline/cloth_builder.hpp"
#include "pipeline/system_builder.hpp"

namespace drape {
namespace {

using testing::BackendCase;


Scene windy_cloth_scene(std::int64_t rows = 17, std::int64_t cols = 23) {
  Scene s = testing::empty_scene(1e-3, 1, Integrator::SymplecticEuler);
  Cloth c;
  c.rows = rows;
  c.cols = cols;
  c.spacing = 0.05;
  c.origin = {-0.5, 1, -0.4};
  c.total_mass = 0.3;
  c.structural = {3000, 0.5};
  c.shear = {800, 0.2};
  c.bend = {60, 0.05};
  c.bend_diagonal = true;
  c.pins = {0, c.cols - 1, 5 * c.cols + 7};
  c.thickness = 0.004;
  c.wind = {2, 0, 1};
  c.drag = 0.8;
  s.cloths.push_back(c);
  s.drag = 0.05;
  return s;
}

// Free spheres in a jittered lattice (many touching) with DEM contacts, over a cloth
// when `with_cloth` (then the cloth-particle forces run too).
Scene dem_scene(bool with_cloth) {
  Scene s = testing::empty_scene(1e-4, 1, Integrator::SymplecticEuler);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.004, 0.004), vel(-0.5, 0.5);
  std::vector<Vec3> x, v;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 9; ++k) {
        x.push_back({0.019 * i + jitter(rng), 0.3 + 0.019 * j + jitter(rng), 0.019 * k + jitter(rng)});
        v.push_back({vel(rng), vel(rng), vel(rng)});
      }
  s.particles.push_back(testing::particles_at(x, v, 0.01, 0.01));
  s.contacts.enabled = true;
  s.contacts.model = ContactModel::Dem;
  s.contacts.friction = 0.3;
  if (with_cloth) {
    Cloth c;
    c.rows = c.cols = 12;
    c.spacing = 0.015;
    c.origin = {0, 0.29, 0};
    c.total_mass = 0.05;
    c.structural = {500, 0.1};
    c.pins = {0, 11};
    c.thickness = 0.01;
    s.cloths.push_back(c);
  }
  return s;
}

struct System {
  SystemLayout layout;
  std::unique_ptr<Backend> backend;
};

System build(const BackendCase& c, Scene scene) {
  System sys;
  const ClothSurfaces surf = expand_cloths(scene);
  sys.layout = build_system(scene, c.precision);
  attach_cloth_aerodynamics(surf, sys.layout.slot_of_id, sys.layout.desc);
  sys.backend = create_backend(c.backend, c.precision);
  sys.backend->initialize(sys.layout.desc);
  return sys;
}

// The layout's state with every free velocity and position disturbed (springs strained,
// dampers and drag at work).
std::vector<Real4> disturbed_state(const SystemLayout& l, std::uint64_t seed) {
  std::vector<Real4> s = l.initial_state;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dx(-0.003, 0.003), dv(-0.8, 0.8);
  const std::size_t n = static_cast<std::size_t>(l.capacity);
  for (std::size_t i = 0; i < n; ++i) {
    if (s[i][3] == 0.0 || s[n + i][3] == 0.0) continue;
    for (int k = 0; k < 3; ++k) s[i][k] += dx(rng), s[n + i][k] += dv(rng);
  }
  return s;
}

std::vector<Real4> random_vectors(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Real4> v(n);
  for (auto& e : v) e = {u(rng), u(rng), u(rng), 0.0};
  return v;
}

std::vector<Real4> read(Backend& b, const DeviceVector& v) {
  std::vector<Real4> out;
  b.download(v, out);
  return out;
}

// Entries equal bit for bit (on xyz: derivative and CG vectors carry no meaning in w
// beyond what the op states, and the compared ops state the same).
void expect_bitwise(const std::vector<Real4>& a, const std::vector<Real4>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  std::size_t differing = 0, first = a.size();
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(a[i].data(), b[i].data(), sizeof(Real4)) != 0) {
      if (first == a.size()) first = i;
      ++differing;
    }
  EXPECT_EQ(differing, 0u) << what << ": " << differing << " of " << a.size() << " entries differ, first at " << first;
}

class FusedOps : public testing::BackendTest {
 protected:
  bool composes_cg() const { return GetParam().backend == BackendKind::Cpu; }
};

TEST_P(FusedOps, SymplecticStepEqualsDerivativeCopyKickDrift) {
  for (const bool dem : {false, true}) {
    System sys = build(GetParam(), dem ? dem_scene(false) : windy_cloth_scene());
    Backend& b = *sys.backend;
    const std::int64_t n = sys.layout.capacity;
    auto u0 = b.allocate(2 * n), fused = b.allocate(2 * n), composed = b.allocate(2 * n), work = b.allocate(2 * n);
    const std::vector<Real4> start = disturbed_state(sys.layout, 3);
    b.upload(*u0, start);
    if (dem) b.broad_phase(*u0);
    const std::vector<Real4> before = read(b, *u0);
    for (const double h : {1e-4, 2.5e-3}) {
      b.symplectic_euler_step(*u0, *fused, *work, h);
      b.Backend::symplectic_euler_step(*u0, *composed, *work, h);
      const std::vector<Real4> f = read(b, *fused), c = read(b, *composed);
      expect_bitwise(f, c, dem ? "dem spheres" : "windy cloth");
      // It moved: the free slots' velocities changed by h a (a test of something).
      double moved = 0.0;
      for (std::size_t i = static_cast<std::size_t>(n); i < f.size(); ++i)
        moved = std::max(moved, std::fabs(f[i][1] - before[i][1]));
      EXPECT_GT(moved, 0.5 * 9.81 * h);
    }
    // The input is untouched (the fused pass reads neighbours from it while writing out).
    expect_bitwise(read(b, *u0), before, "u0 after");
  }
}

// Backend::broad_phase (on cuda one launch for a system this small) against its four ops
// called one by one, on two backend objects built alike, for the bounded and the hashed
// grid, with dead slots (the sentinel key): the same reordered state and ids, and the
// same cell ranges as the DEM forces and the contact pairs read them; then once more
// after a step from that sorted order (the pipeline's every later build).
TEST_P(FusedOps, BroadPhaseEqualsItsFourOps) {
  for (const BroadPhase broad : {BroadPhase::Grid, BroadPhase::HashedGrid}) {
    Scene scene = dem_scene(false);
    scene.contacts.broad_phase = broad;
    System one = build(GetParam(), scene), four = build(GetParam(), scene);
    const std::int64_t n = one.layout.capacity;
    const std::vector<Real4> start = disturbed_state(one.layout, 5);
    auto s1 = one.backend->allocate(2 * n), s4 = four.backend->allocate(2 * n);
    auto w1 = one.backend->allocate(2 * n), w4 = four.backend->allocate(2 * n);
    auto d1 = one.backend->allocate(2 * n), d4 = four.backend->allocate(2 * n);
    one.backend->upload(*s1, start);
    four.backend->upload(*s4, start);
    const std::vector<std::int32_t> dead = {0, 17, 200, static_cast<std::int32_t>(n - 1)};
    one.backend->kill(*s1, dead);
    four.backend->kill(*s4, dead);
    for (int build_no = 0; build_no < 2; ++build_no) {
      SCOPED_TRACE(::testing::Message() << to_string(broad) << ", build " << build_no);
      one.backend->broad_phase(*s1);
      four.backend->grid_keys(*s4);
      four.backend->grid_sort();
      four.backend->grid_cells();
      four.backend->grid_reorder(*s4);
      const std::vector<Real4> sorted = read(*one.backend, *s1);
      expect_bitwise(sorted, read(*four.backend, *s4), "reordered state");
      std::vector<std::int64_t> ids1, ids4;
      one.backend->download_ids(ids1);
      four.backend->download_ids(ids4);
      EXPECT_EQ(ids1, ids4);
      std::vector<std::array<std::int64_t, 2>> p1, p4;
      const std::int64_t c1 = one.backend->count_contacts(*s1, &p1), c4 = four.backend->count_contacts(*s4, &p4);
      EXPECT_EQ(c1, c4);
      EXPECT_EQ(p1, p4);
      EXPECT_GT(c1, 50);  // a pile, not a gas: the ranges matter
      one.backend->derivative(*s1, *d1);
      four.backend->derivative(*s4, *d4);
      expect_bitwise(read(*one.backend, *d1), read(*four.backend, *d4), "DEM derivative");
      // The dead sort behind the live (sentinel key): the live slots come first.
      std::int64_t live = 0;
      for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) live += sorted[static_cast<std::size_t>(n) + i][3] != 0.0;
      for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
        EXPECT_EQ(sorted[static_cast<std::size_t>(n) + i][3] != 0.0, static_cast<std::int64_t>(i) < live) << "slot " << i;
      EXPECT_EQ(live, n - static_cast<std::int64_t>(dead.size()));
      one.backend->symplectic_euler_step(*s1, *w1, *d1, 2e-3);
      four.backend->symplectic_euler_step(*s4, *w4, *d4, 2e-3);
      one.backend->copy(*s1, *w1);
      four.backend->copy(*s4, *w4);
    }
  }
}

// The step with the colliders in its pass (Stepper's fixed-step path) against the step
// followed by collide(u0, u1, h), on spheres (DEM) cut by a plane, a sphere and a box, and
// on the cloth draped through a sphere: same bits, and the colliders did act.
TEST_P(FusedOps, SymplecticCollideStepEqualsStepThenCollide) {
  for (const bool dem : {false, true}) {
    Scene scene = dem ? dem_scene(false) : windy_cloth_scene();
    scene.planes.push_back({{0, 0.33, 0}, {0, 1, 0}, 0.4, 0.3});
    scene.planes.push_back({{0.15, 0, 0}, {-1, 0, 0}, 0.9, 0.0});
    scene.spheres.push_back({dem ? Vec3{0.08, 0.38, 0.08} : Vec3{0.0, 1.2, 0.0}, dem ? 0.03 : 0.35, 0.5, 0.2, {}});
    System probe = build(GetParam(), scene);
    if (probe.backend->supports(kFeatureBoxes))
      scene.boxes.push_back({dem ? Vec3{0.02, 0.4, 0.14} : Vec3{0.3, 1.0, 0.2}, {0.03, 0.02, 0.04}, 0.3, 0.1, {1, 0, 0, 0}, {}});
    System sys = build(GetParam(), scene);
    Backend& b = *sys.backend;
    const std::int64_t n = sys.layout.capacity;
    auto u0 = b.allocate(2 * n), fused = b.allocate(2 * n), composed = b.allocate(2 * n), free_step = b.allocate(2 * n),
         work = b.allocate(2 * n);
    b.upload(*u0, disturbed_state(sys.layout, 6));
    if (dem) b.broad_phase(*u0);
    for (const double h : {1e-4, 2.5e-3}) {
      b.symplectic_euler_collide_step(*u0, *fused, *work, h);
      b.Backend::symplectic_euler_collide_step(*u0, *composed, *work, h);
      b.symplectic_euler_step(*u0, *free_step, *work, h);
      const std::vector<Real4> f = read(b, *fused);
      expect_bitwise(f, read(b, *composed), dem ? "dem spheres and colliders" : "cloth and colliders");
      const std::vector<Real4> g = read(b, *free_step);
      std::size_t resolved = 0;
      for (std::size_t i = 0; i < f.size(); ++i) resolved += std::memcmp(f[i].data(), g[i].data(), sizeof(Real4)) != 0;
      EXPECT_GT(resolved, 10u) << "entries the colliders changed";
    }
  }
}

TEST_P(FusedOps, SymplecticStepWithClothParticleForcesEqualsComposed) {
  System sys = build(GetParam(), dem_scene(true));
  Backend& b = *sys.backend;
  const std::int64_t n = sys.layout.capacity;
  auto u0 = b.allocate(2 * n), fused = b.allocate(2 * n), composed = b.allocate(2 * n), work = b.allocate(2 * n);
  b.upload(*u0, disturbed_state(sys.layout, 4));
  b.broad_phase(*u0);
  b.symplectic_euler_step(*u0, *fused, *work, 1e-4);
  b.Backend::symplectic_euler_step(*u0, *composed, *work, 1e-4);
  expect_bitwise(read(b, *fused), read(b, *composed), "spheres on cloth");
}

TEST_P(FusedOps, ConjugateGradientPassesEqualTheComposedOps) {
  if (composes_cg()) GTEST_SKIP() << "the cpu backend runs Backend's composed CG passes";
  System sys = build(GetParam(), windy_cloth_scene());
  Backend& b = *sys.backend;
  const std::int64_t n = sys.layout.capacity;
  const auto un = static_cast<std::size_t>(n);
  auto state = b.allocate(2 * n);
  b.upload(*state, disturbed_state(sys.layout, 5));
  struct Cg {
    std::unique_ptr<DeviceVector> x, r, z, p, ap;
  };
  auto make = [&]() {
    Cg c{b.allocate(n), b.allocate(n), b.allocate(n), b.allocate(n), b.allocate(n)};
    b.upload(*c.x, random_vectors(un, 11));
    b.upload(*c.r, random_vectors(un, 12));
    b.upload(*c.p, random_vectors(un, 13));
    return c;
  };
  for (const double h : {1.0 / 240, 0.02}) {
    Cg f = make(), c = make();
    const double pap_f = b.implicit_matvec_dot(*state, h, *f.p, *f.ap);
    const double pap_c = b.Backend::implicit_matvec_dot(*state, h, *c.p, *c.ap);
    EXPECT_EQ(pap_f, pap_c);
    EXPECT_GT(pap_f, 0.0);  // A is SPD: p·Ap > 0 for p != 0
    expect_bitwise(read(b, *f.ap), read(b, *c.ap), "A p");
    const double alpha = 0.37;
    const std::array<double, 2> sf = b.implicit_cg_advance(*state, h, alpha, *f.x, *f.r, *f.z, *f.p, *f.ap);
    const std::array<double, 2> sc = b.Backend::implicit_cg_advance(*state, h, alpha, *c.x, *c.r, *c.z, *c.p, *c.ap);
    EXPECT_EQ(sf[0], sc[0]) << "r.r";
    EXPECT_EQ(sf[1], sc[1]) << "r.z";
    EXPECT_GT(sf[0], 0.0);
    expect_bitwise(read(b, *f.x), read(b, *c.x), "x");
    expect_bitwise(read(b, *f.r), read(b, *c.r), "r");
    expect_bitwise(read(b, *f.z), read(b, *c.z), "z");
    // The sums are those of the vectors: r·r and r·z against dot().
    EXPECT_EQ(sf[0], b.dot(*f.r, *f.r));
    EXPECT_EQ(sf[1], b.dot(*f.r, *f.z));
  }
}

// Backend's CG loop with its scalars on the device (cuda, opencl: cg_start / cg_iterate /
// cg_outcome) against the default loop on the host over the same ops, from a real start
// (r = b = the implicit Euler right-hand side, z = P⁻¹ r, p = z): the same x, r, z, p
// bits, iterations, final |r| and stop, for a solve that converges inside a batch (the
// queued iterations after the stop must do nothing), one stopped by max_iterations, and
// batches of odd sizes. The converged x solves the system (|b − A x| against |b|).
struct CgLoopCase {
  const char* what;
  double tolerance;
  std::int64_t max_iterations, batch;
  CgStop stop;
};

// The device loop (one backend object) against Backend's host loop (another, built alike:
// on one object, a backend that keeps the default — OpenCL without fp64 — would share the
// default's state between the two runs) over the scene's cloth.
void expect_device_loop_equals_host_loop(const BackendCase& backend, const Scene& scene,
                                         std::initializer_list<CgLoopCase> cases) {
  System dev_sys = build(backend, scene), host_sys = build(backend, scene);
  const std::int64_t n = dev_sys.layout.capacity;
  const std::vector<Real4> start_state = disturbed_state(dev_sys.layout, 5);
  const double h = 1.0 / 240;
  struct Cg {
    std::unique_ptr<DeviceVector> state, rhs, x, r, z, p, ap;
    CgLoop loop;
  };
  auto start = [&](Backend& b, double tolerance, std::int64_t max_iterations) {
    Cg c{b.allocate(2 * n), b.allocate(n), b.allocate(n), b.allocate(n), b.allocate(n), b.allocate(n),
         b.allocate(n), {}};
    b.upload(*c.state, start_state);
    const ConjugateGradientWorkspace ws{c.x.get(), c.rhs.get(), c.r.get(), c.z.get(), c.p.get(), c.ap.get()};
    c.loop = start_conjugate_gradient(b, *c.state, h, tolerance, max_iterations, ws);
    return c;
  };
  Backend &db = *dev_sys.backend, &hb = *host_sys.backend;
  for (const CgLoopCase& k : cases) {
    SCOPED_TRACE(k.what);
    Cg dev = start(db, k.tolerance, k.max_iterations), host = start(hb, k.tolerance, k.max_iterations);
    ASSERT_GT(dev.loop.b_norm, 0.0);
    ASSERT_EQ(dev.loop.rz, host.loop.rz);
    db.cg_start(dev.loop);
    hb.Backend::cg_start(host.loop);
    CgOutcome d = db.cg_outcome(), o = hb.Backend::cg_outcome();
    for (std::int64_t queued = 0; d.stop == CgStop::Running && queued < k.max_iterations; queued += k.batch) {
      db.cg_iterate(*dev.state, h, *dev.x, *dev.r, *dev.z, *dev.p, *dev.ap, k.batch);
      hb.Backend::cg_iterate(*host.state, h, *host.x, *host.r, *host.z, *host.p, *host.ap, k.batch);
      d = db.cg_outcome();
      o = hb.Backend::cg_outcome();
      ASSERT_EQ(d.stop, o.stop);
      ASSERT_EQ(d.iterations, o.iterations);
      ASSERT_EQ(d.r_norm, o.r_norm);
    }
    EXPECT_EQ(d.stop, k.stop);
    if (k.stop == CgStop::MaxIterations) {
      EXPECT_EQ(d.iterations, k.max_iterations);
    }
    EXPECT_GT(d.iterations, 3);
    for (const auto& [what, a, c] : {std::tuple{"x", dev.x.get(), host.x.get()}, {"r", dev.r.get(), host.r.get()},
                                     {"z", dev.z.get(), host.z.get()}, {"p", dev.p.get(), host.p.get()}})
      expect_bitwise(read(db, *a), read(hb, *c), what);
    if (k.stop == CgStop::Converged) {
      EXPECT_LE(d.r_norm, k.tolerance * dev.loop.b_norm);
      db.implicit_matvec(*dev.state, h, *dev.x, *dev.ap);
      db.combine(*dev.ap, *dev.rhs, {-1.0}, {dev.ap.get()});  // b − A x
      EXPECT_LE(std::sqrt(db.dot(*dev.ap, *dev.ap)), 3.0 * k.tolerance * dev.loop.b_norm) << "the true residual";
    }
  }
}

TEST_P(FusedOps, ConjugateGradientLoopEqualsTheHostLoop) {
  if (composes_cg()) GTEST_SKIP() << "the cpu backend runs Backend's host CG loop";
  expect_device_loop_equals_host_loop(GetParam(), windy_cloth_scene(),
                                      {{"converges", 1e-4, 1000, 8, CgStop::Converged},
                                       {"max_iterations", 1e-30, 13, 5, CgStop::MaxIterations},
                                       {"batches of 3", 1e-4, 1000, 3, CgStop::Converged}});
}

// Past 256 groups the loop's finishers stage their partials in several strides of the one
// group (dr_cg_stage_partials): a 260 x 260 cloth has 265 groups of partials.
TEST_P(FusedOps, ConjugateGradientLoopEqualsTheHostLoopPastOneStagingStride) {
  if (composes_cg()) GTEST_SKIP() << "the cpu backend runs Backend's host CG loop";
  expect_device_loop_equals_host_loop(GetParam(), windy_cloth_scene(260, 260),
                                      {{"max_iterations", 1e-30, 5, 5, CgStop::MaxIterations}});
}

// The solve reports |b − A x| / |b| of its final x, not CG's recurrence residual: the
// two agree while rounding is small and part in float32, whose true residual levels off
// far above a tolerance of 1e-12 that the recurrence still reaches.
TEST_P(FusedOps, ConjugateGradientReportsTheTrueResidual) {
  System sys = build(GetParam(), windy_cloth_scene());
  Backend& b = *sys.backend;
  const std::int64_t n = sys.layout.capacity;
  const double h = 1.0 / 60;
  auto state = b.allocate(2 * n), rhs = b.allocate(n), x = b.allocate(n), r = b.allocate(n), z = b.allocate(n),
       p = b.allocate(n), ap = b.allocate(n), check = b.allocate(n);
  b.upload(*state, disturbed_state(sys.layout, 5));
  const ConjugateGradientWorkspace ws{x.get(), rhs.get(), r.get(), z.get(), p.get(), ap.get()};
  const auto true_residual = [&] {
    b.implicit_matvec(*state, h, *x, *check);
    b.combine(*check, *rhs, {-1.0}, {check.get()});
    return std::sqrt(b.dot(*check, *check) / b.dot(*rhs, *rhs));
  };
  const ConjugateGradientResult loose = solve_implicit_euler_system(b, *state, h, 1e-4, 5000, ws);
  EXPECT_TRUE(loose.converged);
  EXPECT_DOUBLE_EQ(loose.relative_residual, true_residual());
  EXPECT_LE(loose.relative_residual, 1e-4);
  const ConjugateGradientResult tight = solve_implicit_euler_system(b, *state, h, 1e-12, 5000, ws);
  EXPECT_TRUE(tight.converged) << "the recurrence reaches 1e-12 in both precisions";
  EXPECT_DOUBLE_EQ(tight.relative_residual, true_residual());
  if (b.precision() == Precision::Float32)
    EXPECT_GT(tight.relative_residual, 1e-9) << "float32 cannot resolve 1e-12";
  else
    EXPECT_LE(tight.relative_residual, 1e-11);
}

// b = 0 (x = 0 solves it; an empty system has nothing else) stops at cg_start on every
// backend: the device loops have no kernel that would set the stop later.
TEST_P(FusedOps, ConjugateGradientLoopWithZeroRightHandSideStopsAtOnce) {
  System sys = build(GetParam(), windy_cloth_scene());
  Backend& b = *sys.backend;
  const std::int64_t n = sys.layout.capacity;
  auto state = b.allocate(2 * n), x = b.allocate(n), r = b.allocate(n), z = b.allocate(n), p = b.allocate(n),
       ap = b.allocate(n);
  b.upload(*state, disturbed_state(sys.layout, 5));
  b.cg_start(CgLoop{0.0, 0.0, 1e-4, 100});
  EXPECT_EQ(b.cg_outcome().stop, CgStop::Converged);
  b.cg_iterate(*state, 1.0 / 240, *x, *r, *z, *p, *ap, 8);
  const CgOutcome out = b.cg_outcome();
  EXPECT_EQ(out.stop, CgStop::Converged);
  EXPECT_EQ(out.iterations, 0);
  EXPECT_EQ(out.r_norm, 0.0);
}

TEST_P(FusedOps, KeptPreconditionerFollowsTheStateAndTheStep) {
  if (composes_cg()) GTEST_SKIP() << "the cpu backend's block cache is tested in test_cpu_fast_paths.cpp";
  System sys = build(GetParam(), windy_cloth_scene());
  Backend& b = *sys.backend;
  const std::int64_t n = sys.layout.capacity;
  const auto un = static_cast<std::size_t>(n);
  auto state = b.allocate(2 * n), in = b.allocate(n), z = b.allocate(n);
  b.upload(*in, random_vectors(un, 21));
  const std::vector<Real4> s1 = disturbed_state(sys.layout, 31), s2 = disturbed_state(sys.layout, 32);
  // What a backend that never saw another state or step answers.
  auto fresh = [&](const std::vector<Real4>& s, double h) {
    System other = build(GetParam(), windy_cloth_scene());
    auto st = other.backend->allocate(2 * n), v = other.backend->allocate(n), out = other.backend->allocate(n);
    other.backend->upload(*st, s);
    other.backend->upload(*v, random_vectors(un, 21));
    other.backend->implicit_precondition(*st, h, *v, *out);
    return read(*other.backend, *out);
  };
  b.upload(*state, s1);
  b.implicit_precondition(*state, 0.01, *in, *z);
  const std::vector<Real4> z11 = read(b, *z);
  expect_bitwise(z11, fresh(s1, 0.01), "state 1, h 0.01");
  b.upload(*state, s2);  // same vector, new contents
  b.implicit_precondition(*state, 0.01, *in, *z);
  const std::vector<Real4> z21 = read(b, *z);
  expect_bitwise(z21, fresh(s2, 0.01), "state 2 uploaded into the same vector");
  b.implicit_precondition(*state, 0.03, *in, *z);
  expect_bitwise(read(b, *z), fresh(s2, 0.03), "state 2, h 0.03");
  // A state changed in place by an op (the implicit update) is a new state too.
  auto dv = b.allocate(n);
  b.upload(*dv, random_vectors(un, 41));
  b.implicit_update(*state, *dv, 0.05);
  b.implicit_precondition(*state, 0.03, *in, *z);
  expect_bitwise(read(b, *z), fresh(read(b, *state), 0.03), "state after implicit_update");
  // The states differ enough that a stale block would have shown.
  std::size_t same = 0;
  for (std::size_t i = 0; i < un; ++i) same += std::memcmp(z11[i].data(), z21[i].data(), sizeof(Real4)) == 0;
  EXPECT_LT(same, un / 2);
}

INSTANTIATE_TEST_SUITE_P(AllBackends, FusedOps, ::testing::ValuesIn(testing::all_backend_cases()), testing::case_name);

}  // namespace
}  // namespace drape
