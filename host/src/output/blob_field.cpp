#include "output/blob_field.hpp"

#include <algorithm>
#include <cmath>

namespace drape {

double BlobField::reach() const { return std::pow(std::log(1.0 / kBlobCutoff) / a, 1.0 / exponent); }

ScalarGrid sample_blobs(const std::vector<Vec3>& centres, const BlobField& field, double cell) {
  ScalarGrid grid;
  grid.cell = cell;
  if (centres.empty()) return grid;
  Vec3 lo = centres.front(), hi = centres.front();
  for (const Vec3& c : centres)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a]), hi[a] = std::max(hi[a], c[a]);
  const double reach = field.reach(), margin = reach + 2.0 * cell;
  for (int a = 0; a < 3; ++a) {
    grid.origin[a] = lo[a] - margin;
    grid.dims[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(std::ceil((hi[a] - lo[a] + 2.0 * margin) / cell)) + 1;
  }
  grid.values.assign(static_cast<std::size_t>(grid.dims[0] * grid.dims[1] * grid.dims[2]), 0.0);
  // Blob by blob over the samples within its reach (a scatter: each sample's sum in the
  // particles' order, so the field does not depend on threads).
  for (const Vec3& c : centres) {
    std::int64_t first[3], last[3];
    for (int a = 0; a < 3; ++a) {
      first[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil((c[a] - reach - grid.origin[a]) / cell)));
      last[a] = std::min<std::int64_t>(grid.dims[static_cast<std::size_t>(a)] - 1,
                                       static_cast<std::int64_t>(std::floor((c[a] + reach - grid.origin[a]) / cell)));
    }
    for (std::int64_t k = first[2]; k <= last[2]; ++k)
      for (std::int64_t j = first[1]; j <= last[1]; ++j)
        for (std::int64_t i = first[0]; i <= last[0]; ++i) {
          const Vec3 x = grid.point(i, j, k);
          const double r2 = (x[0] - c[0]) * (x[0] - c[0]) + (x[1] - c[1]) * (x[1] - c[1]) + (x[2] - c[2]) * (x[2] - c[2]);
          if (r2 > reach * reach) continue;
          const double rn = field.exponent == 2.0 ? r2 : std::pow(r2, 0.5 * field.exponent);
          grid.values[static_cast<std::size_t>(grid.index(i, j, k))] += std::exp(-field.a * rn);
        }
  }
  return grid;
}

}  // namespace drape
