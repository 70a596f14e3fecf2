// `drape run --surface`: per frame, the fluid's surface as a triangle mesh (the level set
// of the particles' blob potential, blob_field.hpp) in DIR/surface_NNNNNN.ply beside the
// frames (docs/fluids.md "Surfaces").
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "drape/simulation.hpp"
#include "output/blob_field.hpp"
#include "output/frame.hpp"

namespace drape {

struct SurfaceOptions {
  double cell = 0.0;        // m, the grid spacing; 0: half the fluid's spacing
  double threshold = 0.5;   // the level, as a fraction of the potential inside the fluid
};

// The blob field for a fluid of particle spacing s: n = 2, a = 1/s², so that the potential
// deep inside a block is about π^{3/2} (the integral of exp(−r²/s²) over spacing³ cells).
BlobField fluid_blob_field(double spacing);
double bulk_potential();  // π^{3/2}

// "surface_000042.ply": the index zero-padded to 6 digits, like the frames.
std::string surface_file_name(std::int64_t index);

// The mesh of the particles with ids in [first_id, first_id + count) of `particles`.
TriangleMesh fluid_surface(const ParticleSnapshot& particles, std::int64_t first_id, std::int64_t count,
                           double spacing, const SurfaceOptions& options);

// Binary little-endian PLY: float64 vertices, int32 triangles; written atomically.
void write_surface_ply(const std::filesystem::path& path, const TriangleMesh& mesh, const FrameStamp& stamp);

}  // namespace drape
