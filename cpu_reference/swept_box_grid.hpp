// The broad phase of cloth triangle collision (docs/cloth_collision.md): a uniform grid
// of axis-aligned boxes (primitives swept over the step, inflated by their thickness),
// rebuilt from scratch at every pass. A grid, not the mesh colliders' BVH
// (triangle_bvh.hpp): that tree is built once over static triangles and answers nearest-
// point and swept-point queries, while here every box moves every pass and the query is
// box against box; cloth triangles are all of about one size, which is what a grid wants.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace drape::reference {

struct Box3 {
  std::array<double, 3> lo{}, hi{};
  bool overlaps(const Box3& o) const {
    return lo[0] <= o.hi[0] && o.lo[0] <= hi[0] && lo[1] <= o.hi[1] && o.lo[1] <= hi[1] && lo[2] <= o.hi[2] &&
           o.lo[2] <= hi[2];
  }
};

class SweptBoxGrid {
 public:
  // Files every box; the cell edge is the mean largest box side (at least `min_cell`).
  void build(const std::vector<Box3>& boxes, double min_cell);
  // Appends to `out` the indices of the stored boxes overlapping `query`, ascending and
  // each once; `stamp` is per-caller scratch of size boxes.size() (for threads).
  void query(const Box3& query, std::vector<std::int32_t>& out, std::vector<std::int32_t>& stamp,
             std::int32_t mark) const;

 private:
  // Boxes over this many cells are kept aside and tested against every query.
  static constexpr std::int64_t kMaxCellsPerBox = 4096;
  // Cells are hashed into buckets (a power of two, at least twice the entries); cells that
  // share a bucket only cost box tests, since every candidate's box is tested.
  std::size_t bucket(std::int64_t i, std::int64_t j, std::int64_t k) const;
  bool cell_range(const Box3& b, std::array<std::int64_t, 3>& lo, std::array<std::int64_t, 3>& hi) const;
  template <typename Fn>
  void for_each_cell(const Box3& b, Fn&& fn) const;  // false when the box is kept aside

  double cell_ = 1.0;
  std::vector<Box3> boxes_;
  std::vector<std::int32_t> start_;    // per bucket, counting-sorted: [start_[b], start_[b + 1])
  std::vector<std::int32_t> entries_;  // boxes by bucket, ascending within one
  std::vector<std::int32_t> large_;
};

}  // namespace drape::reference
