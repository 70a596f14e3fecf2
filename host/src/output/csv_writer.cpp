#include "output/csv_writer.hpp"

#include <fmt/format.h>

#include "output/atomic_file.hpp"

namespace drape {

void write_csv(const std::filesystem::path& path, const FrameData& frame) {
  check_frame_consistent(frame);  // also guarantees id order
  AtomicFileWriter file(path);
  file.write("id,x,y,z,vx,vy,vz\n");
  // fmt's "{}" for double is the shortest round-trip representation (Dragonbox).
  fmt::memory_buffer row;
  for (std::size_t i = 0; i < frame.ids.size(); ++i) {
    row.clear();
    const Vec3& x = frame.positions[i];
    const Vec3& v = frame.velocities[i];
    fmt::format_to(std::back_inserter(row), "{},{},{},{},{},{},{}\n", frame.ids[i], x[0], x[1],
                   x[2], v[0], v[1], v[2]);
    file.write(row.data(), row.size());
  }
  file.commit();
}

}  // namespace drape
