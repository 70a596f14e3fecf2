// Reading scenes from JSON text (strict: unknown keys, wrong types and out-of-range
// values are refused with a SceneError that names the key path and the value).
#pragma once

#include <filesystem>
#include <string>

#include "drape/error.hpp"
#include "drape/scene.hpp"

namespace drape {

// Parses scene JSON. `source_name` names the scene when it has no "name" key (a file
// name without extension); relative "file" paths of particle groups resolve against
// `base_dir`.
Scene parse_scene(const std::string& json_text, const std::string& source_name = "scene",
                  const std::filesystem::path& base_dir = ".");

// Reads and parses a scene file. A missing or unreadable file is a SceneError too.
Scene load_scene_file(const std::filesystem::path& path);

}  // namespace drape
