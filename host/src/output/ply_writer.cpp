#include "output/ply_writer.hpp"

#include <cstdint>
#include <cstring>
#include <limits>

#include <fmt/format.h>

#include "drape/error.hpp"
#include "output/atomic_file.hpp"

namespace drape {
namespace {

// Bytes in little-endian order whatever the host's order, by shifting rather than
// reinterpreting memory.
template <typename Bits>
void append_little_endian(std::string& out, Bits bits) {
  for (std::size_t i = 0; i < sizeof(Bits); ++i) {
    out.push_back(static_cast<char>(static_cast<std::uint8_t>(bits >> (8 * i))));
  }
}

void append_double(std::string& out, double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  append_little_endian(out, bits);
}

// PLY's "int" is 32-bit. Ids and vertex indices stay below kMaxParticles, far below
// 2^31, so a value outside it means corrupted data, not a large scene.
void append_int32(std::string& out, std::int64_t value, const char* what) {
  if (value < std::numeric_limits<std::int32_t>::min() ||
      value > std::numeric_limits<std::int32_t>::max()) {
    throw Error(ExitCode::Failure, fmt::format("internal: PLY {} {} does not fit int32", what, value));
  }
  append_little_endian(out, static_cast<std::uint32_t>(static_cast<std::int32_t>(value)));
}

}  // namespace

std::string ply_header(const ParticleSnapshot& particles, const FrameStamp& stamp) {
  std::string header = fmt::format(
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment drape frame {} step {} time {}\n"
      "element vertex {}\n"
      "property double x\n"
      "property double y\n"
      "property double z\n"
      "property double vx\n"
      "property double vy\n"
      "property double vz\n"
      "property double radius\n"
      "property int id\n",
      stamp.index, stamp.step, stamp.time, particles.ids.size());
  if (!particles.triangles.empty()) {
    header += fmt::format(
        "element face {}\n"
        "property list uchar int vertex_indices\n",
        particles.triangles.size());
  }
  header += "end_header\n";
  return header;
}

void write_ply(const std::filesystem::path& path, const ParticleSnapshot& particles, const FrameStamp& stamp) {
  check_frame_consistent(particles, stamp.index);
  AtomicFileWriter file(path);
  file.write(ply_header(particles, stamp));

  constexpr std::size_t kVertexBytes = 7 * sizeof(double) + sizeof(std::int32_t);
  std::string record;
  record.reserve(kVertexBytes);
  for (std::size_t i = 0; i < particles.ids.size(); ++i) {
    record.clear();
    for (const double v : particles.positions[i]) append_double(record, v);
    for (const double v : particles.velocities[i]) append_double(record, v);
    append_double(record, particles.radii[i]);
    append_int32(record, particles.ids[i], "id");
    file.write(record);
  }
  for (const auto& triangle : particles.triangles) {
    record.clear();
    record.push_back(static_cast<char>(3));  // uchar vertex count
    for (const std::int64_t v : triangle) append_int32(record, v, "vertex index");
    file.write(record);
  }
  file.commit();
}

}  // namespace drape
