#include "scene/point_file.hpp"

#include <algorithm>
#include <cctype>

#include <fmt/format.h>

#include "scene/read_file.hpp"

namespace drape::scene_sources {

namespace {

std::string lowercase_extension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace

PointCloud read_point_file(const std::filesystem::path& file, const std::string& shown_name,
                           std::int64_t max_points) {
  const std::string ext = lowercase_extension(file);
  if (ext != ".ply" && ext != ".csv") {
    throw PointFileError(fmt::format("\"{}\": unsupported file type \"{}\" (expected .ply or .csv)", shown_name, ext));
  }
  std::string reason;
  const auto bytes = scene_io_detail::read_file_bytes(file, reason);
  if (!bytes) throw PointFileError(fmt::format("cannot open \"{}\": {}", shown_name, reason));
  return ext == ".ply" ? parse_ply(*bytes, shown_name, max_points) : parse_csv(*bytes, shown_name, max_points);
}

}  // namespace drape::scene_sources
