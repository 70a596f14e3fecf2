// Every Backend operation of the device backends (opencl, cuda), in each precision,
// against the cpu reference of the same precision on random states: a few thousand
// slots with pinned (x.w = 0) and dead (v.w = 0) ones, random springs (CSR, some
// compressed, one with coincident ends), planes and spheres crossed at high speed, and
// emitters. Tolerances (per component, relative to max(|a|, |b|, 1e-6 · max|reference|)):
//   float64: 1e-10   (the kernels evaluate the oracle's formulas in its order; measured
//                     differences are a few ulp)
//   float32: 1e-4
// Reductions must also be bitwise identical when repeated.
#include <gtest/gtest.h>

#include <algorithm>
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
  for (Precision p : {Precision::Float64, Precision::Float32}) {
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
    rec.push_back({static_cast<std::int32_t>((k * 7 + 3) % kSlots), k % 2, static_cast<std::uint64_t>(k) * 977u + (k % 3 == 0 ? (1ull << 33) : 0)});
  rec.push_back({10, 0, 5});  // slot 10 again: the last record wins
  dev_->spawn(*s.dev, rec);
  ref_->spawn(*s.ref, rec);
  diff(s, "spawn");
  const std::vector<std::int32_t> dead = {3, 10, 17, 2499, 1000};
  dev_->kill(*s.dev, dead);
  ref_->kill(*s.ref, dead);
  diff(s, "kill");
  // Spawn also sets the slot's radius: check it through a collision with the floor.
  std::vector<Real4> st;
  ref_->download(*s.ref, st);
  std::vector<Real4> after = st;
  for (std::int64_t i = 0; i < kSlots; ++i) after[i][1] -= 3.0;  // everything drops through the floor
  Both a = make(after);
  dev_->collide(*s.dev, *a.dev, 0.1);
  ref_->collide(*s.ref, *a.ref, 0.1);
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

}  // namespace
}  // namespace drape
