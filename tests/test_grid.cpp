// Broad phase on every backend × precision: the grid (bounded and hashed) finds exactly
// the pairs that brute force finds, on clouds that stress it; reordering keeps ids.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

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

INSTANTIATE_TEST_SUITE_P(AllBackends, GridTest, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
