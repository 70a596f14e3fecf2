#include "output/frame_sink.hpp"

#include <fmt/format.h>

#include "drape/error.hpp"
#include "output/csv_writer.hpp"
#include "output/ply_writer.hpp"

namespace drape {

FrameFormat parse_frame_format(const std::string& text) {
  if (text == "ply") return FrameFormat::Ply;
  if (text == "vtk") return FrameFormat::Vtk;
  if (text == "vtk-ascii") return FrameFormat::VtkAscii;
  if (text == "csv") return FrameFormat::Csv;
  if (text == "none") return FrameFormat::None;
  throw SceneError(fmt::format("--format: must be ply, vtk, vtk-ascii, csv or none, got \"{}\"", text));
}

const char* to_string(FrameFormat format) {
  switch (format) {
    case FrameFormat::Ply: return "ply";
    case FrameFormat::Vtk: return "vtk";
    case FrameFormat::VtkAscii: return "vtk-ascii";
    case FrameFormat::Csv: return "csv";
    case FrameFormat::None: return "none";
  }
  return "?";
}

const char* frame_extension(FrameFormat format) {
  switch (format) {
    case FrameFormat::Ply: return "ply";
    case FrameFormat::Vtk:
    case FrameFormat::VtkAscii: return "vtp";
    case FrameFormat::Csv: return "csv";
    case FrameFormat::None: return "";
  }
  return "";
}

std::string frame_file_name(FrameFormat format, std::int64_t index) {
  return fmt::format("frame_{:06d}.{}", index, frame_extension(format));
}

FrameSink::FrameSink(std::filesystem::path dir, FrameFormat format)
    : dir_(std::move(dir)), format_(format) {
  if (format_ == FrameFormat::Vtk || format_ == FrameFormat::VtkAscii) pvd_.emplace(dir_);
}

std::filesystem::path FrameSink::write(const ParticleSnapshot& particles, const FrameStamp& stamp) {
  if (format_ == FrameFormat::None) return {};
  const std::string name = frame_file_name(format_, stamp.index);
  const std::filesystem::path path = dir_ / name;
  switch (format_) {
    case FrameFormat::Ply: write_ply(path, particles, stamp); break;
    case FrameFormat::Csv: write_csv(path, particles, stamp); break;
    case FrameFormat::Vtk:
    case FrameFormat::VtkAscii:
      write_vtp(path, particles, stamp, format_ == FrameFormat::Vtk ? VtkEncoding::AppendedRaw : VtkEncoding::Ascii);
      pvd_->add(name, stamp.time);  // after the frame exists, so the list never dangles
      break;
    case FrameFormat::None: break;
  }
  return path;
}

}  // namespace drape
