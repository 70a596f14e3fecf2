// Particle positions (and velocities, when present) read from a PLY or CSV file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "drape/scene.hpp"

namespace drape::scene_sources {

struct PointCloud {
  std::vector<Vec3> positions;
  std::vector<Vec3> velocities;  // empty, or one per position
};

// A file that cannot be read or understood. The message names the file as the scene
// wrote it (`cannot open "initial.ply": No such file or directory`); the scene parser
// puts the key path in front.
class PointFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Reads `file` (the type follows the extension: .ply or .csv). `shown_name` is how
// messages name it. More than `max_points` points is an error, refused before the
// points are stored where the format says the count up front.
PointCloud read_point_file(const std::filesystem::path& file, const std::string& shown_name,
                           std::int64_t max_points);

// The readers behind read_point_file, on the file's bytes.
PointCloud parse_ply(const std::string& bytes, const std::string& shown_name, std::int64_t max_points);
PointCloud parse_csv(const std::string& text, const std::string& shown_name, std::int64_t max_points);

}  // namespace drape::scene_sources
