// Every Backend operation of the device backends (opencl, cuda), in each precision,
// against the cpu reference of the same precision on random states: a few thousand
// slots with pinned (x.w = 0) and dead (v.w = 0) ones, random springs (CSR, some
// compressed, one with coincident ends), planes, spheres and boxes crossed at high speed,
// emitters, per-slot ids and aerodynamic triangles; then the broad phase and contacts
// (grid, hashed grid, brute force; dem and impulse) on random piles: all in one cell,
// negative coordinates, 1e4 offsets, a tiny hash table (collisions), clamped grid borders.
// Tolerances (per component, relative to max(|a|, |b|, 1e-6 · max|reference|)):
//   float64: 1e-10   (the kernels evaluate the oracle's formulas in its order; measured
//                     differences are a few ulp)
//   float32: 1e-4
// Reductions must also be bitwise identical when repeated.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "backends/backend.hpp"
#include "backends/registry.hpp"
#include "drape/error.hpp"

namespace drape {
namespace {

struct OpsCase {
  BackendKind kind;
  Precision precision;
};

void PrintTo(const OpsCase& c, std::ostream* os) {
  *os << (c.kind == BackendKind::Cuda ? "cuda " : "opencl ") << to_string(c.precision);
}

std::string ops_case_name(const ::testing::TestParamInfo<OpsCase>& info) {
  return std::string(info.param.kind == BackendKind::Cuda ? "cuda" : "opencl") + "_" +
         (info.param.precision == Precision::Float64 ? "float64" : "float32");
}

std::vector<OpsCase> ops_cases() {
  std::vector<OpsCase> c;
  for ([[maybe_unused]] Precision p : {Precision::Float64, Precision::Float32}) {  // unused with no device backend
#ifdef DRAPE_HAVE_OPENCL
    c.push_back({BackendKind::OpenCL, p});
#endif
#ifdef DRAPE_HAVE_CUDA
    c.push_back({BackendKind::Cuda, p});
#endif
  }
  return c;
}

// Why the backend cannot run here (empty: it can).
std::string unavailable(BackendKind kind) {
#ifdef DRAPE_HAVE_OPENCL
  if (kind == BackendKind::OpenCL) {
    const BackendAvailability a = probe_opencl();
    return a.available ? "" : a.reason;
  }
#endif
#ifdef DRAPE_HAVE_CUDA
  if (kind == BackendKind::Cuda) {
    const BackendAvailability a = probe_cuda();
    return a.available ? "" : a.reason;
  }
#endif
  (void)kind;
  return "not built";
}

std::unique_ptr<Backend> make_device_backend(BackendKind kind, Precision p) {
#ifdef DRAPE_HAVE_OPENCL
  if (kind == BackendKind::OpenCL) return make_opencl_backend(p);
#endif
#ifdef DRAPE_HAVE_CUDA
  if (kind == BackendKind::Cuda) return make_cuda_backend(p);
#endif
  (void)kind;
  (void)p;
  return nullptr;
}

constexpr std::int64_t kSlots = 2500;  // > one reduction group of 256, < 1024 groups

// The random system: deterministic (fixed seeds), the same for every case.
SystemDesc random_system(Precision p) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SystemDesc d;
  d.precision = p;
  d.capacity = kSlots;
  d.gravity = {0.3, -9.81, 0.1};
  d.drag = 0.15;
  d.radius.resize(kSlots);
  for (auto& r : d.radius) r = 0.01 + 0.05 * u(rng);
  // Random springs among nearby-index slots, stored at both ends (CSR), as the pipeline does.
  struct S {
    std::int32_t a, b;
    double rest, k, c;
  };
  std::vector<S> springs;
  for (std::int32_t i = 0; i < kSlots; ++i) {
    const int m = static_cast<int>(u(rng) * 4);  // 0..3 springs from i
    for (int q = 0; q < m; ++q) {
      const auto j = static_cast<std::int32_t>((i + 1 + static_cast<int>(u(rng) * 40)) % kSlots);
      // rest lengths around the typical distance: some springs stretched, some compressed
      springs.push_back({i, j, 0.5 + 3.0 * u(rng), 10.0 + 990.0 * u(rng), 3.0 * u(rng)});
    }
  }
  springs.push_back({0, 1, 0.7, 100.0, 1.0});  // slots 0 and 1 coincide (see random_state)
  std::vector<std::int64_t> count(kSlots + 1, 0);
  for (const S& s : springs) ++count[s.a + 1], ++count[s.b + 1];
  for (std::int64_t i = 0; i < kSlots; ++i) count[i + 1] += count[i];
  d.link_offsets = count;
  d.links.resize(static_cast<std::size_t>(count[kSlots]));
  std::vector<std::int64_t> fill(count.begin(), count.end() - 1);
  for (const S& s : springs) {
    d.links[static_cast<std::size_t>(fill[s.a]++)] = {s.b, s.rest, s.k, s.c};
    d.links[static_cast<std::size_t>(fill[s.b]++)] = {s.a, s.rest, s.k, s.c};
  }
  Plane floor;
  floor.point = {0, -1.0, 0};
  floor.normal = {0, 1, 0};
  floor.restitution = 0.6;
  floor.friction = 0.3;
  Plane wall;
  wall.point = {1.5, 0, 0};
  const double inv = 1.0 / std::sqrt(1.0 + 0.04 + 0.01);
  wall.normal = {-1.0 * inv, 0.2 * inv, 0.1 * inv};
  wall.restitution = 0.9;
  wall.friction = 0.0;
  d.planes = {floor, wall};
  Sphere s1;
  s1.center = {0.2, 0.1, -0.3};
  s1.radius = 0.6;
  s1.restitution = 0.5;
  s1.friction = 0.4;
  Sphere s2;
  s2.center = {-1.0, 0.8, 0.7};
  s2.radius = 0.4;
  s2.restitution = 1.0;
  s2.friction = 0.1;
  d.spheres = {s1, s2};
  Emitter e1;
  e1.position = {0.1, 2.0, -0.2};
  e1.direction = {0, 1, 0};
  e1.speed = 4.0;
  e1.spread_deg = 25.0;
  e1.mass = 0.02;
  e1.radius = 0.03;
  e1.seed = 42;
  Emitter e2;
  const double n2 = std::sqrt(0.95 * 0.95 + 0.1 * 0.1 + 0.3 * 0.3);
  e2.position = {-0.5, 0.0, 1.0};
  e2.direction = {0.95 / n2, 0.1 / n2, 0.3 / n2};  // |x| > 0.9: the other helper axis
  e2.speed = 12.0;
  e2.spread_deg = 80.0;
  e2.mass = 1.5;
  e2.radius = 0.1;
  e2.seed = 0xDEADBEEFCAFEull;
  d.emitters = {e1, e2};
  Box b1;
  b1.center = {-0.6, -0.4, 0.5};
  b1.half_extents = {0.5, 0.3, 0.4};
  b1.restitution = 0.7;
  b1.friction = 0.2;
  Box b2;
  b2.center = {0.9, 1.1, -0.9};
  b2.half_extents = {0.2, 0.6, 0.25};
  b2.restitution = 0.0;
  b2.friction = 0.6;
  d.boxes = {b1, b2};
  // Ids: most slots i -> 3 i + 7, some unused (-1).
  d.slot_id.resize(kSlots);
  for (std::int64_t i = 0; i < kSlots; ++i) d.slot_id[i] = i % 11 == 5 ? -1 : 3 * i + 7;
  // Aerodynamic triangles over nearby slots (some degenerate: the coincident slots 0, 1).
  d.triangles.push_back({{0, 1, 2}, {1.0, 0.0, 0.0}, 0.5});
  for (std::int32_t t = 0; t < 600; ++t) {
    const std::int32_t a = static_cast<std::int32_t>(u(rng) * (kSlots - 40));
    SurfaceTriangle tri;
    tri.v = {a, a + 1 + static_cast<std::int32_t>(u(rng) * 19), a + 20 + static_cast<std::int32_t>(u(rng) * 19)};
    tri.wind = {3.0 * u(rng), -1.0, 2.0 * u(rng) - 1.0};
    tri.drag = 0.1 + 2.0 * u(rng);
    d.triangles.push_back(tri);
  }
  std::vector<std::int64_t> toff(kSlots + 1, 0);
  for (const auto& t : d.triangles)
    for (int k = 0; k < 3; ++k) ++toff[t.v[k] + 1];
  for (std::int64_t i = 0; i < kSlots; ++i) toff[i + 1] += toff[i];
  d.triangle_offsets = toff;
  d.vertex_triangles.resize(static_cast<std::size_t>(toff[kSlots]));
  std::vector<std::int64_t> tfill(toff.begin(), toff.end() - 1);
  for (std::size_t t = 0; t < d.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) d.vertex_triangles[static_cast<std::size_t>(tfill[d.triangles[t].v[k]]++)] = static_cast<std::int32_t>(t);
  return d;
}

// A random state (2 · kSlots entries): ~10% pinned, ~10% dead, fast particles.
std::vector<Real4> random_state(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<Real4> s(2 * kSlots);
  for (std::int64_t i = 0; i < kSlots; ++i) {
    const double r = u01(rng);
    const bool pinned = r < 0.1, dead = r >= 0.1 && r < 0.2;
    s[i] = {1.8 * u(rng), 1.8 * u(rng), 1.8 * u(rng), pinned ? 0.0 : 0.5 + 1.5 * u01(rng)};
    const double speed = u01(rng) < 0.3 ? 40.0 : 3.0;  // some cross colliders in one step
    s[kSlots + i] = {speed * u(rng), speed * u(rng), speed * u(rng), dead ? 0.0 : 1.0};
  }
  s[1] = {s[0][0], s[0][1], s[0][2], 1.0};  // coincident spring ends: no force
  s[0][3] = 1.0;
  s[kSlots + 0][3] = 1.0;
  s[kSlots + 1][3] = 1.0;
  return s;
}

// Max over components of |a - b| / max(|a|, |b|, 1e-6 · max|ref|); also checks sizes.
double max_rel_diff(const std::vector<Real4>& got, const std::vector<Real4>& ref, int comps = 4) {
  EXPECT_EQ(got.size(), ref.size());
  double scale = 0.0;
  for (const Real4& r : ref)
    for (int k = 0; k < comps; ++k) scale = std::max(scale, std::abs(r[k]));
  const double floor = std::max(1e-6 * scale, std::numeric_limits<double>::min());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(got.size(), ref.size()); ++i)
    for (int k = 0; k < comps; ++k) {
      const double a = got[i][k], b = ref[i][k];
      if (std::isnan(a) || std::isnan(b)) {
        if (!(std::isnan(a) && std::isnan(b))) return std::numeric_limits<double>::infinity();
        continue;
      }
      if (a == b) continue;
      const double e = std::abs(a - b) / std::max({std::abs(a), std::abs(b), floor});
      if (e > worst && std::getenv("DRAPE_TEST_VERBOSE"))
        std::printf("      worst so far: entry %zu comp %d: %.9g vs %.9g\n", i, k, a, b);
      worst = std::max(worst, e);
    }
  return worst;
}

double rel_diff(double a, double b) {
  if (a == b) return 0.0;
  return std::abs(a - b) / std::max({std::abs(a), std::abs(b), std::numeric_limits<double>::min()});
}

class BackendOps : public ::testing::TestWithParam<OpsCase> {
 protected:
  void SetUp() override {
    const std::string why = unavailable(GetParam().kind);
    if (!why.empty()) GTEST_SKIP() << "not available here: " << why;
    try {
      dev_ = make_device_backend(GetParam().kind, GetParam().precision);
    } catch (const Error& e) {
      if (std::string(e.what()).find("float64") != std::string::npos) GTEST_SKIP() << e.what();
      throw;
    }
    ref_ = make_cpu_backend(GetParam().precision);
    desc_ = random_system(GetParam().precision);
    dev_->initialize(desc_);
    ref_->initialize(desc_);
    tol_ = GetParam().precision == Precision::Float64 ? 1e-10 : 1e-4;
  }

  // A vector holding `v` on both backends.
  struct Both {
    std::unique_ptr<DeviceVector> dev, ref;
  };
  Both make(const std::vector<Real4>& v) {
    Both b{dev_->allocate(static_cast<std::int64_t>(v.size())), ref_->allocate(static_cast<std::int64_t>(v.size()))};
    dev_->upload(*b.dev, v);
    ref_->upload(*b.ref, v);
    return b;
  }
  Both make_empty(std::int64_t n) { return {dev_->allocate(n), ref_->allocate(n)}; }

  // Downloads both and returns their max relative difference (records the worst seen).
  double diff(const Both& b, const char* what, int comps = 4) {
    std::vector<Real4> g, r;
    dev_->download(*b.dev, g);
    ref_->download(*b.ref, r);
    const double d = max_rel_diff(g, r, comps);
    EXPECT_LE(d, tol_) << what << ": device differs from the cpu reference";
    RecordProperty(std::string("max_rel_diff_") + what, std::to_string(d));
    std::printf("    %-24s max rel diff %.3g\n", what, d);
    return d;
  }

  std::unique_ptr<Backend> dev_, ref_;
  SystemDesc desc_;
  double tol_ = 0.0;
};

TEST_P(BackendOps, ReportsItself) {
  EXPECT_EQ(dev_->name(), GetParam().kind == BackendKind::Cuda ? "cuda" : "opencl");
  EXPECT_TRUE(dev_->supports(kFeatureBoxes));
  EXPECT_TRUE(dev_->supports(kFeatureTriangleAero));
  EXPECT_TRUE(dev_->supports("springs"));
  EXPECT_FALSE(dev_->supports("no_such_feature"));
  EXPECT_EQ(dev_->precision(), GetParam().precision);
  EXPECT_FALSE(dev_->device().empty());
  std::printf("    device: %s\n", dev_->device().c_str());
}

TEST_P(BackendOps, UploadDownloadCopyAllocate) {
  const std::vector<Real4> s = random_state(1);
  Both a = make(s);
  diff(a, "upload/download");
  Both c = make_empty(static_cast<std::int64_t>(s.size()));
  dev_->copy(*c.dev, *a.dev);
  ref_->copy(*c.ref, *a.ref);
  diff(c, "copy");
  // New vectors read as zero, as the cpu backend's do.
  std::unique_ptr<DeviceVector> z = dev_->allocate(7);
  EXPECT_EQ(z->size(), 7);
  std::vector<Real4> back;
  dev_->download(*z, back);
  ASSERT_EQ(back.size(), 7u);
  for (const Real4& r : back) EXPECT_EQ(r, (Real4{0, 0, 0, 0}));
  // Empty vectors are legal.
  std::unique_ptr<DeviceVector> e = dev_->allocate(0);
  dev_->download(*e, back);
  EXPECT_TRUE(back.empty());
}

// A vector the device cannot hold (2^40 entries: 16 or 32 TiB) is an Error (exit 1) that
// names the cause and the remedy, and the backend goes on working afterwards.
TEST_P(BackendOps, OutOfDeviceMemoryNamesCauseAndRemedy) {
  try {
    const std::unique_ptr<DeviceVector> huge = dev_->allocate(std::int64_t{1} << 40);
    FAIL() << "a 2^40-entry vector was allocated";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.code(), ExitCode::Failure);
    EXPECT_NE(what.find("out of device memory"), std::string::npos) << what;
    EXPECT_NE(what.find("Remedy:"), std::string::npos) << what;
    std::printf("    %s\n", what.c_str());
  }
  Both a = make(random_state(1));
  diff(a, "after the failed allocation");
}

TEST_P(BackendOps, Combine) {
  std::vector<Both> t;
  for (int k = 0; k < 8; ++k) t.push_back(make(random_state(100 + k)));
  const std::vector<double> coef = {0.5, -1.25, 3.0e-3, 2.0, -0.7, 1.0 / 3.0, 9.0, -4.5};
  Both base = make(random_state(99));
  for (int nterms : {0, 1, 3, 8}) {
    Both out = make_empty(2 * kSlots);
    std::vector<const DeviceVector*> td, tr;
    for (int k = 0; k < nterms; ++k) td.push_back(t[k].dev.get()), tr.push_back(t[k].ref.get());
    const std::vector<double> c(coef.begin(), coef.begin() + nterms);
    dev_->combine(*out.dev, *base.dev, c, td);
    ref_->combine(*out.ref, *base.ref, c, tr);
    diff(out, ("combine_" + std::to_string(nterms)).c_str());
  }
  // out aliasing base and a term at once: y = y + 0.5 t0 - 2 y
  Both y = make(random_state(98));
  dev_->combine(*y.dev, *y.dev, {0.5, -2.0}, {t[0].dev.get(), y.dev.get()});
  ref_->combine(*y.ref, *y.ref, {0.5, -2.0}, {t[0].ref.get(), y.ref.get()});
  diff(y, "combine_aliased");
}

TEST_P(BackendOps, ReductionsMatchAndRepeatBitwise) {
  Both a = make(random_state(7)), b = make(random_state(8)), c = make(random_state(9));
  const double dd = dev_->dot(*a.dev, *b.dev), dr = ref_->dot(*a.ref, *b.ref);
  EXPECT_LE(rel_diff(dd, dr), tol_) << dd << " vs " << dr;
  const double self = dev_->dot(*a.dev, *a.dev);
  EXPECT_LE(rel_diff(self, ref_->dot(*a.ref, *a.ref)), tol_);
  const double ed = dev_->scaled_max_error(*a.dev, *b.dev, *c.dev);
  const double er = ref_->scaled_max_error(*a.ref, *b.ref, *c.ref);
  EXPECT_LE(rel_diff(ed, er), tol_) << ed << " vs " << er;
  std::printf("    dot rel diff %.3g, scaled_max_error rel diff %.3g\n", rel_diff(dd, dr), rel_diff(ed, er));
  for (int rep = 0; rep < 5; ++rep) {  // bitwise, run to run
    EXPECT_EQ(dev_->dot(*a.dev, *b.dev), dd);
    EXPECT_EQ(dev_->dot(*a.dev, *a.dev), self);
    EXPECT_EQ(dev_->scaled_max_error(*a.dev, *b.dev, *c.dev), ed);
  }
  // Odd sizes (tail of a group; a single entry) and N-sized vectors.
  for (std::int64_t n : {1, 255, 257, 1000}) {
    std::vector<Real4> va(random_state(10)), vb(random_state(11));
    va.resize(static_cast<std::size_t>(n));
    vb.resize(static_cast<std::size_t>(n));
    Both x = make(va), z = make(vb);
    EXPECT_LE(rel_diff(dev_->dot(*x.dev, *z.dev), ref_->dot(*x.ref, *z.ref)), tol_) << "n = " << n;
  }
  // A NaN error counts as infinitely large.
  std::vector<Real4> bad = random_state(7);
  bad[1234][1] = std::numeric_limits<double>::quiet_NaN();
  Both nan_err = make(bad);
  EXPECT_EQ(dev_->scaled_max_error(*nan_err.dev, *b.dev, *c.dev), std::numeric_limits<double>::infinity());
  EXPECT_EQ(ref_->scaled_max_error(*nan_err.ref, *b.ref, *c.ref), std::numeric_limits<double>::infinity());
}

TEST_P(BackendOps, Derivative) {
  Both s = make(random_state(21));
  Both d = make_empty(2 * kSlots);
  dev_->derivative(*s.dev, *d.dev);
  ref_->derivative(*s.ref, *d.ref);
  diff(d, "derivative", 3);  // deriv.w is unspecified
}

TEST_P(BackendOps, KickDrift) {
  Both s = make(random_state(22));
  Both d = make_empty(2 * kSlots);
  dev_->derivative(*s.dev, *d.dev);
  ref_->derivative(*s.ref, *d.ref);
  dev_->kick_drift(*s.dev, *d.dev, 1e-3, 1e-3);
  ref_->kick_drift(*s.ref, *d.ref, 1e-3, 1e-3);
  dev_->kick_drift(*s.dev, *d.dev, 5e-4, 0.0);
  ref_->kick_drift(*s.ref, *d.ref, 5e-4, 0.0);
  diff(s, "kick_drift");
}

TEST_P(BackendOps, CollideHighSpeed) {
  const double dt = 0.05;
  const std::vector<Real4> before = random_state(31);
  // after = before moved by one explicit step: fast particles cross planes and spheres
  std::vector<Real4> after = before;
  std::int64_t crossings = 0;
  for (std::int64_t i = 0; i < kSlots; ++i) {
    for (int k = 0; k < 3; ++k) {
      after[kSlots + i][k] += dt * desc_.gravity[k];
      after[i][k] += dt * after[kSlots + i][k];
    }
    if (after[i][1] < -1.0 && before[i][1] > -1.0) ++crossings;
  }
  EXPECT_GT(crossings, 20);  // the test exercises the backtracking, not just no-ops
  Both b = make(before), a = make(after);
  dev_->collide(*b.dev, *a.dev, dt);
  ref_->collide(*b.ref, *a.ref, dt);
  diff(a, "collide");
  std::vector<Real4> got;
  dev_->download(*a.dev, got);
  int moved = 0;
  for (std::int64_t i = 0; i < 2 * kSlots; ++i) moved += got[i] != after[i];
  EXPECT_GT(moved, 100);
}

TEST_P(BackendOps, SpawnKillThenCollideWithNewRadii) {
  const std::vector<Real4> init = random_state(41);
  Both s = make(init);
  std::vector<SpawnRecord> rec;
  for (std::int32_t k = 0; k < 300; ++k)
    rec.push_back({static_cast<std::int32_t>((k * 7 + 3) % kSlots), k % 2, static_cast<std::uint64_t>(k) * 977u + (k % 3 == 0 ? (1ull << 33) : 0),
                   100000 + k});
  rec.push_back({10, 0, 5, 777777});  // slot 10 again: the last record wins
  dev_->spawn(*s.dev, rec);
  ref_->spawn(*s.ref, rec);
  diff(s, "spawn");
  const std::vector<std::int32_t> dead = {3, 10, 17, 2499, 1000};
  dev_->kill(*s.dev, dead);
  ref_->kill(*s.ref, dead);
  diff(s, "kill");
  std::vector<std::int64_t> ids_dev, ids_ref;
  dev_->download_ids(ids_dev);
  ref_->download_ids(ids_ref);
  EXPECT_EQ(ids_dev, ids_ref) << "ids after spawn and kill";
  EXPECT_EQ(ids_dev[10], -1);
  EXPECT_EQ(ids_dev[24], 100003);
  // Spawn also sets the slot's radius: check it through a collision with the floor.
  std::vector<Real4> st;
  ref_->download(*s.ref, st);
  std::vector<Real4> after = st;
  for (std::int64_t i = 0; i < kSlots; ++i) after[i][1] -= 3.0;  // everything drops through the floor
  // The same `before` on both (the reference's spawn result): the device's own spawn
  // differs by float32 trig ulps, which a box face choice can amplify past the tolerance.
  Both a = make(after), b = make(st);
  dev_->collide(*b.dev, *a.dev, 0.1);
  ref_->collide(*b.ref, *a.ref, 0.1);
  diff(a, "collide_after_spawn");
}

TEST_P(BackendOps, FindUnstable) {
  std::vector<Real4> st = random_state(51);
  Vec3 center{0, 0, 0};
  auto check = [&](const char* what) {
    Both s = make(st);
    const InstabilityReport d = dev_->find_unstable(*s.dev, center, 3.5);
    const InstabilityReport r = ref_->find_unstable(*s.ref, center, 3.5);
    EXPECT_EQ(d.slot, r.slot) << what;
    EXPECT_EQ(d.non_finite, r.non_finite) << what;
    return r;
  };
  EXPECT_EQ(check("all fine").slot, -1);
  st[1700][0] = 50.0;  // far
  st[2100][2] = std::numeric_limits<double>::infinity();
  st[kSlots + 2000][1] = std::numeric_limits<double>::quiet_NaN();
  st[kSlots + 1500][3] = 0.0;  // dead: ignored even when broken
  st[1500][0] = std::numeric_limits<double>::quiet_NaN();
  InstabilityReport r = check("far first");
  EXPECT_EQ(r.slot, 1700);
  EXPECT_FALSE(r.non_finite);
  st[600][1] = std::numeric_limits<double>::quiet_NaN();
  r = check("nan first");
  EXPECT_EQ(r.slot, 600);
  EXPECT_TRUE(r.non_finite);
}

TEST_P(BackendOps, ImplicitOperators) {
  const std::vector<Real4> st = random_state(61);
  Both s = make(st);
  std::vector<Real4> p = random_state(62);
  p.resize(kSlots);
  Both in = make(p);
  for (double h : {1e-3, 0.02}) {
    Both out = make_empty(kSlots);
    dev_->implicit_matvec(*s.dev, h, *in.dev, *out.dev);
    ref_->implicit_matvec(*s.ref, h, *in.ref, *out.ref);
    diff(out, "implicit_matvec");
    Both rhs = make_empty(kSlots);
    dev_->implicit_rhs(*s.dev, h, *rhs.dev);
    ref_->implicit_rhs(*s.ref, h, *rhs.ref);
    diff(rhs, "implicit_rhs");
    Both pre = make_empty(kSlots);
    dev_->implicit_precondition(*s.dev, h, *in.dev, *pre.dev);
    ref_->implicit_precondition(*s.ref, h, *in.ref, *pre.ref);
    diff(pre, "implicit_precondition");
  }
  Both s2 = make(st);
  dev_->implicit_update(*s2.dev, *in.dev, 0.01);
  ref_->implicit_update(*s2.ref, *in.ref, 0.01);
  diff(s2, "implicit_update");
}

TEST_P(BackendOps, IdsDownloadAndKillIds) {
  std::vector<std::int64_t> a, b;
  dev_->download_ids(a);
  ref_->download_ids(b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, desc_.slot_id);
  Both s = make(random_state(81));
  // ids of live, dead and unused slots, one that no slot has, ascending
  std::vector<std::int64_t> kill = {7, 3 * 5 + 7, 3 * 16 + 7, 3 * 100 + 7, 3 * 2499 + 7, 8, 1000000};
  for (std::int64_t i = 200; i < 900; i += 7) kill.push_back(3 * i + 7);
  std::sort(kill.begin(), kill.end());
  kill.erase(std::unique(kill.begin(), kill.end()), kill.end());
  dev_->kill_ids(*s.dev, kill);
  ref_->kill_ids(*s.ref, kill);
  diff(s, "kill_ids");
  dev_->download_ids(a);
  ref_->download_ids(b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[0], -1);
  dev_->kill_ids(*s.dev, {});  // nothing to do
  dev_->download_ids(a);
  EXPECT_EQ(a, b);
}

TEST_P(BackendOps, BoxesAlone) {
  // Only boxes (the early exit must not skip them), particles aimed into them fast.
  SystemDesc d = desc_;
  d.planes.clear();
  d.spheres.clear();
  dev_->initialize(d);
  ref_->initialize(d);
  const double dt = 0.05;
  std::vector<Real4> before = random_state(91);
  std::vector<Real4> after = before;
  for (std::int64_t i = 0; i < kSlots; ++i) {
    // aim at box 1's centre: from anywhere, straight through within the step
    const double target[3] = {-0.6, -0.4, 0.5};
    for (int k = 0; k < 3; ++k) {
      const double v = (target[k] - before[i][k]) / dt * (i % 3 == 0 ? 2.0 : 0.7);
      before[kSlots + i][k] = v;
      after[kSlots + i][k] = v + dt * d.gravity[k];
      after[i][k] = before[i][k] + dt * after[kSlots + i][k];
    }
  }
  Both b = make(before), a = make(after);
  dev_->collide(*b.dev, *a.dev, dt);
  ref_->collide(*b.ref, *a.ref, dt);
  diff(a, "collide_boxes");
  std::vector<Real4> got;
  dev_->download(*a.dev, got);
  int moved = 0;
  for (std::int64_t i = 0; i < 2 * kSlots; ++i) moved += got[i] != after[i];
  EXPECT_GT(moved, 1000);
}

TEST_P(BackendOps, TriangleAerodynamicsAlone) {
  // Springs off: the derivative's force is the aerodynamic gather only.
  SystemDesc d = desc_;
  d.link_offsets.assign(kSlots + 1, 0);
  d.links.clear();
  dev_->initialize(d);
  ref_->initialize(d);
  Both s = make(random_state(92));
  Both dd = make_empty(2 * kSlots);
  dev_->derivative(*s.dev, *dd.dev);
  ref_->derivative(*s.ref, *dd.ref);
  diff(dd, "derivative_aero", 3);
  Both rhs = make_empty(kSlots);
  dev_->implicit_rhs(*s.dev, 0.01, *rhs.dev);
  ref_->implicit_rhs(*s.ref, 0.01, *rhs.ref);
  diff(rhs, "implicit_rhs_aero");
}

TEST_P(BackendOps, ElementwiseRepeatBitwise) {
  Both s = make(random_state(71));
  Both d1 = make_empty(2 * kSlots), d2 = make_empty(2 * kSlots);
  dev_->derivative(*s.dev, *d1.dev);
  dev_->derivative(*s.dev, *d2.dev);
  std::vector<Real4> a, b;
  dev_->download(*d1.dev, a);
  dev_->download(*d2.dev, b);
  EXPECT_EQ(a, b);
}

INSTANTIATE_TEST_SUITE_P(Devices, BackendOps, ::testing::ValuesIn(ops_cases()), ops_case_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(BackendOps);

// ---- broad phase and contacts ---------------------------------------------------------

// Where the sortable particles are.
enum class Pile { Random, OneCell, Negative, FarOffset };

constexpr std::int64_t kChain = 64;   // spring slots [0, kChain): not sortable
constexpr std::int64_t kPile = 1500;  // sortable slots
constexpr std::int64_t kContactSlots = kChain + kPile;

struct ContactCase {
  const char* name;
  BroadPhase broad;
  ContactModel model;
  Pile pile;
  std::int64_t hash_table = 0;          // 0: next_pow2(2 m)
  std::array<std::int64_t, 3> dims{0, 0, 0};  // Grid: 0 = cover the pile
  std::int64_t sortable = kPile;              // sortable slots
};

std::int64_t next_pow2(std::int64_t v) {
  std::int64_t p = 1;
  while (p < v) p <<= 1;
  return p;
}

// A chain of springs and a pile of spheres of radius 0.02..0.05 (cell 0.1001), ~8% dead and
// ~5% pinned, ids 5 k + 1. Returns the state too.
SystemDesc contact_system(Precision p, const ContactCase& cc, std::vector<Real4>& state) {
  std::mt19937_64 rng(777 + static_cast<int>(cc.pile) * 13 + static_cast<int>(cc.broad));
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const std::int64_t slots = kChain + cc.sortable;
  SystemDesc d;
  d.precision = p;
  d.capacity = slots;
  d.gravity = {0.0, -9.81, 0.0};
  d.drag = 0.05;
  d.radius.resize(slots);
  d.slot_id.resize(slots);
  for (std::int64_t i = 0; i < slots; ++i) {
    d.radius[i] = i < kChain ? 0.03 : 0.02 + 0.03 * u01(rng);
    d.slot_id[i] = 5 * i + 1;
  }
  d.link_offsets.assign(slots + 1, 0);
  for (std::int64_t i = 0; i < kChain; ++i) {
    d.link_offsets[i + 1] = d.link_offsets[i];
    if (i > 0) d.links.push_back({static_cast<std::int32_t>(i - 1), 0.05, 500.0, 0.5}), ++d.link_offsets[i + 1];
    if (i + 1 < kChain) d.links.push_back({static_cast<std::int32_t>(i + 1), 0.05, 500.0, 0.5}), ++d.link_offsets[i + 1];
  }
  for (std::int64_t i = kChain; i < slots; ++i) d.link_offsets[i + 1] = d.link_offsets[i];
  ContactDesc& c = d.contacts;
  c.enabled = true;
  c.model = cc.model;
  c.broad_phase = cc.broad;
  c.restitution = 0.6;
  c.friction = 0.3;
  c.stiffness = 2e4;
  c.damping = 5.0;
  c.iterations = 4;
  c.cell_size = 0.1001;
  c.sortable_begin = kChain;
  // The pile.
  Vec3 center{0.31, 0.52, -0.17};
  double side = 0.85 * std::cbrt(static_cast<double>(cc.sortable) / static_cast<double>(kPile));
  if (cc.pile == Pile::OneCell) center = {0.05, 0.05, 0.05}, side = 0.09;  // inside cell (0, 0, 0)
  if (cc.pile == Pile::Negative) center = {-5.3, -2.7, -9.1};
  if (cc.pile == Pile::FarOffset) center = {1e4, -1e4, 1e4 + 0.37};
  state.assign(2 * slots, Real4{0, 0, 0, 0});
  for (std::int64_t i = 0; i < slots; ++i) {
    const double r = u01(rng);
    const bool sortable = i >= kChain;
    const bool dead = sortable && r < 0.08, pinned = sortable && r >= 0.08 && r < 0.13;
    for (int k = 0; k < 3; ++k) state[i][k] = sortable ? center[k] + side * (u01(rng) - 0.5) : 0.05 * i * (k == 0);
    state[i][3] = pinned ? 0.0 : 0.5 + 2.0 * u01(rng);
    for (int k = 0; k < 3; ++k) state[slots + i][k] = 0.8 * (u01(rng) - 0.5);
    state[slots + i][3] = dead ? 0.0 : 1.0;
  }
  // Two coincident live spheres (no DEM force; the impulse model's fallback normal).
  state[kChain + 10] = state[kChain + 11];
  state[kChain + 10][3] = state[kChain + 11][3] = 1.0;
  state[slots + kChain + 10][3] = state[slots + kChain + 11][3] = 1.0;
  const std::int64_t m = cc.sortable;
  c.hash_table_size = cc.hash_table ? cc.hash_table : next_pow2(2 * m);
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (std::int64_t i = kChain; i < slots; ++i)
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], state[i][k]), hi[k] = std::max(hi[k], state[i][k]);
  if (cc.broad == BroadPhase::Grid) {
    for (int k = 0; k < 3; ++k) {
      c.grid_origin[k] = lo[k];
      c.grid_dims[k] = cc.dims[k] ? cc.dims[k] : static_cast<std::int64_t>((hi[k] - lo[k]) / c.cell_size) + 1;
    }
  } else {
    c.grid_origin = {0.0, 0.0, 0.0};
  }
  return d;
}

class BackendContacts : public ::testing::TestWithParam<OpsCase> {
 protected:
  void SetUp() override {
    const std::string why = unavailable(GetParam().kind);
    if (!why.empty()) GTEST_SKIP() << "not available here: " << why;
    try {
      dev_ = make_device_backend(GetParam().kind, GetParam().precision);
    } catch (const Error& e) {
      if (std::string(e.what()).find("float64") != std::string::npos) GTEST_SKIP() << e.what();
      throw;
    }
    ref_ = make_cpu_backend(GetParam().precision);
    brute_ = make_cpu_backend(GetParam().precision);
    tol_ = GetParam().precision == Precision::Float64 ? 1e-10 : 1e-4;
  }

  struct Both {
    std::unique_ptr<DeviceVector> dev, ref;
  };
  Both make(const std::vector<Real4>& v) {
    Both b{dev_->allocate(static_cast<std::int64_t>(v.size())), ref_->allocate(static_cast<std::int64_t>(v.size()))};
    dev_->upload(*b.dev, v);
    ref_->upload(*b.ref, v);
    return b;
  }
  double diff(const Both& b, const std::string& what, int comps = 4, double tol = -1) {
    std::vector<Real4> g, r;
    dev_->download(*b.dev, g);
    ref_->download(*b.ref, r);
    const double d = max_rel_diff(g, r, comps);
    EXPECT_LE(d, tol < 0 ? tol_ : tol) << what << ": device differs from the cpu reference";
    std::printf("    %-40s max rel diff %.3g\n", what.c_str(), d);
    return d;
  }
  void expect_same_ids(const std::string& what) {
    std::vector<std::int64_t> a, b;
    dev_->download_ids(a);
    ref_->download_ids(b);
    EXPECT_EQ(a, b) << what << ": ids differ";
  }

  // The whole pipeline of ops for one case, device against the cpu reference.
  void run_case(const ContactCase& cc) {
    SCOPED_TRACE(cc.name);
    std::vector<Real4> st;
    const SystemDesc d = contact_system(GetParam().precision, cc, st);
    const std::int64_t slots = d.capacity;
    dev_->initialize(d);
    ref_->initialize(d);
    SystemDesc db = d;
    db.contacts.broad_phase = BroadPhase::BruteForce;
    brute_->initialize(db);
    const std::string tag = std::string(cc.name) + ": ";

    Both s = make(st);
    // The op-by-op broad phase (as broad_phase() runs it), then the state, ids, counts.
    dev_->grid_keys(*s.dev);
    ref_->grid_keys(*s.ref);
    dev_->grid_sort();
    ref_->grid_sort();
    dev_->grid_cells();
    ref_->grid_cells();
    dev_->grid_reorder(*s.dev);
    ref_->grid_reorder(*s.ref);
    diff(s, tag + "broad_phase (reordered state)", 4, 0.0);
    expect_same_ids(tag + "broad_phase");

    std::vector<std::array<std::int64_t, 2>> pd, pr, pb;
    const std::int64_t nd = dev_->count_contacts(*s.dev, &pd);
    const std::int64_t nr = ref_->count_contacts(*s.ref, &pr);
    EXPECT_EQ(nd, nr) << tag << "contact count";
    EXPECT_EQ(pd, pr) << tag << "contact pairs";
    EXPECT_EQ(dev_->count_contacts(*s.dev, nullptr), nd);
    EXPECT_GT(nd, 50) << tag << "the pile should have contacts";
    // The grid against brute force (on the original slot order: pairs are ids); O(N²),
    // so only for the small piles.
    if (cc.sortable <= 5000) {
      Both sb{nullptr, brute_->allocate(2 * slots)};
      brute_->upload(*sb.ref, st);
      brute_->count_contacts(*sb.ref, &pb);
      EXPECT_EQ(pd, pb) << tag << "grid contacts differ from brute force";
    }
    std::printf("    %-40s %lld contacts\n", (tag + "count_contacts").c_str(), static_cast<long long>(nd));

    // Stage states move a little after the broad phase: the build-time cells still hold.
    std::vector<Real4> moved;
    ref_->download(*s.ref, moved);
    std::mt19937_64 rng(99);
    std::uniform_real_distribution<double> du(-0.004, 0.004);
    for (std::int64_t i = 0; i < slots; ++i)
      for (int k = 0; k < 3; ++k) moved[i][k] += du(rng);
    Both sm = make(moved);
    if (cc.model == ContactModel::Dem) {
      Both dd{dev_->allocate(2 * slots), ref_->allocate(2 * slots)};
      dev_->derivative(*sm.dev, *dd.dev);
      ref_->derivative(*sm.ref, *dd.ref);
      diff(dd, tag + "derivative (dem)", 3);
      std::vector<Real4> again, first;
      dev_->download(*dd.dev, first);
      dev_->derivative(*sm.dev, *dd.dev);
      dev_->download(*dd.dev, again);
      EXPECT_EQ(first, again) << tag << "derivative repeats bitwise";
      Both rhs{dev_->allocate(slots), ref_->allocate(slots)};
      dev_->implicit_rhs(*sm.dev, 0.002, *rhs.dev);
      ref_->implicit_rhs(*sm.ref, 0.002, *rhs.ref);
      diff(rhs, tag + "implicit_rhs (dem)");
    } else {
      dev_->resolve_contacts(*sm.dev);
      ref_->resolve_contacts(*sm.ref);
      diff(sm, tag + "resolve_contacts (impulse)");
    }

    // A second broad phase on the reordered (and moved) state, as the next step does.
    dev_->broad_phase(*sm.dev);
    ref_->broad_phase(*sm.ref);
    diff(sm, tag + "second broad_phase", 4, 0.0);
    expect_same_ids(tag + "second broad_phase");
    EXPECT_EQ(dev_->count_contacts(*sm.dev, &pd), ref_->count_contacts(*sm.ref, &pr));
    EXPECT_EQ(pd, pr) << tag << "contact pairs after the second broad phase";
    // Ids still name particles after reordering: kill some by id.
    std::vector<std::int64_t> kill;
    for (std::int64_t i = kChain; i < slots; i += 9) kill.push_back(5 * i + 1);
    dev_->kill_ids(*sm.dev, kill);
    ref_->kill_ids(*sm.ref, kill);
    diff(sm, tag + "kill_ids after reorder", 4, 0.0);
    expect_same_ids(tag + "kill_ids after reorder");
  }

  std::unique_ptr<Backend> dev_, ref_, brute_;
  double tol_ = 0.0;
};

TEST_P(BackendContacts, DemOnEveryBroadPhase) {
  run_case({"hashed", BroadPhase::HashedGrid, ContactModel::Dem, Pile::Random});
  run_case({"grid", BroadPhase::Grid, ContactModel::Dem, Pile::Random});
  run_case({"brute_force", BroadPhase::BruteForce, ContactModel::Dem, Pile::Random});
}

TEST_P(BackendContacts, ImpulseOnEveryBroadPhase) {
  run_case({"hashed", BroadPhase::HashedGrid, ContactModel::Impulse, Pile::Random});
  run_case({"grid", BroadPhase::Grid, ContactModel::Impulse, Pile::Random});
  run_case({"brute_force", BroadPhase::BruteForce, ContactModel::Impulse, Pile::Random});
}

TEST_P(BackendContacts, AllInOneCell) {
  run_case({"hashed_one_cell", BroadPhase::HashedGrid, ContactModel::Dem, Pile::OneCell});
  run_case({"grid_one_cell", BroadPhase::Grid, ContactModel::Impulse, Pile::OneCell});
}

TEST_P(BackendContacts, NegativeCoordinatesAndFarOffsets) {
  run_case({"hashed_negative", BroadPhase::HashedGrid, ContactModel::Dem, Pile::Negative});
  run_case({"grid_negative", BroadPhase::Grid, ContactModel::Impulse, Pile::Negative});
  run_case({"hashed_1e4", BroadPhase::HashedGrid, ContactModel::Impulse, Pile::FarOffset});
  run_case({"grid_1e4", BroadPhase::Grid, ContactModel::Dem, Pile::FarOffset});
}

TEST_P(BackendContacts, HashCollisionsAndClampedGrid) {
  // A 16-entry table: many cells share a key (and one key appears several times among a
  // particle's 27 neighbours); a grid far smaller than the pile clamps into its borders.
  run_case({"hashed_16", BroadPhase::HashedGrid, ContactModel::Dem, Pile::Random, 16});
  run_case({"hashed_1", BroadPhase::HashedGrid, ContactModel::Impulse, Pile::Random, 1});
  run_case({"grid_clamped", BroadPhase::Grid, ContactModel::Dem, Pile::Random, 0, {3, 1, 4}});
}

TEST_P(BackendContacts, LargePileManyRadixGroups) {
  // 40000 sortable slots: 40 work-groups of the OpenCL radix sort, 18 key bits (5 passes
  // of 4 bits), CUB's multi-block path.
  ContactCase big{"hashed_40k", BroadPhase::HashedGrid, ContactModel::Dem, Pile::Negative};
  big.sortable = 40000;
  run_case(big);
  ContactCase grid{"grid_40k", BroadPhase::Grid, ContactModel::Impulse, Pile::Random};
  grid.sortable = 40000;
  run_case(grid);
}

TEST_P(BackendContacts, OpsNeedTheGridFirst) {
  std::vector<Real4> st;
  const SystemDesc d = contact_system(GetParam().precision, {"x", BroadPhase::HashedGrid, ContactModel::Dem, Pile::Random}, st);
  dev_->initialize(d);
  Both s{dev_->allocate(2 * kContactSlots), nullptr};
  dev_->upload(*s.dev, st);
  EXPECT_THROW(dev_->count_contacts(*s.dev, nullptr), Error);
  std::unique_ptr<DeviceVector> dd = dev_->allocate(2 * kContactSlots);
  EXPECT_THROW(dev_->derivative(*s.dev, *dd), Error);
  dev_->broad_phase(*s.dev);
  EXPECT_NO_THROW(dev_->derivative(*s.dev, *dd));
}

INSTANTIATE_TEST_SUITE_P(Devices, BackendContacts, ::testing::ValuesIn(ops_cases()), ops_case_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(BackendContacts);

}  // namespace
}  // namespace drape
