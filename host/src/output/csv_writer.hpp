#pragma once

#include <filesystem>

#include "output/frame_data.hpp"

namespace drape {

// CSV "id,x,y,z,vx,vy,vz", one row per particle in id order, each number in the
// shortest form that reads back to the same double. Points only: no radius, no
// triangles. Written atomically.
void write_csv(const std::filesystem::path& path, const FrameData& frame);

}  // namespace drape
