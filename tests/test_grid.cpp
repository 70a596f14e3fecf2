// Broad phase on every backend × precision: the grid (bounded and hashed) finds exactly
// the pairs that brute force finds, on clouds that stress it; reordering keeps ids.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "backends/registry.hpp"
#include "contact_helpers.hpp"
#include "pipeline/system_builder.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

using Pairs = std::vector<std::array<std::int64_t, 2>>;

struct Cloud {
  const char* name;
  std::vector<Vec3> points;
  std::vector<double> radii;
};

std::vector<Cloud> clouds() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Cloud> out;
  auto cloud = [&](const char* name, int n, auto&& gen, double rmin, double rmax) {
    Cloud c{name, {}, {}};
    for (int i = 0; i < n; ++i) {
      c.points.push_back(gen(i));
      c.radii.push_back(rmin + (rmax - rmin) * u(rng));
    }
    out.push_back(std::move(c));
  };
  cloud("uniform", 1500, [&](int) { return Vec3{u(rng), u(rng), u(rng)}; }, 0.005, 0.03);
  std::normal_distribution<double> g(0.0, 0.03);
  cloud("clustered", 1200, [&](int i) {
    const double c = 0.3 * (i % 4);
    return Vec3{c + g(rng), 0.5 * c + g(rng), g(rng)};
  }, 0.002, 0.01);
  cloud("one cell", 60, [&](int) { return Vec3{0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)}; }, 0.02, 0.02);
  // Far more occupied cells than the hash table has buckets (and some close pairs).
  cloud("wider than the table", 400, [&](int i) {
    const double x = (i / 2) * 7.3 + (i % 2) * 0.9 * u(rng);
    return Vec3{x, 3.1 * std::sin(i / 2), -2.0 * ((i / 2) % 5)};
  }, 0.3, 0.5);
  cloud("centred at 1e4", 800, [&](int) { return Vec3{1e4 + u(rng), 1e4 + u(rng), 1e4 + u(rng)}; }, 0.01, 0.04);
  cloud("negative", 800, [&](int) { return Vec3{-5 - u(rng), -u(rng), -3 * u(rng)}; }, 0.01, 0.05);
  cloud("one particle", 1, [&](int) { return Vec3{0.1, 0.2, 0.3}; }, 0.1, 0.1);
  cloud("none", 0, [&](int) { return Vec3{}; }, 0.1, 0.1);
  return out;
}

Scene cloud_scene(const Cloud& c, BroadPhase bp) {
  Scene s = contact_scene(ContactModel::Dem, 1e-3, 1);
  s.contacts.broad_phase = bp;
  for (std::size_t i = 0; i < c.points.size(); ++i) s.particles.push_back(particles_at({c.points[i]}, {}, 1.0, c.radii[i]));
  // An emitter that has not emitted yet: dead slots at the end of the sortable range.
  Emitter e;
  e.rate = 1.0;
  e.max_particles = 5;
  e.mass = 1.0;
  e.radius = 0.01;
  s.emitters.push_back(e);
  return s;
}

struct GridRun {
  Pairs pairs;
  std::int64_t count = 0;
  std::vector<std::int64_t> ids;
  std::vector<Real4> state;
  SystemLayout layout;
};

GridRun run_grid(const Scene& scene, const BackendCase& bc) {
  GridRun r;
  auto backend = create_backend(bc.backend, bc.precision);
  r.layout = build_system(scene, backend->precision());
  backend->initialize(r.layout.desc);
  auto state = backend->allocate(2 * r.layout.capacity);
  backend->upload(*state, r.layout.initial_state);
  backend->broad_phase(*state);
  r.count = backend->count_contacts(*state, &r.pairs);
  backend->download_ids(r.ids);
  backend->download(*state, r.state);
  return r;
}

class GridTest : public BackendTest {};

TEST_P(GridTest, GridPairsEqualBruteForcePairs) {
  for (const Cloud& c : clouds()) {
    SCOPED_TRACE(c.name);
    GridRun brute, grid, hashed;
    DRAPE_OR_SKIP(brute = run_grid(cloud_scene(c, BroadPhase::BruteForce), GetParam()));
    DRAPE_OR_SKIP(grid = run_grid(cloud_scene(c, BroadPhase::Grid), GetParam()));
    DRAPE_OR_SKIP(hashed = run_grid(cloud_scene(c, BroadPhase::HashedGrid), GetParam()));
    EXPECT_EQ(brute.count, static_cast<std::int64_t>(brute.pairs.size()));
    EXPECT_EQ(grid.pairs, brute.pairs);
    EXPECT_EQ(hashed.pairs, brute.pairs);
    EXPECT_EQ(grid.count, brute.count);
    EXPECT_EQ(hashed.count, brute.count);
    if (c.points.size() > 100) {
      EXPECT_GT(brute.count, 0) << "the cloud should have contacts";
    }
    // The test's own double-precision brute force agrees (float64).
    if (!is_float32()) {
      Pairs mine;
      for (std::size_t i = 0; i < c.points.size(); ++i)
        for (std::size_t j = i + 1; j < c.points.size(); ++j) {
          double d2 = 0;
          for (int k = 0; k < 3; ++k) d2 += (c.points[i][k] - c.points[j][k]) * (c.points[i][k] - c.points[j][k]);
          const double rr = c.radii[i] + c.radii[j];
          if (d2 < rr * rr) mine.push_back({static_cast<std::int64_t>(i), static_cast<std::int64_t>(j)});
        }
      EXPECT_EQ(brute.pairs, mine);
    }
  }
}

TEST_P(GridTest, ReorderKeepsEveryIdWithItsParticle) {
  const Cloud c = clouds()[0];
  GridRun r;
  DRAPE_OR_SKIP(r = run_grid(cloud_scene(c, BroadPhase::HashedGrid), GetParam()));
  const std::int64_t n = r.layout.capacity;
  ASSERT_EQ(static_cast<std::int64_t>(r.ids.size()), n);
  std::vector<int> seen(c.points.size(), 0);
  const double tol = is_float32() ? 1e-6 : 0.0;
  for (std::int64_t s = 0; s < n; ++s) {
    const std::int64_t id = r.ids[static_cast<std::size_t>(s)];
    if (id < 0) {
      EXPECT_GE(s, static_cast<std::int64_t>(c.points.size())) << "dead slots follow the live ones";
      continue;
    }
    ++seen[static_cast<std::size_t>(id)];
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(r.state[static_cast<std::size_t>(s)][k], c.points[static_cast<std::size_t>(id)][k], tol);
  }
  for (int v : seen) EXPECT_EQ(v, 1);
}

// The sort's key width (bit_width(key_count): its passes are 4-bit digits on opencl,
// 8-bit on cuda) at every residue modulo 4, so that each way a last partial pass can fall
// is met, in both keyed modes. Hashed: key_count = next_pow2(2 m) follows the slot count;
// bounded: key_count = the cell count follows the cell size.
TEST_P(GridTest, GridEqualsBruteForceAtEveryKeyWidthModuloFour) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (BroadPhase bp : {BroadPhase::HashedGrid, BroadPhase::Grid}) {
    std::vector<bool> covered(4, false);
    const std::vector<int> sizes = bp == BroadPhase::HashedGrid ? std::vector<int>{100, 200, 400, 800}
                                                                : std::vector<int>{800};
    for (int n : sizes)
      for (double cell : bp == BroadPhase::HashedGrid ? std::vector<double>{0.0}
                                                      : std::vector<double>{0.4, 0.3, 0.2, 0.17, 0.13})
      {
        // About n/2 contacts: a cube of side 0.6 (n/100)^(1/3).
        const double side = 0.6 * std::cbrt(n / 100.0);
        Cloud c{"cloud", {}, {}};
        for (int i = 0; i < n; ++i) {
          c.points.push_back({side * u(rng), side * u(rng), side * u(rng)});
          c.radii.push_back(0.02 + 0.04 * u(rng));
        }
        Scene with = cloud_scene(c, bp), brute_scene = cloud_scene(c, BroadPhase::BruteForce);
        if (cell > 0) with.contacts.cell_size = cell;
        const SystemLayout layout = build_system(with, precision());
        const auto key_count = static_cast<std::uint64_t>(layout.desc.contacts.key_count());
        int width = 0;
        for (std::uint64_t v = key_count; v; v >>= 1) ++width;
        SCOPED_TRACE(::testing::Message() << to_string(bp) << ", " << n << " spheres, key width " << width);
        GridRun brute, grid;
        DRAPE_OR_SKIP(brute = run_grid(brute_scene, GetParam()));
        DRAPE_OR_SKIP(grid = run_grid(with, GetParam()));
        ASSERT_GT(brute.pairs.size(), 20u);
        EXPECT_EQ(grid.pairs, brute.pairs);
        EXPECT_EQ(grid.count, brute.count);
        covered[static_cast<std::size_t>(width % 4)] = true;
      }
    for (int r = 0; r < 4; ++r) EXPECT_TRUE(covered[static_cast<std::size_t>(r)]) << to_string(bp) << " width % 4 = " << r;
  }
}

// 10^5 spheres, against an independent all-pairs search (sweep and prune along x, in
// double). Centres on a 2^-10 lattice and one contact distance whose square lies half
// a lattice unit between attainable squared distances: every pair is decided the same
// in float32 as in double, so the oracle holds for both precisions.
TEST_P(GridTest, GridEqualsAllPairsAtTenToTheFiveSpheres) {
  static const Cloud big = [] {
    std::mt19937_64 rng(5);
    std::uniform_int_distribution<int> q(0, 1800);
    Cloud c{"1e5", {}, {}};
    std::set<std::array<int, 3>> seen;  // no coincident centres
    while (c.points.size() < 100000) {
      const std::array<int, 3> k{q(rng), q(rng), q(rng)};
      if (seen.insert(k).second) c.points.push_back({k[0] / 1024.0, k[1] / 1024.0, k[2] / 1024.0});
    }
    const double rr = std::sqrt((900.0 + 0.5) / (1024.0 * 1024.0));  // (30.008 lattice units)^2 = 900.5
    c.radii.assign(c.points.size(), 0.5 * rr);
    return c;
  }();
  static const Pairs expected = [] {
    const double rr = 2.0 * big.radii[0];
    std::vector<std::size_t> order(big.points.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [](auto a, auto b) { return big.points[a][0] < big.points[b][0]; });
    Pairs out;
    for (std::size_t a = 0; a < order.size(); ++a)
      for (std::size_t b = a + 1; b < order.size(); ++b) {
        const Vec3& p = big.points[order[a]];
        const Vec3& q = big.points[order[b]];
        if (q[0] - p[0] >= rr) break;
        const double d2 = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]);
        if (d2 < rr * rr) {
          const auto i = static_cast<std::int64_t>(order[a]), j = static_cast<std::int64_t>(order[b]);
          out.push_back({std::min(i, j), std::max(i, j)});
        }
      }
    std::sort(out.begin(), out.end());
    return out;
  }();
  ASSERT_GT(expected.size(), 50000u);
  for (BroadPhase bp : {BroadPhase::HashedGrid, BroadPhase::Grid}) {
    SCOPED_TRACE(to_string(bp));
    Scene s = contact_scene(ContactModel::Dem, 1e-3, 1);
    s.contacts.broad_phase = bp;
    ParticleGroup g;
    g.positions = big.points;
    g.mass = 1.0;
    g.radius = big.radii[0];
    s.particles.push_back(g);
    GridRun r;
    DRAPE_OR_SKIP(r = run_grid(s, GetParam()));
    EXPECT_EQ(r.count, static_cast<std::int64_t>(expected.size()));
    EXPECT_TRUE(r.pairs == expected) << r.pairs.size() << " pairs against " << expected.size();
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, GridTest, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
