#include "mpi/bisection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "drape/error.hpp"

namespace drape::mpi {

bool Box::contains(const Vec3& p) const {
  for (int k = 0; k < 3; ++k)
    if (!(p[k] >= lo[k] && p[k] < hi[k])) return false;
  return true;
}

double Box::distance(const Vec3& p) const {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double d = p[k] < lo[k] ? lo[k] - p[k] : (p[k] >= hi[k] ? p[k] - hi[k] : 0.0);
    d2 += d * d;
  }
  return std::sqrt(d2);
}

Partition::Partition(const std::vector<Vec3>& points, int parts) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<Vec3> work;
  work.reserve(points.size());
  for (const Vec3& p : points)
    if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) work.push_back(p);
  boxes_.resize(static_cast<std::size_t>(std::max(parts, 1)));
  build(work, 0, work.size(), std::max(parts, 1), Box{{-inf, -inf, -inf}, {inf, inf, inf}});
}

int Partition::build(std::vector<Vec3>& points, std::size_t begin, std::size_t end, int parts, const Box& box) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  if (parts == 1) {
    const int part = static_cast<int>(std::count_if(nodes_.begin(), nodes_.end(), [](const Node& n) { return n.part >= 0; }));
    nodes_[static_cast<std::size_t>(index)].part = part;
    boxes_[static_cast<std::size_t>(part)] = box;
    return index;
  }
  // The longest axis of the points' own bounding box (of the box's finite extent when
  // it holds fewer than two points).
  Vec3 lo, hi;
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::isfinite(box.lo[k]) ? box.lo[k] : (std::isfinite(box.hi[k]) ? box.hi[k] - 1.0 : 0.0);
    hi[k] = std::isfinite(box.hi[k]) ? box.hi[k] : lo[k] + 1.0;
  }
  if (end > begin) {
    lo = hi = points[begin];
    for (std::size_t i = begin; i < end; ++i)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], points[i][k]);
        hi[k] = std::max(hi[k], points[i][k]);
      }
  }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
  const int left_parts = parts / 2;
  const std::size_t count = end - begin;
  const std::size_t left_count = count * static_cast<std::size_t>(left_parts) / static_cast<std::size_t>(parts);
  double cut = 0.5 * (lo[axis] + hi[axis]);
  if (left_count > 0 && left_count < count) {
    const auto first = points.begin() + static_cast<std::ptrdiff_t>(begin);
    const auto nth = first + static_cast<std::ptrdiff_t>(left_count);
    const auto last = points.begin() + static_cast<std::ptrdiff_t>(end);
    auto less = [axis](const Vec3& a, const Vec3& b) { return a[axis] < b[axis]; };
    std::nth_element(first, nth, last, less);
    const double right_min = (*nth)[axis];
    const double left_max = (*std::max_element(first, nth, less))[axis];
    // Midway between the two sides (the cut is half-open: p < cut goes left).
    cut = left_max < right_min ? 0.5 * (left_max + right_min) : right_min;
  }
  // Points on the left of the cut first (the nth_element order may put ties either way).
  const auto mid = std::partition(points.begin() + static_cast<std::ptrdiff_t>(begin),
                                  points.begin() + static_cast<std::ptrdiff_t>(end),
                                  [axis, cut](const Vec3& p) { return p[axis] < cut; });
  const auto split = static_cast<std::size_t>(mid - points.begin());
  Box left_box = box, right_box = box;
  left_box.hi[axis] = cut;
  right_box.lo[axis] = cut;
  const int l = build(points, begin, split, left_parts, left_box);
  const int r = build(points, split, end, parts - left_parts, right_box);
  Node& node = nodes_[static_cast<std::size_t>(index)];
  node.axis = axis;
  node.cut = cut;
  node.left = l;
  node.right = r;
  return index;
}

int Partition::owner(const Vec3& p) const {
  if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) return 0;
  int index = 0;
  while (nodes_[static_cast<std::size_t>(index)].axis >= 0) {
    const Node& n = nodes_[static_cast<std::size_t>(index)];
    index = p[n.axis] < n.cut ? n.left : n.right;
  }
  return nodes_[static_cast<std::size_t>(index)].part;
}

std::vector<double> Partition::encode() const {
  std::vector<double> out;
  out.reserve(nodes_.size() * 5);
  for (const Node& n : nodes_)
    out.insert(out.end(), {static_cast<double>(n.axis), n.cut, static_cast<double>(n.left),
                           static_cast<double>(n.right), static_cast<double>(n.part)});
  return out;
}

Partition Partition::decode(const std::vector<double>& numbers) {
  auto bad = [](const char* why) { throw Error(ExitCode::BadInput, std::string("mpi partition: ") + why); };
  if (numbers.empty() || numbers.size() % 5 != 0) bad("not five numbers a node");
  Partition p;
  const int count = static_cast<int>(numbers.size() / 5);
  int leaves = 0;
  for (int k = 0; k < count; ++k) {
    const double* f = numbers.data() + 5 * k;
    Node n;
    n.axis = static_cast<int>(f[0]);
    n.cut = f[1];
    n.left = static_cast<int>(f[2]);
    n.right = static_cast<int>(f[3]);
    n.part = static_cast<int>(f[4]);
    // Children come after their parent (build() numbers them so): the walk terminates.
    const bool leaf_ok = n.axis == -1 && n.part >= 0 && n.part < count;
    const bool inner_ok = n.axis >= 0 && n.axis < 3 && n.left > k && n.left < count && n.right > k && n.right < count;
    if (!leaf_ok && !inner_ok) bad("a node out of range");
    leaves += n.axis == -1 ? 1 : 0;
    p.nodes_.push_back(n);
  }
  p.boxes_.resize(static_cast<std::size_t>(leaves));
  std::vector<bool> seen(static_cast<std::size_t>(leaves), false);
  for (const Node& n : p.nodes_) {
    if (n.axis != -1) continue;
    if (n.part >= leaves || seen[static_cast<std::size_t>(n.part)]) bad("a part number out of range or repeated");
    seen[static_cast<std::size_t>(n.part)] = true;
  }
  const double inf = std::numeric_limits<double>::infinity();
  p.assign_boxes(0, Box{{-inf, -inf, -inf}, {inf, inf, inf}});
  return p;
}

void Partition::assign_boxes(int node, const Box& box) {
  const Node& n = nodes_[static_cast<std::size_t>(node)];
  if (n.axis < 0) {
    boxes_[static_cast<std::size_t>(n.part)] = box;
    return;
  }
  Box left = box, right = box;
  left.hi[n.axis] = n.cut;
  right.lo[n.axis] = n.cut;
  assign_boxes(n.left, left);
  assign_boxes(n.right, right);
}

}  // namespace drape::mpi
