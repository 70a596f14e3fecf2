// The device backends' DEM neighbour list (kernels/common/dr_contacts.h
// dr_neighbour_list_entry, host/src/backends/device/device_neighbour_list.cpp) against the
// 27-cell scan it replaces, on every backend × precision (on cpu the same calls check that
// the key changes nothing there either):
//   - a lattice with overlapping clusters, moved within the half margin after the build:
//     derivative() and the fused symplectic step read the list (counted) and give the
//     scan's bits;
//   - moved past the margin: the list is not read, and the bits are still the scan's;
//   - spheres packed into one cell, so that rows overflow: those slots scan their cells,
//     the bits are the scan's;
//   - a falling pile run by the pipeline with a skin gives the same final state with the
//     list and without it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "backends/registry.hpp"
#include "contact_helpers.hpp"
#include "pipeline/system_builder.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

class DeviceNeighbourList : public BackendTest {};

constexpr double kRadius = 0.01;

// side³ spheres 2.05 r apart and jittered, plus pairs pushed into one another, with
// friction and random velocities: many contacts of every kind, a skin of a fifth of r.
Scene lattice(int side, double spacing_in_r, bool list) {
  Scene s = contact_scene(ContactModel::Dem, 1e-4, 1);
  s.gravity = {0, -9.81, 0};
  s.contacts.stiffness = 1e4;
  s.contacts.damping = 1.0;
  s.contacts.friction = 0.3;
  s.contacts.skin = 0.2 * kRadius;
  s.contacts.neighbour_list = list;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.05 * kRadius, 0.05 * kRadius), vel(-0.5, 0.5);
  std::vector<Vec3> x, v;
  const double a = spacing_in_r * kRadius;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < side; ++k) {
        const double squeeze = (i + j + k) % 5 == 0 ? -0.3 * kRadius : 0.0;  // some overlap their neighbour
        x.push_back({a * i + squeeze + jitter(rng), a * j + jitter(rng), a * k + jitter(rng)});
        v.push_back({vel(rng), vel(rng), vel(rng)});
      }
  s.particles.push_back(particles_at(x, v, 0.004, kRadius));
  return s;
}

struct Evaluated {
  std::vector<Real4> deriv, stepped;
  std::int64_t listed = 0;
};

// Builds the grid (after one max_motion call: the pipeline's sign of a kept skin), moves
// every live sphere by `reach` × the half margin (a smooth function of where it is),
// measures the motion as the pipeline does, then evaluates the forces and one step.
Evaluated evaluate(const BackendCase& bc, const Scene& scene, double reach) {
  Evaluated out;
  std::unique_ptr<Backend> b = create_backend(bc.backend, bc.precision);
  const SystemLayout layout = build_system(scene, bc.precision);
  b->initialize(layout.desc);
  const std::int64_t n = layout.capacity;
  auto u = b->allocate(2 * n), ref = b->allocate(2 * n), d = b->allocate(2 * n), u1 = b->allocate(2 * n),
       work = b->allocate(2 * n);
  b->upload(*u, layout.initial_state);
  b->copy(*ref, *u);
  b->max_motion(*u, *ref);
  b->broad_phase(*u);
  b->copy(*ref, *u);
  std::vector<Real4> s;
  b->download(*u, s);
  const double half = reach * 0.999 * 0.5 * layout.grid_margin / std::sqrt(3.0);
  for (std::int64_t i = 0; i < n; ++i) {
    Real4& x = s[static_cast<std::size_t>(i)];
    const double phase = 1e3 * (x[0] + 2.0 * x[1] + 3.0 * x[2]);
    for (int a = 0; a < 3; ++a) x[a] += half * std::sin(phase + a);
  }
  b->upload(*u, s);
  b->max_motion(*u, *ref);
  b->derivative(*u, *d);
  b->symplectic_euler_step(*u, *u1, *work, 1e-4);
  b->download(*d, out.deriv);
  b->download(*u1, out.stepped);
  out.listed = b->listed_force_passes();
  return out;
}

bool has_device_list(BackendKind b) { return b != BackendKind::Cpu; }

// The device backends' list adds the scan's contacts in the scan's order: the same bits.
// The cpu backend's list sums each pair once and the scan per sphere (cpu_reference/
// dem_list.hpp): the same contacts, rounded differently, so within a few ulps of the
// largest entry.
void expect_same_values(const BackendCase& bc, const std::vector<Real4>& got, const std::vector<Real4>& want,
                        const char* what) {
  ASSERT_EQ(got.size(), want.size());
  double scale = 0.0;
  for (const Real4& e : want)
    for (int a = 0; a < 4; ++a) scale = std::max(scale, std::abs(e[a]));
  const double tol = has_device_list(bc.backend) ? 0.0 : 64.0 * epsilon_of(bc.precision) * scale;
  std::size_t differ = 0, first = got.size();
  for (std::size_t k = 0; k < got.size(); ++k)
    for (int a = 0; a < 4; ++a)
      if (!(std::abs(got[k][a] - want[k][a]) <= tol)) {
        ++differ;
        first = std::min(first, k);
      }
  EXPECT_EQ(differ, 0u) << what << ": first differing entry " << first << " (tolerance " << tol << ")";
}

TEST_P(DeviceNeighbourList, ListedForcesAreTheCellScansWithinTheMargin) {
  Evaluated listed, scanned;
  DRAPE_OR_SKIP(listed = evaluate(GetParam(), lattice(9, 2.05, true), 1.0));
  DRAPE_OR_SKIP(scanned = evaluate(GetParam(), lattice(9, 2.05, false), 1.0));
  expect_same_values(GetParam(), listed.deriv, scanned.deriv, "derivative");
  expect_same_values(GetParam(), listed.stepped, scanned.stepped, "symplectic step");
  EXPECT_EQ(scanned.listed, 0) << "neighbour_list false never reads a list";
  if (has_device_list(GetParam().backend)) {
    EXPECT_EQ(listed.listed, 2) << "both evaluations read the list";
  }
}

TEST_P(DeviceNeighbourList, PastTheMarginTheCellsAreScanned) {
  Evaluated listed, scanned;
  DRAPE_OR_SKIP(listed = evaluate(GetParam(), lattice(9, 2.05, true), 3.0));
  DRAPE_OR_SKIP(scanned = evaluate(GetParam(), lattice(9, 2.05, false), 3.0));
  expect_same_values(GetParam(), listed.deriv, scanned.deriv, "derivative");
  expect_same_values(GetParam(), listed.stepped, scanned.stepped, "symplectic step");
  EXPECT_EQ(listed.listed, 0) << "a state past the margin must not read the list";
}

TEST_P(DeviceNeighbourList, OverflowingRowsScanTheirCells) {
  // 4³ spheres 0.4 r apart: up to 63 partners each, more than any row holds.
  Evaluated listed, scanned;
  DRAPE_OR_SKIP(listed = evaluate(GetParam(), lattice(4, 0.4, true), 1.0));
  DRAPE_OR_SKIP(scanned = evaluate(GetParam(), lattice(4, 0.4, false), 1.0));
  expect_same_values(GetParam(), listed.deriv, scanned.deriv, "derivative");
  expect_same_values(GetParam(), listed.stepped, scanned.stepped, "symplectic step");
  if (has_device_list(GetParam().backend)) {
    EXPECT_EQ(listed.listed, 2);
  }
}

TEST_P(DeviceNeighbourList, PipelineRunIsTheSameWithAndWithoutTheList) {
  const auto run = [&](bool list) {
    Scene s = lattice(6, 2.3, list);
    s.time.steps = 300;
    s.time.output_every = 300;
    s.gravity = {0, -9.81, 0};
    add_open_box(s, 0.02, 0.3, 0.2, 0.2);
    for (ParticleGroup& g : s.particles)
      for (Vec3& x : g.positions) x[1] += kRadius, x[0] -= 0.0115 * 2.3 * 2.5, x[2] -= 0.0115 * 2.3 * 2.5;
    Simulation sim(s, options());
    return run_to_end(sim);
  };
  ParticleSnapshot with, without;
  DRAPE_OR_SKIP(with = run(true));
  DRAPE_OR_SKIP(without = run(false));
  ASSERT_EQ(with.ids, without.ids);
  // The cpu backend's two paths round differently (above) and a pile's collisions
  // amplify that: after 300 steps of 0.1 ms, within a micrometre in float64 and a fifth of
  // a radius in float32 (67 µm measured).
  const double tol = has_device_list(GetParam().backend) ? 0.0 : (is_float32() ? 0.2 * kRadius : 1e-6);
  std::size_t differ = 0;
  double worst = 0.0;
  for (std::size_t k = 0; k < with.positions.size(); ++k)
    for (int a = 0; a < 3; ++a) {
      const double d = std::abs(with.positions[k][a] - without.positions[k][a]);
      worst = std::max(worst, d);
      differ += !(d <= tol);
    }
  EXPECT_EQ(differ, 0u) << "the list changes the result of a skin run (largest difference " << worst << " m)";
}

INSTANTIATE_TEST_SUITE_P(AllBackends, DeviceNeighbourList, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
