// The partition alone (no communication): counts, coverage and the cut axis.
#include <gtest/gtest.h>

#include <random>

#include "drape/error.hpp"
#include "mpi/bisection.hpp"

namespace drape::mpi {
namespace {

std::vector<Vec3> random_points(std::size_t n, Vec3 extent, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> p(n);
  for (auto& x : p)
    for (int k = 0; k < 3; ++k) x[k] = extent[k] * u(rng);
  return p;
}

TEST(Bisection, EachPartHoldsItsShareAndEveryPointOneOwner) {
  const auto points = random_points(10007, {4.0, 1.0, 2.0}, 7);
  for (int parts : {1, 2, 3, 5, 8}) {
    const Partition p(points, parts);
    ASSERT_EQ(p.parts(), parts);
    std::vector<std::size_t> count(static_cast<std::size_t>(parts), 0);
    for (const Vec3& x : points) {
      const int o = p.owner(x);
      ASSERT_GE(o, 0);
      ASSERT_LT(o, parts);
      // The owner's box holds the point and no other box does.
      for (int r = 0; r < parts; ++r) EXPECT_EQ(p.box(r).contains(x), r == o) << "part " << r;
      EXPECT_EQ(p.box(o).distance(x), 0.0);
      ++count[static_cast<std::size_t>(o)];
    }
    // Recursive halving by count: each part within one point per level of its share.
    for (int r = 0; r < parts; ++r)
      EXPECT_NEAR(double(count[static_cast<std::size_t>(r)]), double(points.size()) / parts, 4.0) << parts << " parts";
  }
}

TEST(Bisection, TwoPartsCutTheLongestAxisAtTheMedian) {
  const auto points = random_points(1000, {1.0, 3.0, 0.5}, 3);  // y is longest
  const Partition p(points, 2);
  EXPECT_EQ(p.box(0).hi[1], p.box(1).lo[1]);
  EXPECT_TRUE(std::isinf(p.box(0).hi[0]) && std::isinf(p.box(0).lo[2]));
  std::vector<double> y;
  for (const auto& x : points) y.push_back(x[1]);
  std::sort(y.begin(), y.end());
  EXPECT_GT(p.box(0).hi[1], y[499]);
  EXPECT_LT(p.box(0).hi[1], y[500]);
  // Far outside the points' box still has an owner: the outer faces are at infinity.
  EXPECT_EQ(p.owner({1e9, -1e9, 1e9}), 0);
  EXPECT_EQ(p.owner({-1e9, 1e9, 1e9}), 1);
  EXPECT_DOUBLE_EQ(p.box(1).distance({0.0, p.box(1).lo[1] - 0.25, 0.0}), 0.25);
}

// A rebalance is cut on rank 0 and sent as numbers; a checkpoint keeps them.
TEST(Bisection, TheEncodedCutTreeDecodesToTheSamePartition) {
  const auto points = random_points(2000, {2.0, 1.0, 3.0}, 11);
  for (int parts : {1, 2, 5}) {
    const Partition p(points, parts);
    const Partition q = Partition::decode(p.encode());
    ASSERT_EQ(q.parts(), parts);
    for (int r = 0; r < parts; ++r)
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(q.box(r).lo[k], p.box(r).lo[k]);
        EXPECT_EQ(q.box(r).hi[k], p.box(r).hi[k]);
      }
    for (const Vec3& x : points) ASSERT_EQ(q.owner(x), p.owner(x));
  }
  std::vector<double> broken = Partition(points, 2).encode();
  broken[2] = 0.0;  // the root's left child made the root itself: a walk would never end
  EXPECT_THROW(Partition::decode(broken), Error);
  EXPECT_THROW(Partition::decode({1.0, 2.0}), Error);
}

}  // namespace
}  // namespace drape::mpi
