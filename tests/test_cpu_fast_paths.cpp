// The cpu backend's fast paths must give the oracle's results bit for bit:
// - the 4-lane spring gather (cpu_reference/spring_gather.hpp) and, where the CPU has
//   AVX2, the 8-lane one over the regrouped links (lane_links.hpp) against spring_force()
//   summed slot by slot, float32 and float64, on random states with varying link
//   counts, partial blocks and coincident spring ends;
// - the implicit Euler block cache (cpu_reference/implicit_blocks.hpp): after the state
//   changes through any backend op, implicit_matvec and implicit_precondition equal those
//   of a fresh backend that never cached anything (a stale cache would not);
// - the assembled implicit system (implicit_blocks.hpp: a spring's block kept as
//   α n nᵀ + β I, the diagonal blocks summed once): A p, the right-hand side and the
//   block-Jacobi preconditioner against the per-link formulas of spring_terms.hpp
//   (float64, to rounding), and where the CPU has AVX2 the 8-row float32 product
//   (implicit_lanes.hpp) bit for bit against its scalar twin.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <type_traits>
#include <random>
#include <vector>

#include "backends/registry.hpp"
#include "cpu_reference/cpu_backend.hpp"
#include "cpu_reference/lane_links.hpp"
#include "cpu_reference/spring_gather.hpp"
#include "cpu_reference/spring_terms.hpp"

namespace drape {
namespace {

using reference::LinkParams;
using reference::PackedLink;
using reference::Vec4Of;

template <typename Real>
void expect_gather_matches_scalar() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int n = 23;  // not a multiple of 4: the last block is partial
  std::vector<Vec4Of<Real>> s(2 * n);
  for (auto& e : s) e = {Real(u(rng)), Real(u(rng)), Real(u(rng)), Real(1)};
  s[5] = s[6];  // the spring 5–6 has coincident ends: no force
  const std::vector<LinkParams<Real>> params = {{Real(0.3), Real(50), Real(0.01)}, {Real(0.9), Real(2000), Real(1)}};
  std::vector<std::int64_t> offsets = {0};
  std::vector<PackedLink> links;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j)
      if (j != i && (i * 7 + j * 3) % 5 < (i % 4))  // 0 to ~15 links a slot, some none
        links.push_back({j, (i + j) % 2});
    if (i == 5) links.push_back({6, 1});
    offsets.push_back(static_cast<std::int64_t>(links.size()));
  }
  // The gathers under test: block width, and the sums of a block's slots.
  struct Gather {
    int width;
    std::function<void(int, Real (*)[8])> run;
  };
  std::vector<Gather> gathers = {{4, [&](int i0, Real (*f)[8]) {
                                    Real g[3][4];
                                    reference::spring_forces4<Real>(s.data(), n, offsets.data(), links.data(),
                                                                    params.data(), i0, std::min(4, n - i0), g);
                                    for (int c = 0; c < 3; ++c)
                                      for (int l = 0; l < 4; ++l) f[c][l] = g[c][l];
                                  }}};
  reference::LaneLinks lane_links;
  if constexpr (std::is_same_v<Real, float>) {
    if (reference::cpu_has_avx2()) {
      lane_links = reference::LaneLinks::build(n, offsets.data(), links);
      gathers.push_back({8, [&](int i0, Real (*f)[8]) {
                           reference::spring_forces8_avx2(s.data(), n, lane_links, params.data(), i0 / 8, f);
                         }});
    } else {
      std::printf("(no AVX2 on this CPU: the 8-lane gather is not tested here)\n");
    }
  }
  int compared = 0;
  for (const Gather& gather : gathers)
  for (int i0 = 0; i0 < n; i0 += gather.width) {
    const int lanes = std::min(gather.width, n - i0);
    Real f[3][8];
    gather.run(i0, f);
    for (int l = 0; l < lanes; ++l) {
      const int i = i0 + l;
      auto at = [&](int k) { return reference::Vec3R<Real>(s[k][0], s[k][1], s[k][2]); };
      reference::Vec3R<Real> ref = reference::Vec3R<Real>::Zero();
      for (std::int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
        const LinkParams<Real>& q = params[static_cast<std::size_t>(links[k].param)];
        const SpringLink L{links[k].other, double(q.rest_length), double(q.stiffness), double(q.damping)};
        ref += reference::spring_force<Real>(at(i), at(n + i), at(L.other), at(n + L.other), L);
      }
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(0, std::memcmp(&ref[c], &f[c][l], sizeof(Real))) << gather.width << "-lane gather, slot " << i
                                                                   << " component " << c << ": "
                                                                   << ref[c] << " vs " << f[c][l];
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 3 * n * static_cast<int>(gathers.size()));
}

TEST(CpuFastPaths, SpringGatherIsBitwiseTheScalarSumFloat32) { expect_gather_matches_scalar<float>(); }
TEST(CpuFastPaths, SpringGatherIsBitwiseTheScalarSumFloat64) { expect_gather_matches_scalar<double>(); }

// A chain of n slots, springs between neighbours (CSR both ways), slot 0 pinned.
SystemDesc chain_desc(std::int64_t n) {
  SystemDesc d;
  d.precision = Precision::Float64;
  d.capacity = n;
  d.radius.assign(static_cast<std::size_t>(n), 0.01);
  d.slot_id.resize(static_cast<std::size_t>(n));
  d.link_offsets.push_back(0);
  for (std::int64_t i = 0; i < n; ++i) {
    d.slot_id[static_cast<std::size_t>(i)] = i;
    if (i > 0) d.links.push_back({static_cast<std::int32_t>(i - 1), 0.1, 500.0, 0.2});
    if (i + 1 < n) d.links.push_back({static_cast<std::int32_t>(i + 1), 0.1, 500.0, 0.2});
    d.link_offsets.push_back(static_cast<std::int64_t>(d.links.size()));
  }
  return d;
}

void expect_implicit_cache_follows_state(Precision p) {
  const std::int64_t n = 40;
  const SystemDesc desc = chain_desc(n);
  std::vector<Real4> x0(static_cast<std::size_t>(2 * n)), dir(static_cast<std::size_t>(n));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  for (std::int64_t i = 0; i < n; ++i) {
    x0[static_cast<std::size_t>(i)] = {0.1 * double(i) + u(rng), u(rng), u(rng), i == 0 ? 0.0 : 100.0};
    x0[static_cast<std::size_t>(n + i)] = {u(rng), u(rng), u(rng), 1.0};
    dir[static_cast<std::size_t>(i)] = {1.0 + u(rng), u(rng), 0.5, 0.0};
  }
  auto cached = create_backend(BackendKind::Cpu, p);
  cached->initialize(desc);
  auto state = cached->allocate(2 * n), deriv = cached->allocate(2 * n), in = cached->allocate(n),
       out = cached->allocate(n), pre = cached->allocate(n);
  cached->upload(*state, x0);
  cached->upload(*in, dir);
  const double h = 1.0 / 120;
  cached->implicit_matvec(*state, h, *in, *out);  // builds the cache for this state
  cached->implicit_precondition(*state, h, *in, *pre);
  std::vector<Real4> before, after, after_pre;
  cached->download(*out, before);
  // The state moves (a symplectic substep through backend ops), then again with h/2.
  cached->derivative(*state, *deriv);
  cached->kick_drift(*state, *deriv, 0.01, 0.01);
  for (const double step : {h, 0.5 * h}) {
    cached->implicit_matvec(*state, step, *in, *out);
    cached->implicit_precondition(*state, step, *in, *pre);
    cached->download(*out, after);
    cached->download(*pre, after_pre);
    std::vector<Real4> moved, fresh_out, fresh_pre;
    cached->download(*state, moved);
    auto fresh = create_backend(BackendKind::Cpu, p);
    fresh->initialize(desc);
    auto fs = fresh->allocate(2 * n), fin = fresh->allocate(n), fo = fresh->allocate(n), fp = fresh->allocate(n);
    fresh->upload(*fs, moved);
    fresh->upload(*fin, dir);
    fresh->implicit_matvec(*fs, step, *fin, *fo);
    fresh->implicit_precondition(*fs, step, *fin, *fp);
    fresh->download(*fo, fresh_out);
    fresh->download(*fp, fresh_pre);
    EXPECT_EQ(after, fresh_out) << "matvec, h = " << step;
    EXPECT_EQ(after_pre, fresh_pre) << "precondition, h = " << step;
  }
  EXPECT_NE(before, after);  // the state change did change the product (the test can see staleness)
}

TEST(CpuFastPaths, ImplicitBlockCacheFollowsTheStateFloat32) { expect_implicit_cache_follows_state(Precision::Float32); }
TEST(CpuFastPaths, ImplicitBlockCacheFollowsTheStateFloat64) { expect_implicit_cache_follows_state(Precision::Float64); }

// A rows × cols grid of slots (structural, shear and bend springs of three stiffnesses,
// both ways in CSR), spacing 0.1, two corners pinned, jittered so that some springs are
// stretched and some compressed; then `extra` free slots in no spring.
SystemDesc grid_desc(int rows, int cols, int extra) {
  SystemDesc d;
  const std::int64_t cloth = std::int64_t(rows) * cols, n = cloth + extra;
  d.precision = Precision::Float64;
  d.capacity = n;
  d.drag = 0.3;
  d.radius.assign(static_cast<std::size_t>(n), 0.01);
  d.slot_id.resize(static_cast<std::size_t>(n));
  d.link_offsets.push_back(0);
  const int offsets[12][3] = {{0, 1, 0},  {0, -1, 0}, {1, 0, 0},  {-1, 0, 0},  {1, 1, 1},  {-1, -1, 1},
                              {1, -1, 1}, {-1, 1, 1}, {0, 2, 2},  {0, -2, 2},  {2, 0, 2},  {-2, 0, 2}};
  const double stiffness[3] = {2000, 1500, 200}, rest[3] = {0.1, 0.1 * std::sqrt(2.0), 0.2};
  for (std::int64_t i = 0; i < n; ++i) {
    d.slot_id[static_cast<std::size_t>(i)] = i;
    if (i < cloth) {
      const int r = int(i / cols), c = int(i % cols);
      for (const auto& o : offsets) {
        const int rr = r + o[0], cc = c + o[1];
        if (rr < 0 || rr >= rows || cc < 0 || cc >= cols) continue;
        d.links.push_back({rr * cols + cc, rest[o[2]], stiffness[o[2]], o[2] == 0 ? 0.05 : 0.0});
      }
    }
    d.link_offsets.push_back(static_cast<std::int64_t>(d.links.size()));
  }
  return d;
}

std::vector<Real4> grid_state(const SystemDesc& d, int cols, unsigned seed) {
  const std::int64_t n = d.capacity;
  std::vector<Real4> x(static_cast<std::size_t>(2 * n));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  for (std::int64_t i = 0; i < n; ++i) {
    const double mass = 1e-2;
    const bool pinned = i == 0 || i == cols - 1;
    x[static_cast<std::size_t>(i)] = {0.1 * double(i % cols) + u(rng), u(rng), 0.1 * double(i / cols) + u(rng),
                                      pinned ? 0.0 : 1.0 / mass};
    x[static_cast<std::size_t>(n + i)] = {10 * u(rng), 10 * u(rng), 10 * u(rng), i == n - 1 ? 0.0 : 1.0};  // last: dead
  }
  return x;
}

std::vector<Real4> random_vectors(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Real4> v(n);
  for (auto& e : v) e = {u(rng), u(rng), u(rng), 0.0};
  return v;
}

TEST(CpuFastPaths, AssembledImplicitSystemEqualsTheSpringBlocks) {
  using reference::Vec3R;
  const int rows = 9, cols = 7;
  const SystemDesc desc = grid_desc(rows, cols, 3);
  const std::int64_t n = desc.capacity;
  const std::vector<Real4> x0 = grid_state(desc, cols, 5), dir = random_vectors(std::size_t(n), 6);
  auto b = create_backend(BackendKind::Cpu, Precision::Float64);
  b->initialize(desc);
  auto state = b->allocate(2 * n), in = b->allocate(n), out = b->allocate(n), pre = b->allocate(n),
       rhs = b->allocate(n);
  b->upload(*state, x0);
  b->upload(*in, dir);
  const double h = 1.0 / 240;
  b->implicit_rhs(*state, h, *rhs);
  b->implicit_matvec(*state, h, *in, *out);
  b->implicit_precondition(*state, h, *in, *pre);
  std::vector<Real4> got, got_pre, got_rhs;
  b->download(*out, got);
  b->download(*pre, got_pre);
  b->download(*rhs, got_rhs);
  auto at = [&](const std::vector<Real4>& v, std::int64_t i) { return Vec3R<double>(v[i][0], v[i][1], v[i][2]); };
  auto is_free = [&](std::int64_t i) { return x0[i][3] != 0.0 && x0[n + i][3] != 0.0; };
  int compressed = 0;
  const Vec3R<double> g(desc.gravity[0], desc.gravity[1], desc.gravity[2]);
  for (std::int64_t i = 0; i < n; ++i) {
    Vec3R<double> want = at(dir, i), want_rhs = Vec3R<double>::Zero(), want_pre = Vec3R<double>::Zero();
    if (is_free(i)) {
      const double m = 1.0 / x0[i][3];
      Eigen::Matrix3d D = m * (1.0 + h * desc.drag) * Eigen::Matrix3d::Identity();
      want = D * at(dir, i);
      Vec3R<double> f = m * (g - desc.drag * at(x0, n + i));
      for (std::int64_t k = desc.link_offsets[i]; k < desc.link_offsets[i + 1]; ++k) {
        const SpringLink& L = desc.links[static_cast<std::size_t>(k)];
        const Vec3R<double> xi = at(x0, i), xj = at(x0, L.other), vi = at(x0, n + i), vj = at(x0, n + L.other);
        const Eigen::Matrix3d B = reference::spring_system_block<double>(xi, xj, L, h);
        D += B;
        want += B * (at(dir, i) - (is_free(L.other) ? at(dir, L.other) : Vec3R<double>::Zero()));
        f += reference::spring_force<double>(xi, vi, xj, vj, L);
        f -= h * reference::spring_stiffness_block<double>(xi, xj, L) * (vi - vj);
        if ((xi - xj).norm() < L.rest_length) ++compressed;
      }
      want_rhs = h * f;
      want_pre = D.inverse() * at(dir, i);
    }
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(got[i][c], want[c], 1e-12 * (1.0 + std::abs(want[c]))) << "A p, slot " << i << " component " << c;
      EXPECT_NEAR(got_rhs[i][c], want_rhs[c], 1e-12 * (1.0 + std::abs(want_rhs[c]))) << "rhs, slot " << i;
      EXPECT_NEAR(got_pre[i][c], want_pre[c], 1e-12 * (1.0 + std::abs(want_pre[c]))) << "P^-1 p, slot " << i;
    }
  }
  EXPECT_GT(compressed, 10);  // the filter's branch is exercised
}

TEST(CpuFastPaths, ImplicitProductIsBitwiseItsScalarTwinFloat32) {
  for (const int cols : {7, 16}) {  // 9 × 7 + 3 = 66 slots: the last 8-row block is partial
    const int rows = 9;
    SystemDesc desc = grid_desc(rows, cols, 3);
    desc.precision = Precision::Float32;
    const std::int64_t n = desc.capacity;
    auto backend = create_backend(BackendKind::Cpu, Precision::Float32);
    backend->initialize(desc);
    auto* cpu = dynamic_cast<reference::CpuBackend<float>*>(backend.get());
    ASSERT_NE(cpu, nullptr);
    if (!cpu->implicit_lanes()) std::printf("(no AVX2 on this CPU: the 8-row product is not tested here)\n");
    auto state = backend->allocate(2 * n), in = backend->allocate(n), fast = backend->allocate(n),
         fused = backend->allocate(n), scalar = backend->allocate(n);
    backend->upload(*state, grid_state(desc, cols, 8));
    backend->upload(*in, random_vectors(std::size_t(n), 9));
    const double h = 1.0 / 600;
    backend->implicit_matvec(*state, h, *in, *fast);
    const double pap = backend->implicit_matvec_dot(*state, h, *in, *fused);
    cpu->implicit_matvec_scalar(*state, h, *in, *scalar);
    std::vector<Real4> a, f, c;
    backend->download(*fast, a);
    backend->download(*fused, f);
    backend->download(*scalar, c);
    ASSERT_EQ(a.size(), c.size());
    for (std::size_t i = 0; i < a.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(0, std::memcmp(&a[i][k], &c[i][k], sizeof(double))) << "slot " << i << ": " << a[i][k] << " vs " << c[i][k];
        EXPECT_EQ(0, std::memcmp(&f[i][k], &c[i][k], sizeof(double))) << "fused, slot " << i;
      }
    EXPECT_EQ(pap, backend->dot(*in, *fused));  // under one chunk: the same sum as dot()
    // The 8-slot assembly (implicit_assemble8_avx2) against the scalar one over the CSR:
    // the right-hand side, the preconditioner (D⁻¹) and the product, bit for bit.
    auto plain_backend = create_backend(BackendKind::Cpu, Precision::Float32);
    auto* plain = dynamic_cast<reference::CpuBackend<float>*>(plain_backend.get());
    plain->use_implicit_lanes(false);
    plain->initialize(desc);
    ASSERT_FALSE(plain->implicit_lanes());
    // ... and the CG update (implicit_advance8_avx2 on whole 8-row blocks, then the tail).
    struct Out {
      std::vector<Real4> rhs, pre, prod, x, r, z;
      std::array<double, 2> sums{};
    };
    auto run = [&](Backend& on, Out& out) {
      auto st = on.allocate(2 * n), v = on.allocate(n), r = on.allocate(n), z = on.allocate(n), o = on.allocate(n),
           x = on.allocate(n), rr = on.allocate(n);
      on.upload(*st, grid_state(desc, cols, 8));
      on.upload(*v, random_vectors(std::size_t(n), 9));
      on.upload(*x, random_vectors(std::size_t(n), 10));
      on.upload(*rr, random_vectors(std::size_t(n), 11));
      on.implicit_rhs(*st, h, *r);
      on.implicit_precondition(*st, h, *v, *z);
      on.implicit_matvec(*st, h, *v, *o);
      on.download(*r, out.rhs);
      on.download(*z, out.pre);
      on.download(*o, out.prod);
      out.sums = on.implicit_cg_advance(*st, h, 0.37, *x, *rr, *z, *v, *o);
      on.download(*x, out.x);
      on.download(*rr, out.r);
      on.download(*z, out.z);
    };
    Out lanes, scalar_out;
    run(*backend, lanes);
    run(*plain, scalar_out);
    EXPECT_EQ(lanes.sums[0], scalar_out.sums[0]) << "r.r";
    EXPECT_EQ(lanes.sums[1], scalar_out.sums[1]) << "r.z";
    int nonzero = 0;
    for (std::size_t i = 0; i < lanes.rhs.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        auto same = [&](const std::vector<Real4>& u, const std::vector<Real4>& w) {
          return std::memcmp(&u[i][k], &w[i][k], sizeof(double)) == 0;
        };
        EXPECT_TRUE(same(lanes.rhs, scalar_out.rhs)) << "rhs, slot " << i;
        EXPECT_TRUE(same(lanes.pre, scalar_out.pre)) << "P^-1, slot " << i;
        EXPECT_TRUE(same(lanes.prod, scalar_out.prod)) << "A p, slot " << i;
        EXPECT_TRUE(same(lanes.x, scalar_out.x)) << "x, slot " << i;
        EXPECT_TRUE(same(lanes.r, scalar_out.r)) << "r, slot " << i;
        EXPECT_TRUE(same(lanes.z, scalar_out.z)) << "z, slot " << i;
        nonzero += lanes.rhs[i][k] != 0.0;
      }
    EXPECT_GT(nonzero, 3 * (n - 4) - 3);  // every free slot has a right-hand side
  }
}

}  // namespace
}  // namespace drape
