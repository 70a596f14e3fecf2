// Where frames go: DIR/frame_NNNNNN.<ext> in the chosen format, one file per frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "output/frame.hpp"
#include "output/vtk_writer.hpp"

namespace drape {

// Vtk is VTK XML with binary (appended raw) arrays; VtkAscii the same file with the
// numbers as text.
enum class FrameFormat { Ply, Vtk, VtkAscii, Csv, None };

// "ply", "vtk", "vtk-ascii", "csv" or "none"; anything else throws SceneError naming
// --format.
FrameFormat parse_frame_format(const std::string& text);
const char* to_string(FrameFormat format);
// File extension without the dot ("ply", "vtp" for both VTK encodings, "csv"); "" for None.
const char* frame_extension(FrameFormat format);
// "frame_000042.vtp": the index zero-padded to 6 digits (more digits past 999999).
std::string frame_file_name(FrameFormat format, std::int64_t index);

class FrameSink {
 public:
  // dir must exist (see prepare_output_dir).
  FrameSink(std::filesystem::path dir, FrameFormat format);

  // Writes DIR/frame_<stamp.index>.<ext> atomically (and, for VTK, rewrites frames.pvd)
  // and returns its path; with FrameFormat::None writes nothing and returns "".
  std::filesystem::path write(const ParticleSnapshot& particles, const FrameStamp& stamp);
  // Resuming from a checkpoint: a frame written by the interrupted run (VTK: listed in
  // frames.pvd again; other formats: nothing to do).
  void note_existing(std::int64_t index, double time) {
    if (pvd_) pvd_->add(frame_file_name(format_, index), time);
  }

  FrameFormat format() const { return format_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  FrameFormat format_;
  std::optional<PvdWriter> pvd_;  // VTK only
};

}  // namespace drape
