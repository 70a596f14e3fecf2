#include "cpu_reference/fluid_neighbours.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace drape::reference {

namespace {

// Cells per axis at most: beyond it the border cells take everything further out, which
// only merges cells (the distance test still decides), and keys stay within 63 bits.
constexpr std::int64_t kMaxCellsPerAxis = std::int64_t(1) << 20;

using Cell = std::array<std::int64_t, 3>;

}  // namespace

template <typename Real>
NeighbourLists find_neighbours(const std::vector<Eigen::Matrix<Real, 3, 1>>& x, Real h) {
  const auto n = static_cast<std::int64_t>(x.size());
  NeighbourLists out;
  out.offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  if (n == 0) return out;
  Eigen::Matrix<Real, 3, 1> lo = x[0];
  for (const auto& p : x) lo = lo.cwiseMin(p);
  std::vector<Cell> cell(static_cast<std::size_t>(n));
  Cell dims{1, 1, 1};
  for (std::int64_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      double q = std::floor(static_cast<double>((x[static_cast<std::size_t>(i)][a] - lo[a]) / h));
      if (!(q >= 0.0)) q = 0.0;  // a non-finite coordinate: any cell (the check stage reports it)
      const auto c = static_cast<std::int64_t>(std::min<double>(q, double(kMaxCellsPerAxis - 1)));
      cell[static_cast<std::size_t>(i)][static_cast<std::size_t>(a)] = c;
      dims[static_cast<std::size_t>(a)] = std::max(dims[static_cast<std::size_t>(a)], c + 1);
    }
  }
  const auto key_of = [&](const Cell& c) { return c[0] + dims[0] * (c[1] + dims[1] * c[2]); };
  std::vector<std::pair<std::int64_t, std::int32_t>> sorted(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i)
    sorted[static_cast<std::size_t>(i)] = {key_of(cell[static_cast<std::size_t>(i)]), static_cast<std::int32_t>(i)};
  std::sort(sorted.begin(), sorted.end());

  const Real h2 = h * h;
  // Visits the candidates of i in the 27 cells around its own; twice: count, then fill.
  const auto visit = [&](std::int64_t i, auto&& take) {
    const Cell& c = cell[static_cast<std::size_t>(i)];
    const auto& xi = x[static_cast<std::size_t>(i)];
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const Cell d{c[0] + dx, c[1] + dy, c[2] + dz};
          if (d[0] < 0 || d[1] < 0 || d[2] < 0 || d[0] >= dims[0] || d[1] >= dims[1] || d[2] >= dims[2]) continue;
          const std::int64_t key = key_of(d);
          auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(key, std::int32_t(-1)));
          for (; it != sorted.end() && it->first == key; ++it) {
            const std::int32_t j = it->second;
            if (j != i && (x[static_cast<std::size_t>(j)] - xi).squaredNorm() < h2) take(j);
          }
        }
  };
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
  for (std::int64_t i = 0; i < n; ++i) {
    std::int64_t count = 0;
    visit(i, [&](std::int32_t) { ++count; });
    out.offsets[static_cast<std::size_t>(i) + 1] = count;
  }
  for (std::int64_t i = 0; i < n; ++i) out.offsets[static_cast<std::size_t>(i) + 1] += out.offsets[static_cast<std::size_t>(i)];
  out.index.resize(static_cast<std::size_t>(out.offsets.back()));
#pragma omp parallel for schedule(static) if (n >= kFluidParallelFrom)
  for (std::int64_t i = 0; i < n; ++i) {
    std::int64_t k = out.offsets[static_cast<std::size_t>(i)];
    visit(i, [&](std::int32_t j) { out.index[static_cast<std::size_t>(k++)] = j; });
    std::sort(out.index.begin() + out.offsets[static_cast<std::size_t>(i)], out.index.begin() + k);
  }
  return out;
}

template NeighbourLists find_neighbours<float>(const std::vector<Eigen::Matrix<float, 3, 1>>&, float);
template NeighbourLists find_neighbours<double>(const std::vector<Eigen::Matrix<double, 3, 1>>&, double);

}  // namespace drape::reference
