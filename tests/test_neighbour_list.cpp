// The cpu backend's DEM neighbour list (cpu_reference/neighbour_list.hpp, dem_list.hpp)
// against the brute-force oracle, on clouds that stress the grid, both grids, both
// precisions and skins from none to twice the largest diameter, after every sphere has
// moved up to the half margin the pipeline allows between builds:
// - the contacts among the listed pairs are exactly the brute-force O(N²) contacts;
// - every free sphere's force is dem_force's (the brute-force sum) to the bit;
// - through the backend, derivative() gives the same bits on 1 and 2 threads.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "backend_matrix.hpp"
#include "backends/registry.hpp"
#include "contact_helpers.hpp"
#include "cpu_reference/contacts.hpp"
#include "pipeline/system_builder.hpp"

using namespace drape;
using namespace drape::testing;
using reference::CpuGrid;
using reference::NeighbourList;
using reference::Vec4Of;

namespace {

struct Cloud {
  const char* name;
  std::vector<Vec3> points;
  double rmin, rmax;
};

std::vector<Cloud> clouds() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Cloud> out;
  auto cloud = [&](const char* name, int n, auto&& gen, double rmin, double rmax) {
    Cloud c{name, {}, rmin, rmax};
    for (int i = 0; i < n; ++i) c.points.push_back(gen(i));
    out.push_back(std::move(c));
  };
  // Dense enough that most spheres touch a few others.
  cloud("uniform", 900, [&](int) { return Vec3{0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)}; }, 0.01, 0.03);
  std::normal_distribution<double> g(0.0, 0.02);
  cloud("clustered", 700, [&](int i) {
    const double c = 0.3 * (i % 3);
    return Vec3{c + g(rng), 0.5 * c + g(rng), g(rng)};
  }, 0.004, 0.012);
  cloud("lattice", 729, [&](int i) {  // 9³ spheres 2.05 r apart, jittered: the benchmark's packing
    return Vec3{0.0205 * (i % 9) + 2e-4 * u(rng), 0.0205 * ((i / 9) % 9) + 2e-4 * u(rng), 0.0205 * (i / 81) + 2e-4 * u(rng)};
  }, 0.01, 0.01);
  cloud("one cell", 50, [&](int) { return Vec3{0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)}; }, 0.02, 0.02);
  cloud("centred at 1e3", 600, [&](int) { return Vec3{1e3 + 0.3 * u(rng), 1e3 + 0.3 * u(rng), 1e3 + 0.3 * u(rng)}; },
        0.01, 0.03);
  return out;
}

Scene cloud_scene(const Cloud& c, BroadPhase bp, double skin) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Scene s = contact_scene(ContactModel::Dem, 1e-4, 1);
  s.contacts.broad_phase = bp;
  s.contacts.skin = skin;
  s.contacts.friction = 0.3;
  s.contacts.damping = 2.0;
  for (const Vec3& p : c.points)
    s.particles.push_back(particles_at({p}, {}, 0.5 + u(rng), c.rmin + (c.rmax - c.rmin) * u(rng)));
  if (!c.points.empty()) {  // two spheres with coincident centres: listed, but no force between them
    const Vec3 p{c.points[0][0] - 1.0, c.points[0][1], c.points[0][2]};
    s.particles.push_back(particles_at({p, p}, {}, 1.0, c.rmax));
  }
  Emitter e;  // never emits: dead slots at the end of the sortable range
  e.rate = 1.0;
  e.max_particles = 4;
  e.mass = 1.0;
  e.radius = c.rmax;
  s.emitters.push_back(e);
  return s;
}

// A system as the cpu backend holds it after a broad phase (slots in sorted order, the
// list built), then moved as far as the pipeline lets it move before the next build.
template <typename Real>
struct Built {
  ContactDesc desc;
  std::int64_t n = 0;
  std::vector<Vec4Of<Real>> s;
  std::vector<Real> radius;
  CpuGrid grid;
  NeighbourList list;
};

template <typename Real>
Built<Real> build_and_move(const Scene& scene, double past_margin = 1.0) {
  Built<Real> r;
  const SystemLayout layout = build_system(scene, std::is_same_v<Real, float> ? Precision::Float32 : Precision::Float64);
  r.desc = layout.desc.contacts;
  r.n = layout.capacity;
  for (const Real4& e : layout.initial_state) r.s.push_back({Real(e[0]), Real(e[1]), Real(e[2]), Real(e[3])});
  for (double x : layout.desc.radius) r.radius.push_back(Real(x));
  const std::int64_t b = r.desc.sortable_begin, n = r.n;
  reference::grid_compute_keys<Real>(r.grid, r.desc, r.s, n);
  reference::grid_counting_sort(r.grid, r.desc);
  reference::grid_cell_ranges(r.grid, r.desc);
  std::vector<Vec4Of<Real>> s4;
  std::vector<Real> s1;
  std::vector<reference::CellCoord> sc;
  reference::permute_ranges(r.s, s4, {b, n + b}, r.grid.index);
  reference::permute_ranges(r.radius, s1, {b}, r.grid.index);
  reference::permute_ranges(r.grid.cells, sc, {0}, r.grid.index);
  reference::build_neighbour_list<Real>(r.list, r.grid, r.desc, r.s.data(), n);
  // Each live sphere moves by up to (cell_size − ri − rj)/2 for the largest pair (the
  // grid's margin), by a function of where it is (so coincident spheres stay so), and
  // gets a random velocity; some spheres are pinned, some die.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // past_margin > 1: further than that, as a stage state or a caller's state may be.
  const double half = past_margin * 0.999 * 0.5 * layout.grid_margin / std::sqrt(3.0);
  for (std::int64_t i = b; i < n; ++i) {
    Vec4Of<Real>& x = r.s[static_cast<std::size_t>(i)];
    Vec4Of<Real>& v = r.s[static_cast<std::size_t>(n + i)];
    if (v[3] == Real(0)) continue;
    const double phase = 1e3 * (double(x[0]) + 2.0 * double(x[1]) + 3.0 * double(x[2]));
    for (int a = 0; a < 3; ++a) {
      x[static_cast<std::size_t>(a)] += Real(half * std::sin(phase + a));
      v[static_cast<std::size_t>(a)] = Real(u(rng));
    }
    if (i % 7 == 3) x[3] = 0;  // pinned: pushes others, takes no force
    if (i % 13 == 5) v[3] = 0;  // died after the build
  }
  return r;
}

template <typename Real>
bool touching(const Built<Real>& r, std::int64_t i, std::int64_t j) {
  const std::int64_t n = r.n;
  if (r.s[static_cast<std::size_t>(n + i)][3] == Real(0) || r.s[static_cast<std::size_t>(n + j)][3] == Real(0))
    return false;
  const auto& a = r.s[static_cast<std::size_t>(i)];
  const auto& c = r.s[static_cast<std::size_t>(j)];
  const Real dx = c[0] - a[0], dy = c[1] - a[1], dz = c[2] - a[2];
  const Real rr = r.radius[static_cast<std::size_t>(i)] + r.radius[static_cast<std::size_t>(j)];
  const Real d2 = dx * dx + (dy * dy + dz * dz);
  return d2 < rr * rr && d2 != Real(0);
}

template <typename Real>
void expect_list_equals_brute_force() {
  int cases = 0, touching_cases = 0, pushed_cases = 0;
  for (const Cloud& cloud : clouds())
    for (BroadPhase bp : {BroadPhase::Grid, BroadPhase::HashedGrid})
      for (double skin_per_diameter : {0.0, 0.1, 0.5, 2.0}) {
        SCOPED_TRACE(::testing::Message() << cloud.name << ", " << to_string(bp) << ", skin "
                                          << skin_per_diameter << " diameters");
        const Built<Real> r = build_and_move<Real>(cloud_scene(cloud, bp, skin_per_diameter * 2.0 * cloud.rmax));
        const std::int64_t b = r.desc.sortable_begin, n = r.n;
        // Contacts: those among the listed pairs, and those of all pairs.
        std::set<std::array<std::int64_t, 2>> listed, brute;
        for (std::int64_t p = 0; p < r.list.pairs(); ++p) {
          const std::int64_t i = b + r.list.first[static_cast<std::size_t>(p)];
          const std::int64_t j = b + r.list.second[static_cast<std::size_t>(p)];
          ASSERT_LT(i, j);
          if (touching(r, i, j)) listed.insert({i, j});
        }
        for (std::int64_t i = b; i < n; ++i)
          for (std::int64_t j = i + 1; j < n; ++j)
            if (touching(r, i, j)) brute.insert({i, j});
        EXPECT_EQ(listed, brute);
        touching_cases += brute.size() > cloud.points.size() / 4;
        // Forces: the list pass against dem_force over every slot.
        ContactDesc bf = r.desc;
        bf.broad_phase = BroadPhase::BruteForce;
        const reference::ContactView<Real> brute_view{r.s.data(), n, r.radius.data(), &r.grid, &bf, nullptr};
        const reference::ContactView<Real> list_view{r.s.data(), n, r.radius.data(), &r.grid, &r.desc, &r.list};
        std::vector<Vec4Of<Real>> force;
        reference::DemScratch<Real> scratch;
        const Vec4Of<Real>* f = reference::dem_forces<Real>(list_view, scratch, force);
        std::int64_t differ = 0, pushed = 0;
        for (std::int64_t i = b; i < n; ++i) {
          if (r.s[static_cast<std::size_t>(i)][3] == Real(0) || r.s[static_cast<std::size_t>(n + i)][3] == Real(0))
            continue;
          const auto want = reference::dem_force<Real>(brute_view, i);
          for (int a = 0; a < 3; ++a) differ += f[i - b][static_cast<std::size_t>(a)] != want[a];
          pushed += want.squaredNorm() > Real(0);
        }
        EXPECT_EQ(differ, 0) << "force components not equal to the brute-force sum's bits";
        pushed_cases += pushed > 0;
        ++cases;
      }
  EXPECT_GT(touching_cases, cases / 2) << "most clouds touch";
  EXPECT_GT(pushed_cases, cases / 2);
}

TEST(NeighbourList, ContactsAndForcesEqualBruteForceFloat64) { expect_list_equals_brute_force<double>(); }
TEST(NeighbourList, ContactsAndForcesEqualBruteForceFloat32) { expect_list_equals_brute_force<float>(); }

// Moved past the grid's margin (here up to 8 times it), pairs that were farther apart
// than cell_size at the build come into contact: they are in no list, yet Backend counts
// every touching pair of the 27 build-time cells, as the device kernels gather them. The
// forces must be the cell scan's to the bit (dem_force_gathered: the devices' order of
// sums), and within rounding of dem_force over the cells (the same contacts summed pair by
// pair); that such pairs occur is checked too, so the case tests what it means to.
template <typename Real>
void expect_cell_scan_past_the_margin() {
  std::int64_t unlisted_contacts = 0;
  for (const Cloud& cloud : clouds())
    for (BroadPhase bp : {BroadPhase::Grid, BroadPhase::HashedGrid}) {
      SCOPED_TRACE(::testing::Message() << cloud.name << ", " << to_string(bp));
      const Built<Real> r = build_and_move<Real>(cloud_scene(cloud, bp, 0.1 * 2.0 * cloud.rmax), 8.0);
      const std::int64_t b = r.desc.sortable_begin, n = r.n;
      std::set<std::array<std::int64_t, 2>> listed;
      for (std::int64_t p = 0; p < r.list.pairs(); ++p)
        listed.insert({b + r.list.first[static_cast<std::size_t>(p)], b + r.list.second[static_cast<std::size_t>(p)]});
      const reference::ContactView<Real> cells_view{r.s.data(), n, r.radius.data(), &r.grid, &r.desc, nullptr};
      const reference::ContactView<Real> list_view{r.s.data(), n, r.radius.data(), &r.grid, &r.desc, &r.list};
      for (std::int64_t i = b; i < n; ++i)
        reference::for_each_candidate(r.grid, r.desc, n, i, [&](std::int64_t j) {
          if (j > i && touching(r, i, j) && !listed.count({i, j})) ++unlisted_contacts;
        });
      std::vector<Vec4Of<Real>> force;
      reference::DemScratch<Real> scratch;
      const Vec4Of<Real>* f = reference::dem_forces<Real>(list_view, scratch, force);
      std::int64_t differ = 0;
      double worst = 0.0, scale = 0.0;
      for (std::int64_t i = b; i < n; ++i) {
        if (r.s[static_cast<std::size_t>(i)][3] == Real(0) || r.s[static_cast<std::size_t>(n + i)][3] == Real(0))
          continue;
        const auto want = reference::dem_force_gathered<Real>(cells_view, i);
        const auto pairwise = reference::dem_force<Real>(cells_view, i);
        for (int a = 0; a < 3; ++a) {
          differ += f[i - b][static_cast<std::size_t>(a)] != want[a];
          worst = std::max(worst, std::abs(double(f[i - b][static_cast<std::size_t>(a)]) - double(pairwise[a])));
          scale = std::max(scale, std::abs(double(pairwise[a])));
        }
      }
      EXPECT_EQ(differ, 0) << "force components not equal to the cell scan's bits";
      // A lost contact costs a whole pair force (k times an overlap, here a percent of the
      // largest force or more); rounding, a few ulps of the largest.
      EXPECT_LE(worst, 64.0 * std::numeric_limits<Real>::epsilon() * scale);
    }
  EXPECT_GT(unlisted_contacts, 0) << "no contact outside the list: the case does not reach past the margin";
}

TEST(NeighbourList, PastTheMarginForcesEqualTheCellScanFloat64) { expect_cell_scan_past_the_margin<double>(); }
TEST(NeighbourList, PastTheMarginForcesEqualTheCellScanFloat32) { expect_cell_scan_past_the_margin<float>(); }

// Spheres crushed into one another (a diverging run) would make a list of hundreds of
// partners a sphere: past its budget the build keeps no pairs, says so, and the forces are
// the cell scan's to the bit. Small systems keep their list (the budget's floor).
template <typename Real>
void expect_overflowed_list_scans_the_cells() {
  const Cloud crushed = clouds()[3];  // "one cell": 50 spheres, every one touching every other
  ASSERT_STREQ(crushed.name, "one cell");
  Built<Real> r = build_and_move<Real>(cloud_scene(crushed, BroadPhase::Grid, 0.0));
  const std::int64_t b = r.desc.sortable_begin, n = r.n;
  EXPECT_FALSE(r.list.overflowed);
  EXPECT_GT(r.list.pairs(), 1000) << "the default budget keeps a small system's list";
  // Rebuilt at the state it was built from with a budget of 4 pairs a sphere.
  Built<Real> at_build = build_and_move<Real>(cloud_scene(crushed, BroadPhase::Grid, 0.0), 0.0);
  reference::build_neighbour_list<Real>(r.list, r.grid, r.desc, at_build.s.data(), n, 4 * (n - b));
  EXPECT_TRUE(r.list.overflowed);
  EXPECT_EQ(r.list.pairs(), 0);
  EXPECT_FALSE(reference::neighbour_list_holds<Real>(r.list, r.desc, r.s.data(), n, r.radius.data()));
  const reference::ContactView<Real> cells_view{r.s.data(), n, r.radius.data(), &r.grid, &r.desc, nullptr};
  const reference::ContactView<Real> list_view{r.s.data(), n, r.radius.data(), &r.grid, &r.desc, &r.list};
  std::vector<Vec4Of<Real>> force;
  reference::DemScratch<Real> scratch;
  const Vec4Of<Real>* f = reference::dem_forces<Real>(list_view, scratch, force);
  std::int64_t differ = 0, pushed = 0, free_live = 0;
  for (std::int64_t i = b; i < n; ++i) {
    if (r.s[static_cast<std::size_t>(i)][3] == Real(0) || r.s[static_cast<std::size_t>(n + i)][3] == Real(0)) continue;
    const auto want = reference::dem_force_gathered<Real>(cells_view, i);
    for (int a = 0; a < 3; ++a) differ += f[i - b][static_cast<std::size_t>(a)] != want[a];
    pushed += want.squaredNorm() > Real(0);
    ++free_live;
  }
  EXPECT_EQ(differ, 0) << "force components not equal to the cell scan's bits";
  EXPECT_GT(pushed, free_live / 2) << "most spheres are pushed: the forces compared are contact forces";
}

TEST(NeighbourList, PastItsBudgetTheListScansTheCellsFloat64) { expect_overflowed_list_scans_the_cells<double>(); }
TEST(NeighbourList, PastItsBudgetTheListScansTheCellsFloat32) { expect_overflowed_list_scans_the_cells<float>(); }

// The whole derivative on a settled-looking lattice of 4096 spheres (enough to run the
// parallel passes) is the same on one thread and on two, in both precisions.
TEST(NeighbourList, DerivativeIsTheSameOnOneAndTwoThreads) {
  Cloud lattice{"lattice", {}, 0.01, 0.01};
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 4096; ++i)
    lattice.points.push_back({0.0199 * (i % 16) + 2e-4 * u(rng), 0.0199 * ((i / 16) % 16) + 2e-4 * u(rng),
                              0.0199 * (i / 256) + 2e-4 * u(rng)});
  const int threads = omp_get_max_threads();
  for (Precision p : {Precision::Float32, Precision::Float64}) {
    SCOPED_TRACE(to_string(p));
    auto backend = create_backend(BackendKind::Cpu, p);
    const SystemLayout layout = build_system(cloud_scene(lattice, BroadPhase::HashedGrid, 0.002), backend->precision());
    backend->initialize(layout.desc);
    auto state = backend->allocate(2 * layout.capacity);
    auto deriv = backend->allocate(2 * layout.capacity);
    std::vector<Real4> init = layout.initial_state;
    for (std::int64_t i = layout.capacity; i < 2 * layout.capacity; ++i)
      for (int a = 0; a < 3; ++a) init[static_cast<std::size_t>(i)][static_cast<std::size_t>(a)] = 0.1 * u(rng);
    backend->upload(*state, init);
    backend->broad_phase(*state);
    std::vector<Real4> one, two;
    omp_set_num_threads(1);
    backend->derivative(*state, *deriv);
    backend->download(*deriv, one);
    omp_set_num_threads(2);
    backend->derivative(*state, *deriv);
    backend->download(*deriv, two);
    omp_set_num_threads(threads);
    std::int64_t differ = 0, pushed = 0;
    const auto cap = static_cast<std::size_t>(layout.capacity);
    for (std::size_t i = 0; i < one.size(); ++i)
      for (int a = 0; a < 3; ++a) {
        differ += one[i][static_cast<std::size_t>(a)] != two[i][static_cast<std::size_t>(a)];
        pushed += i >= cap && std::abs(one[i][static_cast<std::size_t>(a)]) > 1e-3;  // accelerations (no gravity)
      }
    EXPECT_EQ(differ, 0);
    EXPECT_GT(pushed, 1000) << "the lattice is in contact";
  }
}

}  // namespace

namespace {

// The cpu particle step measures the state it writes (bounds, finiteness, motion since the
// build, the list's reach) so that max_motion, find_unstable and the next step's list check
// skip their passes (cpu_backend.hpp, StepStats). On a lattice falling onto a floor between
// walls, rebuilt only every third step (so that the list stops holding in between), every
// answer from the measures equals the one from a copy of the same state (a new stamp: the
// full pass), and a step from the state equals a step from its copy bit for bit.
TEST(NeighbourList, StepMeasuresEqualTheFullPasses) {
  Cloud lattice{"lattice", {}, 0.01, 0.01};
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 2048; ++i)
    lattice.points.push_back({0.0205 * (i % 16) + 0.012, 0.0205 * ((i / 16) % 16) + 0.012, 0.0205 * (i / 256) + 0.012});
  for (Precision p : {Precision::Float32, Precision::Float64}) {
    SCOPED_TRACE(to_string(p));
    Scene scene = cloud_scene(lattice, BroadPhase::Grid, 0.002);
    scene.gravity = {0, -9.81, 0};
    scene.planes.push_back({{0, 0, 0}, {0, 1, 0}, 0.3, 0.0});
    scene.planes.push_back({{0, 0, 0}, {1, 0, 0}, 0.3, 0.0});
    scene.planes.push_back({{0.33, 0, 0}, {-1, 0, 0}, 0.3, 0.0});
    auto backend = create_backend(BackendKind::Cpu, p);
    const SystemLayout layout = build_system(scene, backend->precision());
    backend->initialize(layout.desc);
    const std::int64_t n2 = 2 * layout.capacity;
    auto a = backend->allocate(n2), c = backend->allocate(n2), ref = backend->allocate(n2), work = backend->allocate(n2);
    auto next = backend->allocate(n2), next_c = backend->allocate(n2);
    std::vector<Real4> init = layout.initial_state;
    for (std::int64_t i = layout.capacity; i < n2; ++i)
      for (int k = 0; k < 3; ++k) init[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = 0.8 * u(rng);
    backend->upload(*a, init);
    const Vec3 center{0.16, 0.16, 0.16};
    int shortcut_misses = 0, stale_steps = 0;
    for (int step = 0; step < 12; ++step) {
      if (step % 3 == 0) {
        backend->broad_phase(*a);
        backend->copy(*ref, *a);
      }
      backend->symplectic_euler_collide_step(*a, *next, *work, 2e-3);
      backend->copy(*c, *next);  // the same contents under a new stamp
      const auto m1 = backend->max_motion(*next, *ref), m2 = backend->max_motion(*c, *ref);
      EXPECT_EQ(m1[0], m2[0]) << "step " << step;
      EXPECT_EQ(m1[1], m2[1]) << "step " << step;
      for (double limit : {0.05, 0.2, 0.3, 1.0}) {
        const InstabilityReport r1 = backend->find_unstable(*next, center, limit);
        const InstabilityReport r2 = backend->find_unstable(*c, center, limit);
        EXPECT_EQ(r1.slot, r2.slot) << "step " << step << ", limit " << limit;
        EXPECT_EQ(r1.non_finite, r2.non_finite);
        shortcut_misses += r1.slot >= 0;
      }
      stale_steps += 2.0 * (m1[0] + 0.01) > layout.desc.contacts.cell_size;  // past the list's margin
      // The next step from the measured state and from its copy.
      backend->symplectic_euler_collide_step(*next, *a, *work, 2e-3);  // first, while next's measures stand
      backend->symplectic_euler_collide_step(*c, *next_c, *work, 2e-3);
      std::vector<Real4> x1, x2;
      backend->download(*a, x1);
      backend->download(*next_c, x2);
      std::int64_t differ = 0;
      for (std::size_t i = 0; i < x1.size(); ++i)
        for (int k = 0; k < 3; ++k) differ += x1[i][static_cast<std::size_t>(k)] != x2[i][static_cast<std::size_t>(k)];
      EXPECT_EQ(differ, 0) << "step " << step;
    }
    EXPECT_GT(shortcut_misses, 0) << "some limit is tight enough to name a slot";
    EXPECT_GT(stale_steps, 0) << "some steps ran past the list's margin";
  }
}

}  // namespace
