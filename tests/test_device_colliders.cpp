// Meshes and moving or turned colliders on the device backends against the cpu backend
// (docs/meshes.md): the device's walk of the uploaded tree (kernels/common/dr_mesh.h)
// equals brute force over random soups with degenerate and sliver triangles, queried at
// random points and exactly on edges and corners; the shipped scenes with a mesh and with
// moving and turned colliders agree with the cpu backend over 300 steps of contacts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "backend_matrix.hpp"
#include "backends/registry.hpp"
#include "cpu_reference/triangle_bvh.hpp"
#include "drape/scene_io.hpp"
#include "drape/simulation.hpp"
#include "mesh_fixtures.hpp"

using namespace drape;
using namespace drape::testing;

namespace {

using reference::Point3;

Point3 pt(const Vec3& v) { return {v[0], v[1], v[2]}; }

// Random points in and around the soup's cube, then corners, midpoints and third points
// of the first triangles' edges (distance 0 exactly).
std::vector<Vec3> query_points(const std::vector<std::array<Vec3, 3>>& soup, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  std::vector<Vec3> points;
  for (int i = 0; i < 200; ++i) points.push_back({u(rng), u(rng), u(rng)});
  for (std::size_t t = 0; t < std::min<std::size_t>(soup.size(), 40); ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = soup[t][k], b = soup[t][(k + 1) % 3];
      points.push_back(a);
      points.push_back({0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])});
      points.push_back({a[0] + (b[0] - a[0]) / 3, a[1] + (b[1] - a[1]) / 3, a[2] + (b[2] - a[2]) / 3});
    }
  return points;
}

class MeshQueries : public BackendTest {
 protected:
  // A backend holding `soup` as its one static mesh (and one particle).
  std::unique_ptr<Backend> backend_with(const std::vector<std::array<Vec3, 3>>& soup) const {
    SystemDesc d;
    d.precision = precision();
    d.capacity = 1;
    d.radius = {0.01};
    d.link_offsets = {0, 0};
    CollisionMesh m;
    m.triangles = soup;
    m.thickness = 1e-3;
    d.meshes.push_back(m);
    auto b = create_backend(GetParam().backend, precision());
    b->initialize(d);
    return b;
  }
  // float32 rounds the corners and every distance at ~1e-7 of the cube.
  double tol() const { return is_float32() ? 2e-6 : 1e-13; }
};

// Same triangle as brute force (in double) or, where two are within rounding of the same
// distance, one at that distance; the same distance to rounding; none only where brute
// force finds none (or finds one within rounding of the radius).
TEST_P(MeshQueries, NearestTriangleEqualsBruteForce) {
  for (std::size_t count : {100u, 3000u}) {
    SCOPED_TRACE(count);
    const auto soup = random_soup(count, 41u + static_cast<std::uint32_t>(count));
    const auto backend = backend_with(soup);
    const std::vector<Vec3> points = query_points(soup, 3u);
    for (double radius : {0.02, 0.2, 10.0}) {
      const std::vector<MeshQueryHit> got = backend->mesh_query(0, points, radius, false);
      ASSERT_EQ(got.size(), points.size());
      int found = 0, same = 0;
      for (std::size_t k = 0; k < points.size(); ++k) {
        const Point3 p = pt(points[k]);
        const auto brute = reference::nearest_triangle_brute_force(soup, p, radius);
        if (brute.triangle < 0) {
          EXPECT_EQ(got[k].triangle, -1) << "point " << k << " radius " << radius;
          continue;
        }
        ++found;
        if (got[k].triangle < 0) {
          EXPECT_GT(brute.distance, radius - tol()) << "missed: point " << k << " radius " << radius;
          continue;
        }
        same += got[k].triangle == brute.triangle;
        EXPECT_NEAR(got[k].value, brute.distance, tol()) << "point " << k;
        const auto& t = soup[static_cast<std::size_t>(got[k].triangle)];
        const double d = (reference::closest_point_on_triangle(p, pt(t[0]), pt(t[1]), pt(t[2])) - p).norm();
        EXPECT_NEAR(d, brute.distance, tol()) << "point " << k << ": triangle " << got[k].triangle << " is not nearest";
        if (k >= 200) {
          EXPECT_LE(got[k].value, tol()) << "a point on the soup, point " << k;
        }
      }
      EXPECT_GT(found, static_cast<int>(points.size() / 3)) << "the queries must find triangles";
      if (!is_float32()) {
        EXPECT_EQ(same, found) << "float64 ties are exact";
      }
    }
  }
}

// First contact along random segments at radii 0 .. 0.02, from random starts and from
// starts exactly on the soup: float64 the same triangle and s; float32 (random starts)
// the same s to 1e-3 at a triangle that brute force puts at that s.
TEST_P(MeshQueries, FirstContactEqualsBruteForce) {
  const auto soup = random_soup(1000, 77u);
  const auto backend = backend_with(soup);
  std::mt19937 rng(13u);
  std::uniform_real_distribution<double> step(-0.3, 0.3);
  const std::vector<Vec3> starts = query_points(soup, 9u);
  std::vector<Vec3> segments;
  for (const Vec3& x0 : starts) {
    segments.push_back(x0);
    segments.push_back({x0[0] + step(rng), x0[1] + step(rng), x0[2] + step(rng)});
  }
  for (double radius : {0.0, 1e-3, 0.02}) {
    const std::vector<MeshQueryHit> got = backend->mesh_query(0, segments, radius, true);
    ASSERT_EQ(got.size(), starts.size());
    int hits = 0, agree = 0;
    for (std::size_t k = 0; k < starts.size(); ++k) {
      const Point3 x0 = pt(segments[2 * k]), x1 = pt(segments[2 * k + 1]);
      const auto brute = reference::first_contact_brute_force(soup, x0, x1, radius);
      hits += brute.triangle >= 0;
      if (!is_float32()) {
        ASSERT_EQ(got[k].triangle, brute.triangle) << "segment " << k << " radius " << radius;
        if (brute.triangle >= 0) {
          EXPECT_NEAR(got[k].value, brute.s, 1e-12) << "segment " << k;
        }
        agree += 1;
        continue;
      }
      // float32 moves the corners by rounding: a start exactly on the soup (k >= 200) is
      // then just off it or just in, either way; and a graze within rounding of the
      // radius may go either way.
      if (k >= 200) continue;
      if ((got[k].triangle < 0) != (brute.triangle < 0)) continue;
      ++agree;
      if (brute.triangle < 0) continue;
      const auto& t = soup[static_cast<std::size_t>(got[k].triangle)];
      const double s_there = reference::sweep_triangle(pt(t[0]), pt(t[1]), pt(t[2]), x0, x1, radius);
      EXPECT_NEAR(s_there, brute.s, 1e-3) << "segment " << k << ": triangle " << got[k].triangle << " is not first";
      EXPECT_NEAR(got[k].value, brute.s, 1e-3) << "segment " << k;
    }
    EXPECT_GT(hits, static_cast<int>(starts.size() / 5)) << "the segments must meet triangles";
    EXPECT_GE(agree, is_float32() ? 197 : static_cast<int>(starts.size())) << "hit or miss differs beyond a few grazes";
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, MeshQueries, ::testing::ValuesIn(all_backend_cases()), case_name);

struct Worst {
  double position = 0.0, velocity = 0.0;
};

// Largest |a − b| of positions, and of velocities relative to 1 + |b|.
Worst worst_difference(const ParticleSnapshot& a, const ParticleSnapshot& b) {
  Worst w;
  for (std::size_t i = 0; i < a.ids.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      w.position = std::max(w.position, std::abs(a.positions[i][k] - b.positions[i][k]));
      w.velocity =
          std::max(w.velocity, std::abs(a.velocities[i][k] - b.velocities[i][k]) / (1.0 + std::abs(b.velocities[i][k])));
    }
  return w;
}

class ShippedColliderScenes : public BackendTest {};

// 300 steps: the particles reach the turned box, the conveyor and the bowl from step
// ~170 on. float64 agrees with the cpu to the last bits (measured 1e-17 on PoCL). float32
// velocities agree to 2e-7 (measured), but the cpu computes the colliders in double and
// the device in float, and a resting contact found at s ~ 1 leaves the particle at the
// contact point for that step: a step more or less of that on the turned box moves a
// particle by a step's travel, ~1 mm (measured worst 1.0 cm after 300 steps).
TEST_P(ShippedColliderScenes, AgreeWithTheCpuOver300Steps) {
  if (GetParam().backend == BackendKind::Cpu) GTEST_SKIP() << "the cpu backend is the reference";
  for (const char* name : {"moving_colliders.json", "mesh_bowl.json"}) {
    SCOPED_TRACE(name);
    const Scene s = load_scene_file(std::string(DRAPE_SOURCE_DIR) + "/scenes/" + name);
    RunOptions o = options();
    o.steps = 300;
    RunOptions c = o;
    c.backend = BackendKind::Cpu;
    Simulation sim(s, o), ref(s, c);
    const ParticleSnapshot a = run_to_end(sim), b = run_to_end(ref);
    ASSERT_EQ(a.ids, b.ids);
    ASSERT_GT(a.ids.size(), 80u);
    const Worst w = worst_difference(a, b);
    EXPECT_LT(w.velocity, is_float32() ? 2e-4 : 1e-10);
    EXPECT_LT(w.position, is_float32() ? 2e-2 : 1e-10);
    // The colliders were met: many particles are off the flight they have without them.
    Scene free = s;
    free.planes.clear();
    free.spheres.clear();
    free.boxes.clear();
    free.meshes.clear();
    Simulation flight(free, c);
    const ParticleSnapshot f = run_to_end(flight);
    ASSERT_EQ(f.ids, b.ids);
    int deflected = 0;
    for (std::size_t i = 0; i < b.ids.size(); ++i) {
      const Vec3 &x = b.positions[i], &y = f.positions[i];
      deflected += std::hypot(x[0] - y[0], x[1] - y[1], x[2] - y[2]) > 1e-3;
    }
    EXPECT_GT(deflected, 20) << "too few particles met the colliders for the comparison to say much";
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, ShippedColliderScenes, ::testing::ValuesIn(all_backend_cases()), case_name);

}  // namespace
