#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "output/frame_data.hpp"

namespace drape {

// VTK XML PolyData (.vtp), ascii: the particles as Points with one vertex cell each,
// triangles as Polys, PointData velocity (3 components), radius and id, and the frame
// time as FieldData TimeValue. Written atomically.
void write_vtp(const std::filesystem::path& path, const FrameData& frame);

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
