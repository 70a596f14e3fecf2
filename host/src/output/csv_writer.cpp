#include "output/csv_writer.hpp"

#include <fmt/format.h>

#include "output/atomic_file.hpp"

namespace drape {

void write_csv(const std::filesystem::path& path, const ParticleSnapshot& particles, const FrameStamp& stamp) {
  check_frame_consistent(particles, stamp.index);  // also guarantees id order
  AtomicFileWriter file(path);
  file.write("id,x,y,z,vx,vy,vz,radius\n");
  // fmt's "{}" for double is the shortest round-trip representation (Dragonbox).
  fmt::memory_buffer row;
  for (std::size_t i = 0; i < particles.ids.size(); ++i) {
    row.clear();
    const Vec3& x = particles.positions[i];
    const Vec3& v = particles.velocities[i];
    fmt::format_to(std::back_inserter(row), "{},{},{},{},{},{},{},{}\n", particles.ids[i], x[0], x[1], x[2], v[0],
                   v[1], v[2], particles.radii[i]);
    file.write(row.data(), row.size());
  }
  file.commit();
}

}  // namespace drape
