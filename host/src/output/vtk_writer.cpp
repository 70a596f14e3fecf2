#include "output/vtk_writer.hpp"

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

void print_vec3_array(ChunkedText& out, const char* name_attribute, const std::vector<Vec3>& values) {
  out.print("        <DataArray type=\"Float64\"{} NumberOfComponents=\"3\" format=\"ascii\">\n",
            name_attribute);
  for (const Vec3& v : values) out.print("          {} {} {}\n", v[0], v[1], v[2]);
  out.print("        </DataArray>\n");
}

}  // namespace

void write_vtp(const std::filesystem::path& path, const FrameData& frame) {
  check_frame_consistent(frame);
  const std::size_t n = frame.ids.size();
  AtomicFileWriter file(path);
  ChunkedText out(file);

  out.print("<?xml version=\"1.0\"?>\n");
  out.print("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
            "header_type=\"UInt64\">\n");
  out.print("  <PolyData>\n");
  out.print("    <FieldData>\n");
  out.print("      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
            "format=\"ascii\">{}</DataArray>\n",
            frame.time);
  out.print("    </FieldData>\n");
  out.print("    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" "
            "NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
            n, n, frame.triangles.size());

  out.print("      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n");
  print_vec3_array(out, " Name=\"velocity\"", frame.velocities);
  out.print("        <DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n");
  for (const double r : frame.radii) out.print("          {}\n", r);
  out.print("        </DataArray>\n");
  out.print("        <DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n");
  for (const std::int64_t id : frame.ids) out.print("          {}\n", id);
  out.print("        </DataArray>\n");
  out.print("      </PointData>\n");

  out.print("      <Points>\n");
  print_vec3_array(out, "", frame.positions);
  out.print("      </Points>\n");

  // One vertex cell per point, so ParaView renders the particles without a filter.
  out.print("      <Verts>\n");
  out.print("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  for (std::size_t i = 0; i < n; ++i) out.print("          {}\n", i);
  out.print("        </DataArray>\n");
  out.print("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  for (std::size_t i = 0; i < n; ++i) out.print("          {}\n", i + 1);
  out.print("        </DataArray>\n");
  out.print("      </Verts>\n");

  out.print("      <Polys>\n");
  out.print("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  for (const auto& t : frame.triangles) out.print("          {} {} {}\n", t[0], t[1], t[2]);
  out.print("        </DataArray>\n");
  out.print("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  for (std::size_t i = 0; i < frame.triangles.size(); ++i) out.print("          {}\n", 3 * (i + 1));
  out.print("        </DataArray>\n");
  out.print("      </Polys>\n");

  out.print("    </Piece>\n");
  out.print("  </PolyData>\n");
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
