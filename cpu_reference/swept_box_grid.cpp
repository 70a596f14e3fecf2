#include "cpu_reference/swept_box_grid.hpp"

#include <algorithm>
#include <cmath>

namespace drape::reference {

std::size_t SweptBoxGrid::bucket(std::int64_t i, std::int64_t j, std::int64_t k) const {
  // The hash of Teschner et al. 2003 (spatial hashing for deformable bodies).
  const auto h = (static_cast<std::uint64_t>(i) * 73856093u) ^ (static_cast<std::uint64_t>(j) * 19349663u) ^
                 (static_cast<std::uint64_t>(k) * 83492791u);
  return static_cast<std::size_t>(h & (start_.size() - 2));  // start_ has buckets + 1 entries
}

bool SweptBoxGrid::cell_range(const Box3& b, std::array<std::int64_t, 3>& lo, std::array<std::int64_t, 3>& hi) const {
  std::int64_t cells = 1;
  for (int d = 0; d < 3; ++d) {
    const double span = (b.hi[d] - b.lo[d]) / cell_;
    constexpr double kMaxCoordinate = 1e15;  // cells beyond are kept aside: the int64 casts below stay defined
    if (!(std::fabs(b.lo[d] / cell_) < kMaxCoordinate && std::fabs(b.hi[d] / cell_) < kMaxCoordinate &&
          span < kMaxCellsPerBox))
      return false;
    lo[d] = static_cast<std::int64_t>(std::floor(b.lo[d] / cell_));
    hi[d] = static_cast<std::int64_t>(std::floor(b.hi[d] / cell_));
    cells *= hi[d] - lo[d] + 1;
    if (hi[d] - lo[d] + 1 > kMaxCellsPerBox || cells > kMaxCellsPerBox) return false;
  }
  return true;
}

template <typename Fn>
void SweptBoxGrid::for_each_cell(const Box3& b, Fn&& fn) const {
  std::array<std::int64_t, 3> lo{}, hi{};
  if (!cell_range(b, lo, hi)) return;
  for (auto i = lo[0]; i <= hi[0]; ++i)
    for (auto j = lo[1]; j <= hi[1]; ++j)
      for (auto k = lo[2]; k <= hi[2]; ++k) fn(bucket(i, j, k));
}

void SweptBoxGrid::build(const std::vector<Box3>& boxes, double min_cell) {
  boxes_ = boxes;
  large_.clear();
  double side = 0;
  for (const Box3& b : boxes) side += std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  cell_ = std::max(boxes.empty() ? 1.0 : side / static_cast<double>(boxes.size()), min_cell);
  // Count the entries first, to size the buckets.
  std::int64_t total = 0;
  std::array<std::int64_t, 3> lo{}, hi{};
  for (std::size_t n = 0; n < boxes.size(); ++n) {
    if (!cell_range(boxes[n], lo, hi)) {
      large_.push_back(static_cast<std::int32_t>(n));
      continue;
    }
    total += (hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
  }
  std::size_t buckets = 16;
  while (buckets < 2 * static_cast<std::size_t>(total)) buckets *= 2;
  start_.assign(buckets + 1, 0);
  for (const Box3& b : boxes) for_each_cell(b, [&](std::size_t c) { ++start_[c + 1]; });
  for (std::size_t c = 0; c < buckets; ++c) start_[c + 1] += start_[c];
  entries_.resize(static_cast<std::size_t>(total));
  std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t n = 0; n < boxes.size(); ++n)  // ascending n within a bucket
    for_each_cell(boxes[n], [&](std::size_t c) { entries_[static_cast<std::size_t>(fill[c]++)] = static_cast<std::int32_t>(n); });
}

void SweptBoxGrid::query(const Box3& q, std::vector<std::int32_t>& out, std::vector<std::int32_t>& stamp,
                         std::int32_t mark) const {
  const std::size_t first = out.size();
  auto consider = [&](std::int32_t n) {
    if (stamp[static_cast<std::size_t>(n)] == mark) return;
    stamp[static_cast<std::size_t>(n)] = mark;
    if (boxes_[static_cast<std::size_t>(n)].overlaps(q)) out.push_back(n);
  };
  for (std::int32_t n : large_) consider(n);
  std::array<std::int64_t, 3> lo{}, hi{};
  if (!cell_range(q, lo, hi)) {  // a huge query: every box
    for (std::size_t n = 0; n < boxes_.size(); ++n) consider(static_cast<std::int32_t>(n));
  } else {
    for_each_cell(q, [&](std::size_t c) {
      for (auto e = start_[c]; e < start_[c + 1]; ++e) consider(entries_[static_cast<std::size_t>(e)]);
    });
  }
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
}

}  // namespace drape::reference
