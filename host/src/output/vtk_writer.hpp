#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "output/frame.hpp"

namespace drape {

// How the arrays of a .vtp file are stored.
enum class VtkEncoding {
  // Every array in one <AppendedData encoding="raw"> block after the XML, each preceded
  // by its length in bytes as a UInt64 (header_type="UInt64"), in the host's byte order
  // (byte_order says which): what ParaView and VTK's vtkXMLPolyDataReader read fastest,
  // and about a third of the ASCII size.
  AppendedRaw,
  // Numbers as text inside each <DataArray>, one tuple a line (--format vtk-ascii): for
  // reading a frame with a text editor or diff.
  Ascii,
};

// VTK XML PolyData (.vtp): the particles as Points with one vertex cell each, triangles
// as Polys, PointData velocity (3 components), radius and id, and the frame time as
// FieldData TimeValue (always ASCII: one number). Written atomically.
void write_vtp(const std::filesystem::path& path, const ParticleSnapshot& particles, const FrameStamp& stamp,
               VtkEncoding encoding = VtkEncoding::AppendedRaw);

// ParaView collection DIR/frames.pvd: every frame written so far with its time, so the
// whole run opens as one time series. Rewritten atomically after each add(), so it is
// valid even if the run stops midway.
class PvdWriter {
 public:
  explicit PvdWriter(std::filesystem::path dir);

  // file_name is relative to the directory (e.g. "frame_000003.vtp").
  void add(const std::string& file_name, double time);

  const std::filesystem::path& path() const { return path_; }

 private:
  struct Entry {
    std::string file_name;
    double time;
  };
  std::filesystem::path path_;
  std::vector<Entry> entries_;
};

}  // namespace drape
