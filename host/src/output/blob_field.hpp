// The blob potential of a set of particles, f(x) = Σ_i exp(−a ‖x − x_i‖^n), sampled on a
// grid over them (docs/fluids.md "Surfaces"): the scalar field whose level set
// extract_iso_surface (iso_surface.hpp) turns into the fluid's surface.
#pragma once

#include <vector>

#include "output/iso_surface.hpp"

namespace drape {

struct BlobField {
  double a = 1.0;         // 1/m^n, > 0
  double exponent = 2.0;  // n, > 0
  // Each blob is cut off where it falls below kBlobCutoff (relative to its peak of 1).
  static constexpr double kBlobCutoff = 1e-6;
  double reach() const;   // the radius of the cut-off
};

// f on the grid of spacing `cell` over the centres' bounding box, widened by reach() + 2
// cells on every side so f is below any threshold above kBlobCutoff · (the blobs that reach
// a boundary sample) there, and the level set closes inside the grid.
ScalarGrid sample_blobs(const std::vector<Vec3>& centres, const BlobField& field, double cell);

}  // namespace drape
