#include "scene/lattice.hpp"

#include <cmath>

#include "cpu_reference/rng.hpp"

namespace drape::scene_sources {

std::array<double, 3> lattice_axis_counts(const LatticeSpec& spec) {
  // A point on max counts as inside even when (max - min) / spacing rounds just below an
  // integer: [0, 1] with spacing 0.1 must hold 11 points per axis.
  const double tolerance = 1e-9 * spec.spacing;
  std::array<double, 3> counts{};
  for (int axis = 0; axis < 3; ++axis) {
    counts[axis] = std::floor((spec.max[axis] - spec.min[axis] + tolerance) / spec.spacing) + 1.0;
  }
  return counts;
}

double lattice_point_count(const LatticeSpec& spec) {
  const auto counts = lattice_axis_counts(spec);
  return counts[0] * counts[1] * counts[2];
}

std::vector<Vec3> generate_lattice(const LatticeSpec& spec) {
  const auto counts = lattice_axis_counts(spec);
  const auto nx = static_cast<std::int64_t>(counts[0]);
  const auto ny = static_cast<std::int64_t>(counts[1]);
  const auto nz = static_cast<std::int64_t>(counts[2]);
  const double amplitude = spec.spacing * spec.jitter;

  std::vector<Vec3> points;
  points.reserve(static_cast<std::size_t>(nx * ny * nz));
  std::uint64_t index = 0;
  for (std::int64_t k = 0; k < nz; ++k) {
    for (std::int64_t j = 0; j < ny; ++j) {
      for (std::int64_t i = 0; i < nx; ++i, ++index) {
        // Each coordinate from its own product (no running sum) so rounding does not
        // accumulate along a long row.
        Vec3 p{spec.min[0] + spec.spacing * static_cast<double>(i),
               spec.min[1] + spec.spacing * static_cast<double>(j),
               spec.min[2] + spec.spacing * static_cast<double>(k)};
        if (amplitude > 0.0) {
          const auto u = reference::random_uniform4(spec.seed, reference::kRngStreamLattice, index,
                                                    reference::kRngPurposeJitter);
          for (int axis = 0; axis < 3; ++axis) p[axis] += amplitude * (2.0 * u[axis] - 1.0);
        }
        points.push_back(p);
      }
    }
  }
  return points;
}

}  // namespace drape::scene_sources
