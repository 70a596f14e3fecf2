#pragma once

#include <filesystem>

#include "output/frame.hpp"

namespace drape {

// CSV "id,x,y,z,vx,vy,vz,radius", one row per particle in id order, each number in the
// shortest form that reads back to the same double (radius last, so the older columns
// keep their places). Points only: no triangles. Written atomically.
void write_csv(const std::filesystem::path& path, const ParticleSnapshot& particles, const FrameStamp& stamp);

}  // namespace drape
