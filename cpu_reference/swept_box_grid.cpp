#include "cpu_reference/swept_box_grid.hpp"

#include <algorithm>
#include <cmath>

namespace drape::reference {

std::int64_t SweptBoxGrid::key(std::int64_t i, std::int64_t j, std::int64_t k) const {
  constexpr std::int64_t kBias = 1 << 20, kMask = (1 << 21) - 1;  // 21 bits a coordinate, wrapping
  return (((i + kBias) & kMask) << 42) | (((j + kBias) & kMask) << 21) | ((k + kBias) & kMask);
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

void SweptBoxGrid::build(const std::vector<Box3>& boxes, double min_cell) {
  boxes_ = boxes;
  entries_.clear();
  ranges_.clear();
  large_.clear();
  double side = 0;
  for (const Box3& b : boxes) side += std::max({b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], b.hi[2] - b.lo[2]});
  cell_ = std::max(boxes.empty() ? 1.0 : side / static_cast<double>(boxes.size()), min_cell);
  std::array<std::int64_t, 3> lo{}, hi{};
  for (std::size_t n = 0; n < boxes.size(); ++n) {
    if (!cell_range(boxes[n], lo, hi)) {
      large_.push_back(static_cast<std::int32_t>(n));
      continue;
    }
    for (auto i = lo[0]; i <= hi[0]; ++i)
      for (auto j = lo[1]; j <= hi[1]; ++j)
        for (auto k = lo[2]; k <= hi[2]; ++k) entries_.emplace_back(key(i, j, k), static_cast<std::int32_t>(n));
  }
  std::sort(entries_.begin(), entries_.end());
  for (std::size_t e = 0; e < entries_.size();) {
    std::size_t f = e;
    while (f < entries_.size() && entries_[f].first == entries_[e].first) ++f;
    ranges_.emplace(entries_[e].first, std::make_pair(static_cast<std::int32_t>(e), static_cast<std::int32_t>(f)));
    e = f;
  }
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
    for (auto i = lo[0]; i <= hi[0]; ++i)
      for (auto j = lo[1]; j <= hi[1]; ++j)
        for (auto k = lo[2]; k <= hi[2]; ++k) {
          const auto it = ranges_.find(key(i, j, k));
          if (it == ranges_.end()) continue;
          for (auto e = it->second.first; e < it->second.second; ++e) consider(entries_[static_cast<std::size_t>(e)].second);
        }
  }
  std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end());
}

}  // namespace drape::reference
