#include "output/vtk_writer.hpp"

#include <array>
#include <cstdint>
#include <cstring>
#include <functional>
#include <iterator>

#include <fmt/format.h>

#include "output/atomic_file.hpp"

namespace drape {
namespace {

// Enough rows per chunk to amortise the write call, small enough to stay in cache.
constexpr std::size_t kChunkBytes = std::size_t{1} << 16;

class ChunkedText {
 public:
  explicit ChunkedText(AtomicFileWriter& file) : file_(file) {}
  ChunkedText(const ChunkedText&) = delete;
  ChunkedText& operator=(const ChunkedText&) = delete;

  template <typename... Args>
  void print(fmt::format_string<Args...> format, Args&&... args) {
    fmt::format_to(std::back_inserter(buffer_), format, std::forward<Args>(args)...);
    if (buffer_.size() >= kChunkBytes) flush();
  }
  // Bytes as they are in memory (the appended block's numbers, in the host's order).
  void raw(const void* data, std::size_t size) {
    const auto* bytes = static_cast<const char*>(data);
    buffer_.append(bytes, bytes + size);
    if (buffer_.size() >= kChunkBytes) flush();
  }
  void flush() {
    file_.write(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

 private:
  AtomicFileWriter& file_;
  fmt::memory_buffer buffer_;
};

// Minimal XML attribute escaping: file names are ours, but a user-chosen one must not
// break the document.
std::string xml_escape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

bool host_is_little_endian() {
  const std::uint16_t probe = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

// VTK's name for an element type.
template <typename T>
const char* vtk_type_name();
template <>
const char* vtk_type_name<double>() { return "Float64"; }
template <>
const char* vtk_type_name<std::int64_t>() { return "Int64"; }

// The <DataArray> elements of one file in either encoding. ASCII prints the values in
// place; appended raw prints each array's offset into the appended block and keeps a
// reference to the values, which finish() writes after the XML. The arrays must
// therefore outlive finish().
class DataArrays {
 public:
  DataArrays(ChunkedText& out, VtkEncoding encoding) : out_(out), encoding_(encoding) {}

  // Tuples of Components values (velocities, points), declared as such; or, with
  // declared_components = 1, a flat list written a tuple per line (triangle connectivity).
  template <typename T, std::size_t Components>
  void add(const char* name_attribute, const std::vector<std::array<T, Components>>& values,
           std::size_t declared_components = Components) {
    open(vtk_type_name<T>(), name_attribute, declared_components, values.size() * Components * sizeof(T));
    if (encoding_ == VtkEncoding::Ascii) {
      for (const auto& tuple : values) {
        out_.print("         ");
        for (const T& v : tuple) out_.print(" {}", v);
        out_.print("\n");
      }
      out_.print("        </DataArray>\n");
      return;
    }
    blocks_.push_back([&values](ChunkedText& out) {
      for (const auto& tuple : values)
        for (const T& v : tuple) out.raw(&v, sizeof v);
    });
  }
  template <typename T>
  void add(const char* name_attribute, const std::vector<T>& values) {
    open(vtk_type_name<T>(), name_attribute, 1, values.size() * sizeof(T));
    if (encoding_ == VtkEncoding::Ascii) {
      for (const T& v : values) out_.print("          {}\n", v);
      out_.print("        </DataArray>\n");
      return;
    }
    blocks_.push_back([&values](ChunkedText& out) {
      for (const T& v : values) out.raw(&v, sizeof v);
    });
  }

  // Appended raw: the block after "_", each array as its UInt64 byte count and bytes.
  void finish() {
    if (encoding_ == VtkEncoding::Ascii) return;
    out_.print("  <AppendedData encoding=\"raw\">\n   _");
    for (std::size_t k = 0; k < blocks_.size(); ++k) {
      out_.raw(&sizes_[k], sizeof sizes_[k]);
      blocks_[k](out_);
    }
    out_.print("\n  </AppendedData>\n");
  }

 private:
  void open(const char* type, const char* name_attribute, std::size_t components, std::uint64_t bytes) {
    const std::string components_attribute =
        components > 1 ? fmt::format(" NumberOfComponents=\"{}\"", components) : std::string();
    if (encoding_ == VtkEncoding::Ascii) {
      out_.print("        <DataArray type=\"{}\"{}{} format=\"ascii\">\n", type, name_attribute, components_attribute);
      return;
    }
    out_.print("        <DataArray type=\"{}\"{}{} format=\"appended\" offset=\"{}\"/>\n", type, name_attribute,
               components_attribute, offset_);
    sizes_.push_back(bytes);
    offset_ += sizeof(std::uint64_t) + bytes;
  }

  ChunkedText& out_;
  VtkEncoding encoding_;
  std::uint64_t offset_ = 0;  // of the next array in the appended block
  std::vector<std::uint64_t> sizes_;
  std::vector<std::function<void(ChunkedText&)>> blocks_;
};

}  // namespace

void write_vtp(const std::filesystem::path& path, const ParticleSnapshot& particles, const FrameStamp& stamp,
               VtkEncoding encoding) {
  check_frame_consistent(particles, stamp.index);
  const std::size_t n = particles.ids.size();
  // Cells: one vertex per point, so ParaView renders the particles without a filter,
  // and the triangles; VTK wants each cell's end offset into the connectivity.
  std::vector<std::int64_t> vertex_cells(n), vertex_ends(n), triangle_ends(particles.triangles.size());
  for (std::size_t i = 0; i < n; ++i) {
    vertex_cells[i] = static_cast<std::int64_t>(i);
    vertex_ends[i] = static_cast<std::int64_t>(i + 1);
  }
  for (std::size_t i = 0; i < triangle_ends.size(); ++i) triangle_ends[i] = static_cast<std::int64_t>(3 * (i + 1));

  AtomicFileWriter file(path);
  ChunkedText out(file);
  DataArrays arrays(out, encoding);

  out.print("<?xml version=\"1.0\"?>\n");
  out.print("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\">\n",
            host_is_little_endian() ? "LittleEndian" : "BigEndian");
  out.print("  <PolyData>\n");
  out.print("    <FieldData>\n");
  out.print("      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
            "format=\"ascii\">{}</DataArray>\n",
            stamp.time);
  out.print("    </FieldData>\n");
  out.print("    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" "
            "NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
            n, n, particles.triangles.size());
  out.print("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
  arrays.add(" Name=\"velocity\"", particles.velocities);
  arrays.add(" Name=\"radius\"", particles.radii);
  arrays.add(" Name=\"id\"", particles.ids);
  out.print("      </PointData>\n");
  out.print("      <Points>\n");
  arrays.add("", particles.positions);
  out.print("      </Points>\n");
  out.print("      <Verts>\n");
  arrays.add(" Name=\"connectivity\"", vertex_cells);
  arrays.add(" Name=\"offsets\"", vertex_ends);
  out.print("      </Verts>\n");
  out.print("      <Polys>\n");
  arrays.add(" Name=\"connectivity\"", particles.triangles, 1);
  arrays.add(" Name=\"offsets\"", triangle_ends);
  out.print("      </Polys>\n");
  out.print("    </Piece>\n");
  out.print("  </PolyData>\n");
  arrays.finish();
  out.print("</VTKFile>\n");
  out.flush();
  file.commit();
}

PvdWriter::PvdWriter(std::filesystem::path dir) : path_(std::move(dir) / "frames.pvd") {}

void PvdWriter::add(const std::string& file_name, double time) {
  entries_.push_back({file_name, time});
  fmt::memory_buffer text;
  auto out = std::back_inserter(text);
  fmt::format_to(out, "<?xml version=\"1.0\"?>\n");
  fmt::format_to(out, "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
  fmt::format_to(out, "  <Collection>\n");
  for (const Entry& e : entries_) {
    fmt::format_to(out, "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", e.time,
                   xml_escape(e.file_name));
  }
  fmt::format_to(out, "  </Collection>\n");
  fmt::format_to(out, "</VTKFile>\n");
  write_file_atomically(path_, std::string_view(text.data(), text.size()));
}

}  // namespace drape
