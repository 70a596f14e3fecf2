#include "output/surface_writer.hpp"

#include <cmath>
#include <cstring>

#include <fmt/format.h>

#include "drape/error.hpp"
#include "output/atomic_file.hpp"

namespace drape {

BlobField fluid_blob_field(double spacing) {
  BlobField field;
  field.a = 1.0 / (spacing * spacing);
  field.exponent = 2.0;
  return field;
}

double bulk_potential() { return std::pow(M_PI, 1.5); }

std::string surface_file_name(std::int64_t index) { return fmt::format("surface_{:06d}.ply", index); }

TriangleMesh fluid_surface(const ParticleSnapshot& particles, std::int64_t first_id, std::int64_t count,
                           double spacing, const SurfaceOptions& options) {
  std::vector<Vec3> centres;
  for (std::size_t i = 0; i < particles.ids.size(); ++i)
    if (particles.ids[i] >= first_id && particles.ids[i] < first_id + count) centres.push_back(particles.positions[i]);
  const double cell = options.cell > 0.0 ? options.cell : 0.5 * spacing;
  return extract_iso_surface(sample_blobs(centres, fluid_blob_field(spacing), cell), options.threshold * bulk_potential());
}

namespace {

template <typename Bits>
void append_little_endian(std::string& out, Bits bits) {
  for (std::size_t i = 0; i < sizeof(Bits); ++i) out.push_back(static_cast<char>(static_cast<std::uint8_t>(bits >> (8 * i))));
}

}  // namespace

void write_surface_ply(const std::filesystem::path& path, const TriangleMesh& mesh, const FrameStamp& stamp) {
  // PLY's face indices are int32: a mesh past that is over any grid this writer is meant for.
  if (mesh.vertices.size() > 2147483647u)
    throw Error(ExitCode::Failure, fmt::format("{}: the surface has {} vertices, over PLY's int32 indices; give a larger "
                                               "--surface-cell", path.string(), mesh.vertices.size()));
  std::string out = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment drape fluid surface frame {} step {} time {}\n"
      "element vertex {}\nproperty double x\nproperty double y\nproperty double z\n"
      "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
      stamp.index, stamp.step, stamp.time, mesh.vertices.size(), mesh.triangles.size());
  for (const Vec3& v : mesh.vertices)
    for (double x : v) {
      std::uint64_t bits = 0;
      std::memcpy(&bits, &x, sizeof bits);
      append_little_endian(out, bits);
    }
  for (const auto& t : mesh.triangles) {
    out.push_back(3);
    for (std::int64_t v : t) append_little_endian(out, static_cast<std::uint32_t>(static_cast<std::int32_t>(v)));
  }
  AtomicFileWriter file(path);
  file.write(out);
  file.commit();
}

}  // namespace drape
