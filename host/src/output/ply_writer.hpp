#pragma once

#include <filesystem>
#include <string>

#include "output/frame.hpp"

namespace drape {

// The PLY header for a frame (ends with "end_header\n"); exposed for tests.
std::string ply_header(const ParticleSnapshot& particles, const FrameStamp& stamp);

// Binary little-endian PLY: one vertex per particle with double x y z vx vy vz radius
// and int (32-bit) id; a face element with the triangles when there are any. Written
// atomically.
void write_ply(const std::filesystem::path& path, const ParticleSnapshot& particles, const FrameStamp& stamp);

}  // namespace drape
