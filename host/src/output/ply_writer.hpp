#pragma once

#include <filesystem>
#include <string>

#include "output/frame_data.hpp"

namespace drape {

// The PLY header for a frame (ends with "end_header\n"); exposed for tests.
std::string ply_header(const FrameData& frame);

// Binary little-endian PLY: one vertex per particle with double x y z vx vy vz radius
// and int (32-bit) id; a face element with the triangles when there are any. Written
// atomically.
void write_ply(const std::filesystem::path& path, const FrameData& frame);

}  // namespace drape
