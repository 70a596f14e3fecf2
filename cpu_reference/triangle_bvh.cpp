#include "cpu_reference/triangle_bvh.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace drape::reference {
namespace {

Point3 point_of(const Vec3& v) { return {v[0], v[1], v[2]}; }

struct Builder {
  const std::vector<std::array<Vec3, 3>>& triangles;
  std::vector<std::int32_t> order;  // input indices, permuted into leaf order
  TriangleBvh& bvh;

  double centroid(std::int32_t t, int axis) const {
    const auto& tri = triangles[static_cast<std::size_t>(t)];
    return tri[0][axis] + tri[1][axis] + tri[2][axis];  // 3 × the centroid: only the order matters
  }

  void build(std::int32_t begin, std::int32_t end, std::int32_t depth) {
    const auto node = static_cast<std::int32_t>(bvh.node_first.size());
    bvh.depth = std::max(bvh.depth, depth);
    double lo[3], hi[3], c_lo[3], c_hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = c_lo[k] = std::numeric_limits<double>::infinity();
      hi[k] = c_hi[k] = -std::numeric_limits<double>::infinity();
    }
    for (std::int32_t i = begin; i < end; ++i) {
      const auto& tri = triangles[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
      for (int k = 0; k < 3; ++k) {
        for (const Vec3& v : tri) {
          lo[k] = std::min(lo[k], v[k]);
          hi[k] = std::max(hi[k], v[k]);
        }
        const double c = centroid(order[static_cast<std::size_t>(i)], k);
        c_lo[k] = std::min(c_lo[k], c);
        c_hi[k] = std::max(c_hi[k], c);
      }
    }
    bvh.node_bounds.insert(bvh.node_bounds.end(), {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]});
    bvh.node_first.push_back(begin);
    bvh.node_count.push_back(end - begin);
    if (end - begin <= kBvhLeafSize) return;
    bvh.node_count[static_cast<std::size_t>(node)] = 0;
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (c_hi[k] - c_lo[k] > c_hi[axis] - c_lo[axis]) axis = k;
    const std::int32_t mid = begin + (end - begin) / 2;
    // Ties broken by index, so that the tree does not depend on the library's nth_element.
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](std::int32_t a, std::int32_t b) {
                       const double ca = centroid(a, axis), cb = centroid(b, axis);
                       return ca < cb || (ca == cb && a < b);
                     });
    build(begin, mid, depth + 1);
    bvh.node_first[static_cast<std::size_t>(node)] = static_cast<std::int32_t>(bvh.node_first.size());
    build(mid, end, depth + 1);
  }
};

double box_distance2(const TriangleBvh& bvh, std::int32_t node, const Point3& p) {
  const double* b = bvh.node_bounds.data() + 6 * node;
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double gap = std::max({b[k] - p[k], 0.0, p[k] - b[3 + k]});
    d2 += gap * gap;
  }
  return d2;
}

// Whether x0 + s d meets the node's box inflated by `radius` for some s in [0, s_max].
bool segment_meets_box(const TriangleBvh& bvh, std::int32_t node, const Point3& x0, const Point3& d, double radius,
                       double s_max) {
  const double* b = bvh.node_bounds.data() + 6 * node;
  double enter = 0, exit = s_max;
  for (int k = 0; k < 3; ++k) {
    const double lo = b[k] - radius, hi = b[3 + k] + radius;
    if (d[k] == 0) {
      if (x0[k] < lo || x0[k] > hi) return false;
      continue;
    }
    double t0 = (lo - x0[k]) / d[k], t1 = (hi - x0[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    exit = std::min(exit, t1);
    if (enter > exit) return false;
  }
  return true;
}

// Depth first over the nodes `accept` lets in, calling `visit` on each of their leaves' triangles
// (by leaf-order position); a short explicit stack, as a device kernel would have.
template <class AcceptNode, class VisitTriangle>
void traverse(const TriangleBvh& bvh, AcceptNode accept, VisitTriangle visit) {
  if (bvh.node_first.empty()) return;
  std::int32_t stack[kBvhMaxDepth + 2];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const std::int32_t node = stack[--top];
    if (!accept(node)) continue;
    const std::int32_t count = bvh.node_count[static_cast<std::size_t>(node)];
    const std::int32_t first = bvh.node_first[static_cast<std::size_t>(node)];
    if (count > 0) {
      for (std::int32_t i = first; i < first + count; ++i) visit(i);
    } else {
      stack[top++] = first;     // right: later
      stack[top++] = node + 1;  // left: next
    }
  }
}

// The nearest-point walk: of an inner node's children the nearer box is walked first, so
// that the best distance (`bound2`, which `visit` lowers) shrinks early and more of the
// far boxes fail the test. The order changes no answer: a box is skipped only when it is
// farther than the best so far, and ties go to the lowest input index either way.
template <class VisitTriangle>
void traverse_nearest_first(const TriangleBvh& bvh, const Point3& p, const double& bound2, VisitTriangle visit) {
  if (bvh.node_first.empty()) return;
  std::int32_t stack[kBvhMaxDepth + 2];
  double stack_d2[kBvhMaxDepth + 2];
  int top = 0;
  stack_d2[top] = box_distance2(bvh, 0, p);
  stack[top++] = 0;
  while (top > 0) {
    --top;
    const std::int32_t node = stack[top];
    if (stack_d2[top] > bound2) continue;
    const std::int32_t count = bvh.node_count[static_cast<std::size_t>(node)];
    const std::int32_t first = bvh.node_first[static_cast<std::size_t>(node)];
    if (count > 0) {
      for (std::int32_t i = first; i < first + count; ++i) visit(i);
      continue;
    }
    std::int32_t near = node + 1, far = first;
    double near_d2 = box_distance2(bvh, near, p), far_d2 = box_distance2(bvh, far, p);
    if (far_d2 < near_d2) {
      std::swap(near, far);
      std::swap(near_d2, far_d2);
    }
    if (far_d2 <= bound2) {
      stack_d2[top] = far_d2;
      stack[top++] = far;
    }
    if (near_d2 <= bound2) {
      stack_d2[top] = near_d2;
      stack[top++] = near;
    }
  }
}

bool better(double value, std::int32_t id, double best, std::int32_t best_id) {
  return value < best || (value == best && id < best_id);
}

}  // namespace

TriangleBvh build_triangle_bvh(const std::vector<std::array<Vec3, 3>>& triangles) {
  if (triangles.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max() / 2))
    throw std::length_error("build_triangle_bvh: too many triangles for 32-bit node indices");
  TriangleBvh bvh;
  if (triangles.empty()) return bvh;
  Builder builder{triangles, std::vector<std::int32_t>(triangles.size()), bvh};
  std::iota(builder.order.begin(), builder.order.end(), 0);
  builder.build(0, static_cast<std::int32_t>(triangles.size()), 0);
  if (bvh.depth > kBvhMaxDepth) throw std::length_error("build_triangle_bvh: tree deeper than the traversal stack");
  bvh.triangle_id = builder.order;
  bvh.corners.reserve(9 * triangles.size());
  for (std::int32_t t : builder.order)
    for (const Vec3& v : triangles[static_cast<std::size_t>(t)]) bvh.corners.insert(bvh.corners.end(), v.begin(), v.end());
  return bvh;
}

NearestTriangle nearest_triangle(const TriangleBvh& bvh, const Point3& p, double radius) {
  NearestTriangle best;
  double best_d2 = radius * radius;
  std::int32_t best_id = std::numeric_limits<std::int32_t>::max();
  traverse_nearest_first(bvh, p, best_d2, [&](std::int32_t i) {
    const Point3 q = closest_point_on_triangle(p, bvh_corner(bvh, i, 0), bvh_corner(bvh, i, 1), bvh_corner(bvh, i, 2));
    const double d2 = (q - p).squaredNorm();
    const std::int32_t id = bvh.triangle_id[static_cast<std::size_t>(i)];
    if (d2 <= radius * radius && better(d2, id, best_d2, best_id)) {
      best_d2 = d2;
      best_id = id;
      best = {id, std::sqrt(d2), q};
    }
  });
  return best;
}

NearestTriangle nearest_triangle_brute_force(const std::vector<std::array<Vec3, 3>>& triangles, const Point3& p,
                                             double radius) {
  NearestTriangle best;
  double best_d2 = radius * radius;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const auto& tri = triangles[t];
    const Point3 q = closest_point_on_triangle(p, point_of(tri[0]), point_of(tri[1]), point_of(tri[2]));
    const double d2 = (q - p).squaredNorm();
    if (d2 <= best_d2 && (best.triangle < 0 || d2 < best_d2)) {
      best_d2 = d2;
      best = {static_cast<std::int32_t>(t), std::sqrt(d2), q};
    }
  }
  return best;
}

FirstContact first_contact(const TriangleBvh& bvh, const Point3& x0, const Point3& x1, double radius) {
  FirstContact best;
  const Point3 d = x1 - x0;
  std::int32_t best_id = std::numeric_limits<std::int32_t>::max();
  traverse(
      bvh, [&](std::int32_t node) { return segment_meets_box(bvh, node, x0, d, radius, std::min(best.s, 1.0)); },
      [&](std::int32_t i) {
        const double s = sweep_triangle(bvh_corner(bvh, i, 0), bvh_corner(bvh, i, 1), bvh_corner(bvh, i, 2), x0, x1, radius);
        const std::int32_t id = bvh.triangle_id[static_cast<std::size_t>(i)];
        if (s <= 1.0 && better(s, id, best.s, best_id)) {
          best = {id, s};
          best_id = id;
        }
      });
  return best;
}

FirstContact first_contact_brute_force(const std::vector<std::array<Vec3, 3>>& triangles, const Point3& x0,
                                       const Point3& x1, double radius) {
  FirstContact best;
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const auto& tri = triangles[t];
    const double s = sweep_triangle(point_of(tri[0]), point_of(tri[1]), point_of(tri[2]), x0, x1, radius);
    if (s <= 1.0 && s < best.s) best = {static_cast<std::int32_t>(t), s};
  }
  return best;
}

}  // namespace drape::reference
