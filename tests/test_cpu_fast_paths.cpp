// The cpu backend's fast paths must give the oracle's results bit for bit:
// - the 4-lane spring gather (cpu_reference/spring_gather.hpp) and, where the CPU has
//   AVX2, the 8-lane one over the regrouped links (lane_links.hpp) against spring_force()
//   summed slot by slot, float32 and float64, on random states with varying link
//   counts, partial blocks and coincident spring ends;
// - the implicit Euler block cache (cpu_reference/implicit_blocks.hpp): after the state
//   changes through any backend op, implicit_matvec and implicit_precondition equal those
//   of a fresh backend that never cached anything (a stale cache would not).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <type_traits>
#include <random>
#include <vector>

#include "backends/registry.hpp"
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

}  // namespace
}  // namespace drape
