// The cpu backend's triangle BVH (cpu_reference/triangle_bvh) against brute force over
// random soups of 10^2 .. 10^4 triangles (10^3 at most in the sanitizer build) with
// degenerate and sliver triangles, queried at random points and exactly on edges and
// corners; the closest point on one triangle against dense sampling; the swept query
// against brute force.
#include <gtest/gtest.h>

#include <random>

#include "cpu_reference/triangle_bvh.hpp"
#include "mesh_fixtures.hpp"
#include "sanitized_build.hpp"

namespace drape::reference {
namespace {

Point3 pt(const Vec3& v) { return {v[0], v[1], v[2]}; }

// Random points in and around the cube, then the corners and edge points (midpoints and
// a point a third along each edge) of the first triangles: fewer for the large soups,
// whose brute force is the cost of the test.
std::vector<Point3> query_points(const std::vector<std::array<Vec3, 3>>& soup, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  std::vector<Point3> points;
  const int random_count = soup.size() > 5000 ? 40 : 150;
  const std::size_t on_soup = soup.size() > 5000 ? 8 : 40;
  for (int i = 0; i < random_count; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  for (std::size_t t = 0; t < std::min(soup.size(), on_soup); ++t) {
    for (int k = 0; k < 3; ++k) {
      const Point3 a = pt(soup[t][k]), b = pt(soup[t][(k + 1) % 3]);
      points.push_back(a);
      points.push_back(0.5 * (a + b));
      points.push_back(a + (b - a) / 3.0);
    }
  }
  return points;
}

TEST(MeshBvh, NearestTriangleEqualsBruteForce) {
  for (std::size_t count : {100u, 1000u, 10000u}) {
    if (drape::testing::kSanitizedBuild && count > 1000) continue;
    SCOPED_TRACE(count);
    const auto soup = drape::testing::random_soup(count, 17u + static_cast<std::uint32_t>(count));
    const TriangleBvh bvh = build_triangle_bvh(soup);
    EXPECT_LE(bvh.depth, 20);
    int found = 0;
    const auto points = query_points(soup, 5u);
    for (const Point3& p : points) {
      for (double radius : {0.01, 0.1, 10.0}) {
        const NearestTriangle tree = nearest_triangle(bvh, p, radius);
        const NearestTriangle brute = nearest_triangle_brute_force(soup, p, radius);
        ASSERT_EQ(tree.triangle, brute.triangle) << "p = " << p.transpose() << " radius " << radius;
        if (brute.triangle < 0) continue;
        ++found;
        ASSERT_EQ(tree.distance, brute.distance);
        ASSERT_LE(brute.distance, radius);
      }
    }
    // Radius 10 finds a triangle for every point; the others must find some too.
    EXPECT_GT(found, static_cast<int>(3 * points.size() / 2)) << "the queries must find triangles, or the comparison says little";
  }
}

TEST(MeshBvh, PointsOnTheSoupAreAtDistanceZero) {
  const auto soup = drape::testing::random_soup(1000, 3u);
  const TriangleBvh bvh = build_triangle_bvh(soup);
  for (std::size_t t = 0; t < 40; ++t)
    for (const Vec3& corner : soup[t]) EXPECT_EQ(nearest_triangle(bvh, pt(corner), 1e-3).distance, 0.0);
}

TEST(MeshBvh, FirstContactEqualsBruteForce) {
  for (std::size_t count : {100u, 1000u, 10000u}) {
    if (drape::testing::kSanitizedBuild && count > 1000) continue;
    SCOPED_TRACE(count);
    const auto soup = drape::testing::random_soup(count, 29u + static_cast<std::uint32_t>(count));
    const TriangleBvh bvh = build_triangle_bvh(soup);
    std::mt19937 rng(11u);
    std::uniform_real_distribution<double> u(-0.2, 1.2), step(-0.3, 0.3);
    int hits = 0;
    const auto points = query_points(soup, 7u);
    for (const Point3& x0 : points) {
      const Point3 x1 = x0 + Point3(step(rng), step(rng), step(rng));
      for (double radius : {0.0, 1e-3, 0.02}) {
        const FirstContact tree = first_contact(bvh, x0, x1, radius);
        const FirstContact brute = first_contact_brute_force(soup, x0, x1, radius);
        ASSERT_EQ(tree.triangle, brute.triangle) << "x0 = " << x0.transpose() << " radius " << radius;
        ASSERT_EQ(tree.s, brute.s);
        hits += brute.triangle >= 0;
      }
    }
    EXPECT_GT(hits, static_cast<int>(points.size() / 4)) << "the segments must meet triangles, or the comparison says little";
  }
}

// The closest point lies on the triangle and no sampled point of it is nearer; the
// sampling's spacing h bounds how much nearer the true minimum can be than the samples.
TEST(MeshBvh, ClosestPointOnTriangleBeatsDenseSampling) {
  const auto soup = drape::testing::random_soup(64, 41u);
  std::mt19937 rng(2u);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  constexpr int kSteps = 60;
  for (const auto& t : soup) {
    const Point3 a = pt(t[0]), b = pt(t[1]), c = pt(t[2]);
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    for (int i = 0; i < 20; ++i) {
      const Point3 p = i < 3 ? Point3(pt(t[i])) : Point3(u(rng), u(rng), u(rng));
      const Point3 q = closest_point_on_triangle(p, a, b, c);
      double sampled = 1e300;
      for (int j = 0; j <= kSteps; ++j)
        for (int k = 0; j + k <= kSteps; ++k) {
          const Point3 s = a + (double(j) / kSteps) * (b - a) + (double(k) / kSteps) * (c - a);
          sampled = std::min(sampled, (s - p).norm());
        }
      const double d = (q - p).norm();
      EXPECT_LE(d, sampled + 1e-12);
      EXPECT_GE(d, sampled - longest / kSteps - 1e-12);
      // On the triangle: its distance to the triangle's own samples' hull is the sliver
      // height at most; checked through the point's own nearest distance being zero.
      EXPECT_LE((closest_point_on_triangle(q, a, b, c) - q).norm(), 1e-12);
    }
  }
}

// A segment straight through a triangle's middle at radius R enters at the offset face:
// s = (h0 - R) / travel.
TEST(MeshBvh, SweepEntersTheOffsetFaceAtTheClosedFormTime) {
  const Point3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const Point3 x0(0.25, 0.25, 0.3), x1(0.25, 0.25, -0.7);
  EXPECT_NEAR(sweep_triangle(a, b, c, x0, x1, 0.05), 0.25, 1e-15);
  // Beside the hypotenuse (1, 0, 0)-(0, 1, 0), 0.2 / sqrt(2) off it in the plane: missed
  // at R = 0.1; at R = 0.2 the edge's capsule is entered where z² + 0.02 = R².
  const Point3 y0(0.6, 0.6, 0.3), y1(0.6, 0.6, -0.7);
  EXPECT_EQ(sweep_triangle(a, b, c, y0, y1, 0.1), kNoContact);
  const double R = 0.2;
  const double s_expected = (0.3 - std::sqrt(R * R - 0.02)) / 1.0;
  EXPECT_NEAR(sweep_triangle(a, b, c, y0, y1, R), s_expected, 1e-14);
}

}  // namespace
}  // namespace drape::reference
