// Recursive coordinate bisection: space cut into `parts` boxes holding (nearly) equal
// particle counts. No MPI here: every rank computes the same partition from the same
// points, so the cut needs no communication and can be unit-tested in one process.
#pragma once

#include <vector>

#include "drape/scene.hpp"

namespace drape::mpi {

// An axis-aligned box; the outer faces lie at ±infinity, so the boxes tile all of space
// and every point has exactly one owner.
struct Box {
  Vec3 lo, hi;
  bool contains(const Vec3& p) const;  // lo <= p < hi on every axis (half-open: no ties)
  double distance(const Vec3& p) const;  // 0 inside
};

class Partition {
 public:
  // Cuts the bounding box of `points` along its longest axis at the count-weighted
  // position (the left part gets floor(parts/2)/parts of the points), recursively,
  // until there are `parts` boxes. parts >= 1; points may be empty (then halves of the
  // unit box).
  Partition(const std::vector<Vec3>& points, int parts);

  int parts() const { return static_cast<int>(boxes_.size()); }
  const Box& box(int part) const { return boxes_[static_cast<std::size_t>(part)]; }
  // The part whose box holds p (a walk down the cut tree, O(log parts)). A non-finite
  // coordinate goes to part 0 (the instability check then names the particle).
  int owner(const Vec3& p) const;

  // The cut tree as plain numbers, five per node, and back: a rebalance is cut on rank 0
  // and broadcast (so every rank has the identical partition), and checkpoints keep it.
  // decode throws Error(BadInput) for numbers that are not a cut tree.
  std::vector<double> encode() const;
  static Partition decode(const std::vector<double>& numbers);

 private:
  Partition() = default;
  void assign_boxes(int node, const Box& box);
  struct Node {
    int axis = -1;      // -1: a leaf
    double cut = 0.0;   // left: p[axis] < cut
    int left = -1, right = -1;
    int part = -1;      // leaves
  };
  int build(std::vector<Vec3>& points, std::size_t begin, std::size_t end, int parts, const Box& box);
  std::vector<Node> nodes_;
  std::vector<Box> boxes_;
};

}  // namespace drape::mpi
